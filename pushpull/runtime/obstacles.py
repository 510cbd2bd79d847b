"""The circular obstacles of a batch of trials, which may differ from one trial to the next.

A scenario's obstacles are the same in every trial. An experiment whose conditions differ only
in their obstacles runs them as one batch (pushpull.experiment.runner): then each trial has its
own. Either way the code that uses obstacles (line of sight, AvoidObstacle, the simulator's
walls) asks `World.obstacles(batch)` for an `Obstacles`: K slots per trial, a slot either
holding an obstacle or empty (a trial with fewer obstacles than another), and computes with
each slot's centre and radius: one number when every trial has the same (`varies` False, the
arithmetic of a single world), one per trial otherwise. An empty slot hides nothing, repels
nothing and stops nobody, so a trial's numbers are the same bit for bit whatever batch it runs
in (tests/test_experiment_batching.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Obstacles:
    """K obstacle slots for each of B trials."""

    centers: np.ndarray  # [B, K, 2]
    radii: np.ndarray  # [B, K]
    present: np.ndarray  # [B, K] bool: the slot holds an obstacle in that trial
    varies: bool  # whether trials differ (else every slot is present in every trial)

    @classmethod
    def same(cls, centers: np.ndarray, radii: np.ndarray, batch: int) -> Obstacles:
        """Every trial with the same obstacles: centers [K, 2], radii [K]."""
        k = len(radii)
        c = np.broadcast_to(np.asarray(centers, float).reshape(k, 2), (batch, k, 2))
        r = np.broadcast_to(np.asarray(radii, float), (batch, k))
        return cls(c, r, np.ones((batch, k), dtype=bool), False)

    @classmethod
    def per_trial(cls, trials: list[tuple[np.ndarray, np.ndarray]]) -> Obstacles:
        """Each trial its own obstacles: a (centers [K_b, 2], radii [K_b]) pair per trial."""
        batch, k = len(trials), max((len(r) for _, r in trials), default=0)
        centers, radii = np.zeros((batch, k, 2)), np.zeros((batch, k))
        present = np.zeros((batch, k), dtype=bool)
        for b, (c, r) in enumerate(trials):
            n = len(r)
            centers[b, :n], radii[b, :n], present[b, :n] = np.reshape(c, (n, 2)), r, True
        same = all(
            len(r) == k and np.array_equal(c, trials[0][0]) and np.array_equal(r, trials[0][1])
            for c, r in trials
        )
        return cls(centers, radii, present, not same)

    def __len__(self) -> int:
        return self.radii.shape[1]

    @property
    def batch(self) -> int:
        return self.radii.shape[0]

    def slot(self, k: int, shape: tuple[int, ...] = ()) -> tuple:
        """Slot k's centre x, centre y, radius and whether present: Python floats (and True)
        when every trial has the same, else [B, *shape] arrays (shape of ones, to broadcast)."""
        if not self.varies:
            cx, cy = self.centers[0, k]
            return float(cx), float(cy), float(self.radii[0, k]), True
        at = (slice(None), *([None] * len(shape)))
        c = self.centers[:, k]
        return c[:, 0][at], c[:, 1][at], self.radii[:, k][at], self.present[:, k][at]

    def center(self, k: int) -> np.ndarray:
        """Slot k's centre: [2] when every trial has the same, else [B, 1, 2] (one per trial,
        to broadcast against [B, n, 2] positions)."""
        return self.centers[0, k] if not self.varies else self.centers[:, k, None]

    def trial(self, b: int) -> tuple[np.ndarray, np.ndarray]:
        """Trial b's own obstacles: centers [K_b, 2], radii [K_b]."""
        keep = self.present[b]
        return self.centers[b][keep], self.radii[b][keep]
