"""Behaviours that respond to places: StayNear, GoToGoal, AvoidObstacle."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from pushpull.behaviors.base import Behavior, unit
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
    Params = AvoidObstacleParams
    formula = (
        "inside for d <= r; (max - d) / (max - r) for r < d <= max; else 0, away from the centre "
        "(r = radius + margin; max = r + sphere, or sphere when measured from the centre)"
    )

    def contributes(self) -> bool:
        return len(self.world.obstacle_radii) > 0

    def __call__(self, p: Percepts) -> np.ndarray:
        pos = p.pos[:, self.agents]
        out = np.zeros(pos.shape)
        prm = self.params
        for c, radius in zip(self.world.obstacle_centers, self.world.obstacle_radii, strict=True):
            r = radius + prm.margin
            top = r + prm.sphere if prm.measured_from == "surface" else prm.sphere
            direction, d = unit(pos - c)
            ramp = (top - d) / (top - r) if top > r else np.zeros_like(d)
            mag = np.where(d <= r, prm.inside, np.where(d <= top, ramp, 0.0))
            out += direction * mag[..., None]
        return out
