"""What the runtime drives: a simulator, or a hardware adapter."""

from __future__ import annotations

import threading
import time
from typing import Protocol

import numpy as np


class Target(Protocol):
    """Senses robot positions and applies velocities, for a batch of B trials of N robots.

    Hardware targets have B = 1. The runtime never knows which target it drives.
    """

    batch: int

    def reset(self) -> None:
        """Place the robots for a new run."""

    def sense(self) -> np.ndarray:
        """[B, N, 2] positions (m)."""

    def act(self, velocity: np.ndarray, active: np.ndarray) -> None:
        """Apply [B, N, 2] velocities (m per step) to the trials where `active` [B] is True."""


class Hardware(Protocol):
    """Robots on hardware (or a hardware simulator) for one trial: the narrow interface a
    hardware adapter implements (as MissionLab's HServer: poses in, velocities out, stop).

    Poses are [3, N] (x m, y m, heading rad), velocities [2, N] single-integrator (m/s); the
    adapter turns them into its robots' commands (for unicycles: `robotarium.drive.Driver`,
    the barrier, the si-to-uni mapping and `limit_unicycle`'s wheel limits).
    """

    #: Seconds one runtime step lasts on the robots.
    time_step: float

    def start(self) -> np.ndarray:
        """Bring the robots to their starts; their poses there."""

    def poses(self) -> np.ndarray:
        """The robots' current poses [3, N]."""

    def drive(self, velocity: np.ndarray) -> None:
        """Command [2, N] velocities (m/s) for one step, and let the step happen."""

    def stop(self) -> None:
        """Command zero velocity to every robot (safe to call at any time, from any thread)."""


class HardwareTarget:
    """The runtime's `Target` over `Hardware`: B = 1, displacements per step in, and a
    watchdog that stops the robots when the runtime stalls or ends.

    `watchdog`: seconds without a command after which `stop()` is called (None: no watchdog
    thread, for hardware whose robots move only when a step is called). `close()` (also on
    leaving a `with` block) stops the robots whatever happened.
    """

    batch = 1

    def __init__(self, hardware: Hardware, watchdog: float | None = None):
        self.hardware = hardware
        self.watchdog = watchdog
        self.stops = 0  # how many times the watchdog stopped the robots
        self._last = 0.0
        self._poses: np.ndarray | None = None
        self._done = threading.Event()
        self._thread: threading.Thread | None = None

    def reset(self) -> None:
        self._poses = np.asarray(self.hardware.start(), dtype=float)
        self._last = time.monotonic()
        if self.watchdog is not None and self._thread is None:
            self._thread = threading.Thread(target=self._watch, daemon=True)
            self._thread.start()

    def sense(self) -> np.ndarray:
        if self._poses is None:
            self._poses = np.asarray(self.hardware.poses(), dtype=float)
        return self._poses[:2].T[None].copy()

    def act(self, velocity: np.ndarray, active: np.ndarray) -> None:
        dxi = np.asarray(velocity, dtype=float)[0].T / self.hardware.time_step
        if not bool(np.asarray(active)[0]):
            dxi = np.zeros_like(dxi)
        self.hardware.drive(dxi)
        self._last = time.monotonic()
        self._poses = None  # read afresh at the next sense

    def close(self) -> None:
        """Stop the watchdog and the robots."""
        self._done.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        self.hardware.stop()

    def __enter__(self) -> HardwareTarget:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _watch(self) -> None:
        limit = float(self.watchdog or 0.0)
        stopped = False
        while not self._done.wait(min(limit / 4, 0.05)):
            stalled = time.monotonic() - self._last > limit
            if stalled and not stopped:
                self.hardware.stop()
                self.stops += 1
            stopped = stalled
