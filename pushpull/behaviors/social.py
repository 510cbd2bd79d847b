"""Behaviours that respond to other robots: Repel, FollowShill, Pursue."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from pushpull.behaviors.base import EPS, Behavior, unit

if TYPE_CHECKING:  # annotations only: validation need not import the world
    from pushpull.world import Percepts


class RepelParams(BaseModel):
    model_config = ConfigDict(extra="forbid", defer_build=True)
    sphere: float = Field(gt=0, description="R: radius of the repulsion sphere (m)")
    roles: list[str] | None = Field(
        default=None, description="roles of the robots that repel (all robots when omitted)"
    )


class Repel(Behavior):
    """Move away from each seen robot closer than the sphere; the vectors of all are summed."""

    name = "Repel"
    per_trial_obstacles = True
    Params = RepelParams
    formula = "sum over seen robots j with d < R of (R - d) / R, away from j"

    def __init__(self, params, world, agents):
        super().__init__(params, world, agents)
        self.cols = self.columns(params.roles)

    def contributes(self) -> bool:
        # Zero unless some robot has another robot of the roles to be repelled by.
        others = np.arange(self.world.n_agents)[self.cols]
        mine = (others >= self.agents.start) & (others < self.agents.stop)
        return len(others) > 0 and (self.n > 1 or not mine.all())

    def __call__(self, p: Percepts) -> np.ndarray:
        r = self.params.sphere
        near = p.pairs(self.agents, self.cols, r)
        d = near.dist
        close = near.visible & (d < r) & (d > EPS)
        # (R - d) / R along the unit vector offset / d.
        weight = np.divide(r - d, r * d, out=np.zeros(d.shape), where=close)
        return near.sum(weight)


class FollowShillParams(BaseModel):
    model_config = ConfigDict(extra="forbid", defer_build=True)
    sphere: float = Field(gt=0, description="R_S: radius of the attraction sphere (m)")
    role: str = Field(default="shill", description="the role whose closest seen member is followed")


class FollowShill(Behavior):
    """Move toward the closest seen robot of a role (the shill), more strongly the farther it is."""

    name = "FollowShill"
    per_trial_obstacles = True
    Params = FollowShillParams
    formula = "d / R_S toward the closest seen shill for d <= R_S, else 0"

    def __init__(self, params, world, agents):
        super().__init__(params, world, agents)
        self.cols = self.columns([params.role], field="role")

    def __call__(self, p: Percepts) -> np.ndarray:
        r = self.params.sphere
        # The closest seen shill counts only within R_S, so the search stops there.
        dmin, offset = p.nearest(self.agents, self.cols, r)
        toward = -offset  # [B, n, 2]
        # d / R_S along the unit vector toward / d (zero when unseen, beyond R_S, or at d = 0).
        scale = np.divide(1.0, r, out=np.zeros(dmin.shape), where=(dmin <= r) & (dmin > EPS))
        return toward * scale[..., None]


class PursueParams(BaseModel):
    model_config = ConfigDict(extra="forbid", defer_build=True)
    distance: float = Field(ge=0, description="pursuit distance behind the centroid (m)")
    view: float | None = Field(
        default=None,
        gt=0,
        description="only marks within this distance count (m); all when omitted",
    )
    role: str = Field(default="mark", description="the role whose centroid is pursued")
    goal: str = Field(default="goal", description="the region the group is pushed toward")
    ignore_in: str | None = Field(
        default=None, description="a region whose occupants do not count (for example the goal)"
    )


class Pursue(Behavior):
    """Head for the point `distance` behind the centroid of the seen marks, as seen from the goal."""

    name = "Pursue"
    per_trial_obstacles = True
    Params = PursueParams
    formula = (
        "1 toward c + distance * unit(c - goal), c = centroid of the seen marks in view; "
        "0 when none is seen"
    )

    def __init__(self, params, world, agents):
        super().__init__(params, world, agents)
        self.cols = self.columns([params.role], field="role")
        self.goal = self.region(params.goal, "goal").center
        self.ignore = (
            None if params.ignore_in is None else self.region(params.ignore_in, "ignore_in")
        )

    def __call__(self, p: Percepts) -> np.ndarray:
        cols, view = self.cols, self.params.view
        # Without a view every mark counts: all pairs (cheap, pushers being few).
        near = p.pairs(self.agents, cols, view)
        seen = near.visible
        if view is not None:
            seen = seen & (near.dist <= view)
        pos = p.pos[:, cols]
        if self.ignore is not None:
            rel = pos - self.ignore.center
            outside = rel[..., 0] ** 2 + rel[..., 1] ** 2 > self.ignore.radius**2  # [B, m]
            seen = seen & near.columns(outside)
        count = near.count(seen)  # [B, n]
        w = seen / near.rows(np.maximum(count, 1))
        centroid = near.sum(w, pos)
        away, _ = unit(centroid - self.goal)
        target = centroid + self.params.distance * away
        direction, _ = unit(target - p.pos[:, self.agents])
        return np.where((count > 0)[..., None], direction, 0.0)
