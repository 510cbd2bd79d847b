"""Behaviours that respond to other robots: Repel, FollowShill, Pursue."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pushpull.behaviors.base import EPS, Behavior, area_xy, indices, unit, unit_xy
from pushpull.parameters import param

if TYPE_CHECKING:  # annotations only: validation need not import the world
    from pushpull.runtime.scalarpercepts import ScalarPercepts, Vec
    from pushpull.world import Percepts


@dataclass(frozen=True, kw_only=True)
class RepelParams:
    sphere: float = param(gt=0, description="R: radius of the repulsion sphere (m)")
    roles: list[str] | None = param(
        None, description="roles of the robots that repel (all robots when omitted)"
    )


class Repel(Behavior[RepelParams]):
    """Move away from each seen robot closer than the sphere; the vectors of all are summed."""

    name = "Repel"
    per_trial_obstacles = True
    Params = RepelParams
    formula = "sum over seen robots j with d < R of (R - d) / R, away from j"

    def __init__(self, params, world, agents):
        super().__init__(params, world, agents)
        self.cols = self.columns(params.roles)
        self.col_list = indices(self.cols, world.n_agents)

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

    def kernel(self, s: ScalarPercepts) -> list[Vec]:
        ox, oy, d, seen = s.geometry()
        r = self.params.sphere
        cols = range(len(s.x)) if len(self.col_list) == len(s.x) else self.col_list
        out = []
        for i in range(self.agents.start, self.agents.stop):
            di, vi, oxi, oyi = d[i], seen[i], ox[i], oy[i]
            sx = sy = 0.0
            for j in cols:  # in column order, one term at a time, as the dense sum adds
                dj = di[j]
                if vi[j] and dj < r and dj > EPS:
                    w = (r - dj) / (r * dj)
                    sx += w * oxi[j]
                    sy += w * oyi[j]
            out.append((sx, sy))
        return out


@dataclass(frozen=True, kw_only=True)
class FollowShillParams:
    sphere: float = param(gt=0, description="R_S: radius of the attraction sphere (m)")
    role: str = param("shill", description="the role whose closest seen member is followed")


class FollowShill(Behavior[FollowShillParams]):
    """Move toward the closest seen robot of a role (the shill), more strongly the farther it is."""

    name = "FollowShill"
    per_trial_obstacles = True
    Params = FollowShillParams
    formula = "d / R_S toward the closest seen shill for d <= R_S, else 0"

    def __init__(self, params, world, agents):
        super().__init__(params, world, agents)
        self.cols = self.columns([params.role], field="role")
        self.col_list = indices(self.cols, world.n_agents)

    def __call__(self, p: Percepts) -> np.ndarray:
        r = self.params.sphere
        # The closest seen shill counts only within R_S, so the search stops there.
        dmin, offset = p.nearest(self.agents, self.cols, r)
        toward = -offset  # [B, n, 2]
        # d / R_S along the unit vector toward / d (zero when unseen, beyond R_S, or at d = 0).
        scale = np.divide(1.0, r, out=np.zeros(dmin.shape), where=(dmin <= r) & (dmin > EPS))
        return toward * scale[..., None]

    def kernel(self, s: ScalarPercepts) -> list[Vec]:
        ox, oy, d, seen = s.geometry()
        r = self.params.sphere
        inv = 1.0 / r
        out: list[Vec] = []
        for i in range(self.agents.start, self.agents.stop):
            best, at = math.inf, -1
            di, vi = d[i], seen[i]
            for j in self.col_list:  # the closest seen, the lowest column on a tie
                dj = di[j]
                if vi[j] and dj <= r and dj < best:
                    best, at = dj, j
            if at < 0:  # nobody within R_S: (-0 * 0) as numpy's -offset * 0 gives
                out.append((-0.0 * 0.0, -0.0 * 0.0))
                continue
            scale = inv if best <= r and best > EPS else 0.0
            out.append((-ox[i][at] * scale, -oy[i][at] * scale))
        return out


@dataclass(frozen=True, kw_only=True)
class PursueParams:
    distance: float = param(ge=0, description="pursuit distance behind the centroid (m)")
    view: float | None = param(
        None,
        gt=0,
        description="only marks within this distance count (m); all when omitted",
    )
    role: str = param("mark", description="the role whose centroid is pursued")
    goal: str = param("goal", description="the region the group is pushed toward")
    ignore_in: str | None = param(
        None, description="a region whose occupants do not count (for example the goal)"
    )


class Pursue(Behavior[PursueParams]):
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
        self.col_list = indices(self.cols, world.n_agents)
        # The kernel's numbers, as Python floats (the regions do not change).
        self.goal_xy = tuple(self.goal.tolist())
        self.ignore_area = None if self.ignore is None else area_xy(self.ignore)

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

    def kernel(self, s: ScalarPercepts) -> list[Vec]:
        _, _, d, seen = s.geometry()
        prm = self.params
        view = prm.view
        x, y = s.x, s.y
        cols = self.col_list
        if self.ignore_area is not None:
            c0, c1, r2 = self.ignore_area
            keep = [(x[j] - c0) * (x[j] - c0) + (y[j] - c1) * (y[j] - c1) > r2 for j in cols]
        else:
            keep = [True] * len(cols)
        g0, g1 = self.goal_xy
        out: list[Vec] = []
        for i in range(self.agents.start, self.agents.stop):
            di, vi = d[i], seen[i]
            picked = [
                j
                for k, j in enumerate(cols)
                if vi[j] and (view is None or di[j] <= view) and keep[k]
            ]
            if not picked:
                out.append((0.0, 0.0))
                continue
            w = 1.0 / len(picked)
            cx = cy = 0.0
            for j in picked:  # sum of w * x_j, one term at a time
                cx += w * x[j]
                cy += w * y[j]
            ax, ay, _ = unit_xy(cx - g0, cy - g1)
            tx, ty = cx + prm.distance * ax, cy + prm.distance * ay
            ux, uy, _ = unit_xy(tx - x[i], ty - y[i])
            out.append((ux, uy))
        return out
