"""Behaviours that respond to places: StayNear, GoToGoal, AvoidObstacle, SwirlObstacle."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from pushpull.behaviors.base import EPS, Behavior, unit

if TYPE_CHECKING:  # annotations only: validation need not import the world
    from pushpull.world import Percepts


class StayNearParams(BaseModel):
    model_config = ConfigDict(extra="forbid", defer_build=True)
    anchors: list[str] = Field(
        default_factory=lambda: ["start", "goal"], min_length=1, description="regions to stay near"
    )
    radius: float = Field(gt=0, description="R_R: radius within which an anchor attracts (m)")


class StayNear(Behavior):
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

    def __call__(self, p: Percepts) -> np.ndarray:
        out = np.zeros((p.pos.shape[0], self.n, 2))
        r = self.params.radius
        for c in self.centers:
            direction, d = unit(c - p.pos[:, self.agents])
            out += direction * np.where(d <= r, d / r, 0.0)[..., None]
        return out


class GoToGoalParams(BaseModel):
    model_config = ConfigDict(extra="forbid", defer_build=True)
    goal: str = Field(default="goal", description="the region to head for")


class GoToGoal(Behavior):
    """Head straight for the centre of a region."""

    name = "GoToGoal"
    per_trial_obstacles = True
    Params = GoToGoalParams
    formula = "1 toward the goal's centre (0 at the centre)"

    def __init__(self, params, world, agents):
        super().__init__(params, world, agents)
        self.center = self.region(params.goal, "goal").center

    def __call__(self, p: Percepts) -> np.ndarray:
        return unit(self.center - p.pos[:, self.agents])[0]


class AvoidObstacleParams(BaseModel):
    model_config = ConfigDict(extra="forbid", defer_build=True)
    sphere: float = Field(gt=0, description="max: radius of the obstacle detection sphere (m)")
    margin: float = Field(default=0.0, ge=0, description="safety margin added to the radius (m)")
    measured_from: Literal["surface", "center"] = Field(
        default="surface",
        description="whether the sphere reaches past the obstacle's surface or its centre",
    )
    inside: float = Field(
        default=1e6, gt=0, description="magnitude standing in for 'infinite' within r"
    )


class AvoidObstacle(Behavior):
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


def _magnitude(d: np.ndarray, r, top, inside: float) -> np.ndarray:
    """MissionLab's obstacle magnitude: `inside` within r, 1 to 0 from r to top, then 0 (r and
    top numbers, or per-trial arrays that broadcast against d)."""
    ramp = np.divide(top - d, top - r, out=np.zeros(d.shape), where=top > r)
    return np.where(d <= r, inside, np.where(d <= top, ramp, 0.0))


class SwirlObstacleParams(BaseModel):
    model_config = ConfigDict(extra="forbid", defer_build=True)
    sphere: float = Field(gt=0, description="the zone beyond radius + margin where it acts (m)")
    margin: float = Field(default=0.0, ge=0, description="safety margin added to the radius (m)")
    inside: float = Field(
        default=1e6, gt=0, description="magnitude standing in for 'infinite' within r"
    )


class SwirlObstacle(Behavior):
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
        self.last = None
        self.heading = None

    def __call__(self, p: Percepts) -> np.ndarray:
        pos = p.pos[:, self.agents]
        if self.heading is None:
            self.heading = np.zeros(pos.shape)
            self.heading[..., 0] = 1.0
        else:
            step, length = unit(pos - self.last)
            self.heading = np.where((length > EPS)[..., None], step, self.heading)
        self.last = pos.copy()
        hx, hy = self.heading[..., 0], self.heading[..., 1]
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
