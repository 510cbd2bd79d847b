"""Wander: the noise schema."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from pushpull.behaviors.base import Behavior, noise_directions
from pushpull.parameters import param

if TYPE_CHECKING:  # annotations only: validation need not import the world
    from pushpull.runtime.scalarpercepts import ScalarPercepts, Vec
    from pushpull.world import Percepts


@dataclass(frozen=True, kw_only=True)
class WanderParams:
    persistence: float = param(
        1.0,
        ge=0.0,
        description="geometric: mean number of steps a direction is held (1: a new one every "
        "step); fixed: MissionLab's persistence, a direction held for persistence + 1 steps",
    )
    hold: Literal["geometric", "fixed"] = param(
        "geometric",
        description="geometric: each step a new direction with probability 1 / persistence; "
        "fixed: MissionLab's NOISE, a new direction at the first step and every persistence + 1 "
        "steps after",
    )

    def __post_init__(self) -> None:
        if self.hold == "geometric" and self.persistence < 1.0:
            raise ValueError(
                f"persistence {self.persistence:g} is a mean hold under hold: geometric, so it "
                "is at least 1 (a new direction every step)"
            )
        if self.hold == "fixed" and self.persistence != int(self.persistence):
            raise ValueError(
                f"persistence {self.persistence:g} counts steps under hold: fixed: give a whole "
                "number (0: a new direction every step)"
            )


class Wander(Behavior[WanderParams]):
    """A unit vector in a random direction, held for some steps.

    `hold: geometric`: each step an agent keeps its direction with probability
    1 - 1/persistence, so directions are held for a geometric number of steps (mean
    `persistence`) and agents do not change direction in lockstep.
    `hold: fixed`: MissionLab's NOISE schema: a counter that draws a new direction when it has
    reached `persistence`, so each direction is held for exactly persistence + 1 steps, counted
    from the run's first step.
    """

    name = "Wander"
    per_trial_obstacles = True
    Params = WanderParams
    formula = (
        "1 in a uniformly random direction, held for a mean of `persistence` steps (geometric) "
        "or exactly `persistence` + 1 steps (fixed)"
    )

    def __init__(self, params, world, agents):
        super().__init__(params, world, agents)
        # Only a held direction is state; a fresh direction every step needs none.
        self.every_step = (params.hold == "geometric" and params.persistence == 1.0) or (
            params.hold == "fixed" and params.persistence == 0
        )
        self.stateful = not self.every_step

    def reset(self, batch: int) -> None:
        self.direction: np.ndarray | None = None  # the directions held
        self.held: list[Vec] | None = None  # the kernel's directions

    def __call__(self, p: Percepts) -> np.ndarray:
        u = p.noise[:, self.agents]
        # Under a fixed hold directions are drawn only at steps 0, h, 2h, ... (h = persistence
        # + 1); a step asked again (robots moving one at a time) gets the same answer.
        direction = self.direction
        if (
            self.params.hold == "fixed"
            and direction is not None
            and p.step % (int(self.params.persistence) + 1)
        ):
            return direction
        fresh = noise_directions(u)
        if direction is None or self.every_step or self.params.hold == "fixed":
            direction = fresh
        else:
            redraw = u[..., 1] < 1.0 / self.params.persistence
            direction = np.where(redraw[..., None], fresh, direction)
        self.direction = direction
        return direction

    def kernel(self, s: ScalarPercepts) -> list[Vec]:
        prm = self.params
        lo, hi = self.agents.start, self.agents.stop
        held = self.held
        if prm.hold == "fixed" and held is not None and s.step % (int(prm.persistence) + 1):
            return held
        fresh = s.directions[lo:hi]
        if held is None or self.every_step or prm.hold == "fixed":
            new = fresh
        else:
            cut = 1.0 / prm.persistence
            noise = s.noise[lo:hi]
            new = [f if u[1] < cut else o for f, u, o in zip(fresh, noise, held, strict=True)]
        self.held = new
        return new
