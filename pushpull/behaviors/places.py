"""Behaviours that respond to places: StayNear, GoToGoal, AvoidObstacle, SwirlObstacle."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Literal

import numpy as np

from pushpull.behaviors.base import EPS, Behavior, unit, unit_xy
from pushpull.parameters import param

if TYPE_CHECKING:  # annotations only: validation need not import the world
    from pushpull.runtime.scalarpercepts import ScalarPercepts, Vec
    from pushpull.world import Percepts


@dataclass(frozen=True, kw_only=True)
class StayNearParams:
    anchors: list[str] = param(["start", "goal"], min_length=1, description="regions to stay near")
    radius: float = param(gt=0, description="R_R: radius within which an anchor attracts (m)")


class StayNear(Behavior[StayNearParams]):
    """Drift back toward a start/goal point while within its radius (anchored wandering)."""

    name = "StayNear"
    per_trial_obstacles = True
    Params = StayNearParams
    formula = "d / R_R toward the anchor for d <= R_R, else 0 (summed over the anchors)"

    def __init__(self, params, world, agents):
        super().__init__(params, world, agents)
        self.centers = np.array(
            [self.region(a, f"anchors.{i}").center for i, a in enumerate(params.anchors)]
        )
        self.center_list = self.centers.tolist()  # the kernel's, as Python floats

    def __call__(self, p: Percepts) -> np.ndarray:
        out = np.zeros((p.pos.shape[0], self.n, 2))
        r = self.params.radius
        for c in self.centers:
            direction, d = unit(c - p.pos[:, self.agents])
            out += direction * np.where(d <= r, d / r, 0.0)[..., None]
        return out

    def kernel(self, s: ScalarPercepts) -> list[Vec]:
        r = self.params.radius
        centers = self.center_list
        out: list[Vec] = []
        for i in range(self.agents.start, self.agents.stop):
            xi, yi = s.x[i], s.y[i]
            sx = sy = 0.0
            for c0, c1 in centers:
                ux, uy, dist = unit_xy(c0 - xi, c1 - yi)
                m = dist / r if dist <= r else 0.0
                sx += ux * m
                sy += uy * m
            out.append((sx, sy))
        return out


@dataclass(frozen=True, kw_only=True)
class GoToGoalParams:
    goal: str = param("goal", description="the region to head for")


class GoToGoal(Behavior[GoToGoalParams]):
    """Head straight for the centre of a region."""

    name = "GoToGoal"
    per_trial_obstacles = True
    Params = GoToGoalParams
    formula = "1 toward the goal's centre (0 at the centre)"

    def __init__(self, params, world, agents):
        super().__init__(params, world, agents)
        self.center = self.region(params.goal, "goal").center
        self.center_xy = tuple(self.center.tolist())  # the kernel's, as Python floats

    def __call__(self, p: Percepts) -> np.ndarray:
        return unit(self.center - p.pos[:, self.agents])[0]

    def kernel(self, s: ScalarPercepts) -> list[Vec]:
        c0, c1 = self.center_xy
        out: list[Vec] = []
        for i in range(self.agents.start, self.agents.stop):
            ux, uy, _ = unit_xy(c0 - s.x[i], c1 - s.y[i])
            out.append((ux, uy))
        return out


@dataclass(frozen=True, kw_only=True)
class AvoidObstacleParams:
    sphere: float = param(gt=0, description="max: radius of the obstacle detection sphere (m)")
    margin: float = param(0.0, ge=0, description="safety margin added to the radius (m)")
    measured_from: Literal["surface", "center"] = param(
        "surface",
        description="whether the sphere reaches past the obstacle's surface or its centre",
    )
    inside: float = param(1e6, gt=0, description="magnitude standing in for 'infinite' within r")


class AvoidObstacle(Behavior[AvoidObstacleParams]):
    """Move away from obstacles within the detection sphere; the vectors of all are summed."""

    name = "AvoidObstacle"
    per_trial_obstacles = True
    Params = AvoidObstacleParams
    formula = (
        "inside for d <= r; (max - d) / (max - r) for r < d <= max; else 0, away from the centre "
        "(r = radius + margin; max = r + sphere, or sphere when measured from the centre)"
    )

    def contributes(self) -> bool:
        return self.world.has_obstacles

    def __call__(self, p: Percepts) -> np.ndarray:
        pos = p.pos[:, self.agents]
        out = np.zeros(pos.shape)
        prm = self.params
        obstacles = self.world.obstacles(pos.shape[0])
        for k in range(len(obstacles)):
            _, _, radius, present = obstacles.slot(k, (1,))
            r = radius + prm.margin
            top = r + prm.sphere if prm.measured_from == "surface" else prm.sphere
            direction, d = unit(pos - obstacles.center(k))
            mag = _magnitude(d, r, top, prm.inside)
            if present is not True:
                mag = np.where(present, mag, 0.0)  # an empty slot: nothing to avoid
            out += direction * mag[..., None]
        return out

    @cached_property
    def _slots(self) -> list[tuple]:
        """Each obstacle's centre, r, top and top - r (None when top <= r), as __call__
        derives them, for the kernel (one trial's obstacles do not change)."""
        prm = self.params
        obstacles = self.world.obstacles(1)
        slots = []
        for k in range(len(obstacles)):
            cx, cy, radius, _ = obstacles.slot(k)
            r = radius + prm.margin
            top = r + prm.sphere if prm.measured_from == "surface" else prm.sphere
            slots.append((cx, cy, r, top, top - r if top > r else None))
        return slots

    def kernel(self, s: ScalarPercepts) -> list[Vec]:
        prm = self.params
        slots = self._slots
        out: list[Vec] = []
        for i in range(self.agents.start, self.agents.stop):
            xi, yi = s.x[i], s.y[i]
            sx = sy = 0.0
            for cx, cy, r, top, span in slots:
                ux, uy, dist = unit_xy(xi - cx, yi - cy)
                if dist <= r:
                    mag = prm.inside
                elif dist <= top:
                    mag = (top - dist) / span if span is not None else 0.0
                else:
                    mag = 0.0
                sx += ux * mag
                sy += uy * mag
            out.append((sx, sy))
        return out


def _magnitude(d: np.ndarray, r, top, inside: float) -> np.ndarray:
    """MissionLab's obstacle magnitude: `inside` within r, 1 to 0 from r to top, then 0 (r and
    top numbers, or per-trial arrays that broadcast against d)."""
    ramp = np.divide(top - d, top - r, out=np.zeros(d.shape), where=top > r)
    return np.where(d <= r, inside, np.where(d <= top, ramp, 0.0))


@dataclass(frozen=True, kw_only=True)
class SwirlObstacleParams:
    sphere: float = param(gt=0, description="the zone beyond radius + margin where it acts (m)")
    margin: float = param(0.0, ge=0, description="safety margin added to the radius (m)")
    inside: float = param(1e6, gt=0, description="magnitude standing in for 'infinite' within r")


class SwirlObstacle(Behavior[SwirlObstacleParams]):
    """MissionLab's SWIRL_STATIC_OBSTACLES: around obstacles rather than away from them.

    The magnitude is AvoidObstacle's (measured from the surface). Within r the vector points
    away from the centre; in the zone it is the repulsion turned 90 degrees, toward the side
    the robot is heading: counter-clockwise when the repulsion points to the right of the
    robot's heading, clockwise otherwise (MissionLab works in the robot's own frame). The
    heading is the direction of the robot's last move (+x before its first).
    """

    name = "SwirlObstacle"
    Params = SwirlObstacleParams
    formula = (
        "AvoidObstacle's magnitude (from the surface); within r away from the centre, in the "
        "zone along the obstacle, on the side of the robot's heading"
    )
    stateful = True  # the heading is the last move, remembered

    def contributes(self) -> bool:
        return self.world.has_obstacles

    def reset(self, batch: int) -> None:
        # The positions at the last call and the headings; both None before the first.
        self.last: np.ndarray | None = None
        self.heading: np.ndarray | None = None

    def __call__(self, p: Percepts) -> np.ndarray:
        pos = p.pos[:, self.agents]
        heading, last = self.heading, self.last
        if heading is None or last is None:
            heading = np.zeros(pos.shape)
            heading[..., 0] = 1.0
        else:
            step, length = unit(pos - last)
            heading = np.where((length > EPS)[..., None], step, heading)
        self.heading = heading
        self.last = pos.copy()
        hx, hy = heading[..., 0], heading[..., 1]
        out = np.zeros(pos.shape)
        prm = self.params
        for c, radius in zip(self.world.obstacle_centers, self.world.obstacle_radii, strict=True):
            r = radius + prm.margin
            away, d = unit(pos - c)
            ax, ay = away[..., 0], away[..., 1]
            # The repulsion's side of the heading: its angle in the robot's frame is below 0
            # exactly when the cross product heading x repulsion is negative.
            ccw = hx * ay - hy * ax < 0
            tx = np.where(ccw, -ay, ay)
            ty = np.where(ccw, ax, -ax)
            within = d <= r
            vec = np.stack([np.where(within, ax, tx), np.where(within, ay, ty)], axis=-1)
            out += vec * _magnitude(d, r, r + prm.sphere, prm.inside)[..., None]
        return out
