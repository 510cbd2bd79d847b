"""The Robotarium's robots (its simulator `rps`, or the testbed) as `pushpull.targets.interface.Hardware`.

numpy and the standard library only (and `rps` when driven): `pushpull.targets.robotarium.target` runs
it in process, and an exported script (`pushpull robotarium export`) carries it unchanged.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

import numpy as np

from pushpull.targets.robotarium.drive import (
    Driver,
    Limits,
    Rps,
    draw_regions,
    go_to,
    make_robotarium,
    startup_iterations,
)

# m between centres the barrier keeps: the collision points of 1.x and 2.x (0.025 m ahead of
# the centres, a collision within 0.135 m) stay apart whatever the headings from
# 0.135 + 2 * 0.025 = 0.185 m; 0.015 m more for what one step of a unicycle can lose.
SAFETY_RADIUS = 0.2
BARRIER_GAIN = 100.0  # the library's default
WHEEL_MARGIN = 0.98  # commands stay within 98% of each limit


class RobotariumRobots:
    """Robots started at `poses` [3, N] in the arena `bounds` (xmin, ymin, xmax, ymax).

    `start` makes the library's Robotarium (its start-up phase seeded with `startup_seed`),
    reads its limits (handed to `on_limits`, which may refuse them), and drives the robots to
    their starts where the library left them short; `poses` calls `get_poses()` once per
    `step()`; `drive` applies the barrier certificate, the si-to-uni mapping and the wheel
    limits (`drive.Driver`) and steps. Nothing sleeps unless `real_time`. `keep` keeps every
    pose read, in `read`. With `show`, the figure outlines `regions` and fills `obstacles`
    ([{center, radius}]).
    """

    def __init__(
        self,
        rps: Rps,
        poses: np.ndarray,
        bounds: tuple,
        regions: dict[str, dict],
        startup_seed: int,
        show: bool = False,
        real_time: bool = False,
        safety_radius: float = SAFETY_RADIUS,
        barrier_gain: float = BARRIER_GAIN,
        margin: float = WHEEL_MARGIN,
        on_limits: Callable[[Limits], None] | None = None,
        keep: bool = False,
        obstacles: list[dict] | None = None,
    ):
        self.rps = rps
        self.initial = np.asarray(poses, dtype=float)
        self.bounds = tuple(bounds)
        self.regions = regions
        self.obstacles = obstacles or []
        self.startup_seed = startup_seed
        self.show = show
        self.real_time = real_time
        self.safety_radius = safety_radius
        self.barrier_gain = barrier_gain
        self.margin = margin
        self.on_limits = on_limits
        self.keep = keep
        self.read: list[np.ndarray] = []
        self.robotarium: Any = None
        self.driver: Driver | None = None
        self.time_step = Limits().time_step
        self._poses: np.ndarray | None = None
        self._fresh = False  # whether get_poses() may be called (a step() came after the last)
        self.get_poses_calls = 0
        self.step_calls = 0
        self.to_start = 0  # iterations go_to took to bring the robots to their starts
        self.startup_iterations = 0  # iterations the library's start-up phase took
        self.startup_output: list[str] = []  # what the library printed while starting

    def start(self) -> np.ndarray:
        library = f"rps {self.rps.version} ({self.rps.generation})"
        n = self.initial.shape[1]
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed):
            self.robotarium = make_robotarium(
                self.rps,
                seed=self.startup_seed,
                number_of_robots=n,
                show_figure=self.show,
                sim_in_real_time=self.real_time,
                initial_conditions=self.initial.copy(),
            )
        self.startup_output = [ln for ln in printed.getvalue().splitlines() if ln.strip()]
        self.startup_iterations = startup_iterations(self.robotarium)
        limits = Limits.of(self.robotarium, library)
        if self.on_limits is not None:
            self.on_limits(limits)
        self.time_step = limits.time_step
        self.driver = Driver(
            self.rps,
            limits,
            self.bounds,
            safety_radius=self.safety_radius,
            barrier_gain=self.barrier_gain,
            margin=self.margin,
        )
        if self.show:
            draw_regions(self.robotarium, self.regions, self.obstacles)
        self.get_poses_calls = 1
        self.step_calls = 0
        self.read = []
        x = np.array(self.robotarium.get_poses(), dtype=float)
        # Where the library left the robots off their starts (2.x stops within a few cm of
        # them), or a testbed did not place them there, drive them there first.
        self._poses, self.to_start = go_to(self.robotarium, self.driver, x, self.initial[:2])
        self.get_poses_calls += self.to_start
        self.step_calls += self.to_start
        self._fresh = False
        return self._kept(self._poses)

    def _kept(self, x: np.ndarray) -> np.ndarray:
        if self.keep:
            self.read.append(x.copy())
        return x

    def poses(self) -> np.ndarray:
        if self.robotarium is None or self.driver is None:
            raise RuntimeError("RobotariumRobots.poses() before start()")
        if self._fresh:
            self._poses = np.array(self.robotarium.get_poses(), dtype=float)
            self.get_poses_calls += 1
            self._fresh = False
            self.driver.stats.check_poses(self._poses, self.driver.limits)
            self._kept(self._poses)
        assert self._poses is not None
        return self._poses

    def drive(self, velocity: np.ndarray) -> None:
        if self._poses is None or self._fresh or self.driver is None:
            raise RuntimeError("RobotariumRobots.drive() needs the poses read since the last")
        dxu = self.driver.command(velocity, self._poses)
        self.robotarium.set_velocities(np.arange(dxu.shape[1]), dxu.copy())
        self.robotarium.step()
        self.step_calls += 1
        self._fresh = True

    def stop(self) -> None:
        # The library moves the robots only in step(): zero commands until the next one.
        if self.robotarium is not None:
            n = self.initial.shape[1]
            self.robotarium.set_velocities(np.arange(n), np.zeros((2, n)))

    def report(self) -> dict[str, Any]:
        """What the run did on the Robotarium: library, limits, commands, violations.

        Runs the library's own end-of-script check (`debug()` or `call_at_scripts_end()`),
        keeping what it prints under `library_report`.
        """
        if self.robotarium is None or self.driver is None:
            raise RuntimeError("RobotariumRobots.report() before a run")
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            self.rps.finish(self.robotarium)
        st, lim = self.driver.stats, self.driver.limits
        return {
            "library": {
                "distribution": "robotarium-python-simulator",
                "version": self.rps.version,
                "generation": self.rps.generation,
                "end_call": self.rps.finish_name,
            },
            "iterations": st.iterations,
            "startup_iterations": self.startup_iterations,
            "to_start": self.to_start,
            "testbed_seconds": round((self.startup_iterations + st.iterations) * lim.time_step, 1),
            "limits": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(lim).items()},
            "barrier": {"safety_radius": self.safety_radius, "gain": self.barrier_gain},
            "factories": st.used,
            "commands": {
                "max_linear": st.max_linear,
                "max_angular": st.max_angular,
                "max_wheel": st.max_wheel,
            },
            "violations": {
                "boundary": st.boundary,
                "collision": st.collision,
                "actuator": st.actuator,
                "barrier_failures": st.barrier_failures,
            },
            "closest_approach": _finite(st.closest),
            "closest_to_wall": _finite(st.closest_wall),
            "startup_output": self.startup_output,
            "library_report": [ln for ln in out.getvalue().splitlines() if ln.strip()],
        }


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None
