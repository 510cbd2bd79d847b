"""Wander: the noise schema."""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from pushpull.behaviors.base import Behavior
from pushpull.world import Percepts


class WanderParams(BaseModel):
    model_config = ConfigDict(extra="forbid", defer_build=True)
    persistence: float = Field(
        default=1.0,
        ge=1.0,
        description="mean number of steps a random direction is held (1: a new one every step)",
    )


class Wander(Behavior):
    """A unit vector in a random direction, redrawn on average every `persistence` steps.

    Each step an agent keeps its direction with probability 1 - 1/persistence, so directions are
    held for a geometric number of steps and agents do not change direction in lockstep.
    """

    name = "Wander"
    Params = WanderParams
    formula = "1 in a uniformly random direction, held for a mean of `persistence` steps"

    def __init__(self, params, world, agents):
        super().__init__(params, world, agents)
        # Only a held direction is state; a fresh direction every step needs none.
        self.stateful = params.persistence > 1.0

    def reset(self, batch: int) -> None:
        self.direction = None

    def __call__(self, p: Percepts) -> np.ndarray:
        u = p.noise[:, self.agents]
        angle = 2.0 * np.pi * u[..., 0]
        fresh = np.empty(u.shape)
        np.cos(angle, out=fresh[..., 0])
        np.sin(angle, out=fresh[..., 1])
        if self.direction is None or self.params.persistence == 1.0:
            self.direction = fresh
        else:
            redraw = u[..., 1] < 1.0 / self.params.persistence
            self.direction = np.where(redraw[..., None], fresh, self.direction)
        return self.direction
