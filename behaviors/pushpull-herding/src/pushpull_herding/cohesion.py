"""Cohesion: robots attracted to one another (a selfish-herd rule)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pushpull.behaviors import Behavior, unit
from pushpull.behaviors.base import indices, unit_xy
from pushpull.parameters import param
from pushpull.world import Percepts
from pushpull_herding.group import weighted_sum

if TYPE_CHECKING:
    from pushpull.runtime.scalarpercepts import ScalarPercepts, Vec


@dataclass(frozen=True, kw_only=True)
class CohesionParams:
    sphere: float | None = param(
        None, gt=0, description="only robots this close attract (m); all seen when omitted"
    )
    neighbors: int | None = param(
        None,
        ge=1,
        description="only the k nearest of those attract (the selfish herd); all when omitted",
    )
    roles: list[str] | None = param(
        None, description="roles of the robots that attract (all robots when omitted)"
    )


class Cohesion(Behavior):
    """Move toward the centre of the nearby robots one sees: the local centre of mass.

    With `neighbors: k` this is the selfish-herd rule of Strömbom et al. (2014): each robot heads
    for the centre of its k nearest neighbours, so that the group draws together under threat.
    """

    name = "Cohesion"
    Params = CohesionParams
    formula = (
        "1 toward the centroid of the k nearest seen robots of `roles` within `sphere` "
        "(0 when none, or at the centroid)"
    )
    examples = ({"sphere": 20.0, "roles": ["mark", "shill"]}, {"neighbors": 3})

    def __init__(self, params, world, agents):
        super().__init__(params, world, agents)
        self.cols = self.columns(params.roles)
        self.col_list = indices(self.cols, world.n_agents)  # the kernel's, as Python ints

    def __call__(self, p: Percepts) -> np.ndarray:
        me, cols = self.agents, self.cols
        d = np.where(p.visible[:, me][:, :, cols], p.dist[:, me][:, :, cols], np.inf)
        if self.params.sphere is not None:
            d = np.where(d <= self.params.sphere, d, np.inf)
        k = self.params.neighbors
        if k is not None and k < d.shape[2]:
            # Keep the k smallest distances (ties broken by index, so the choice is stable).
            order = np.argsort(d, axis=2, kind="stable")
            keep = np.zeros(d.shape, dtype=bool)
            np.put_along_axis(keep, order[:, :, :k], True, axis=2)
            d = np.where(keep, d, np.inf)
        near = np.isfinite(d)
        count = near.sum(axis=2)
        w = near / np.maximum(count, 1)[..., None]
        centre = weighted_sum(w, p.pos[:, cols])
        direction, _ = unit(centre - p.pos[:, me])
        return np.where((count > 0)[..., None], direction, 0.0)

    def kernel(self, s: ScalarPercepts) -> list[Vec]:
        _, _, d, seen = s.geometry()
        x, y = s.x, s.y
        sphere, k = self.params.sphere, self.params.neighbors
        cols = self.col_list
        out: list[Vec] = []
        for i in range(self.agents.start, self.agents.stop):
            di, vi = d[i], seen[i]
            if sphere is None:
                near = [j for j in cols if vi[j]]
            else:
                near = [j for j in cols if vi[j] and di[j] <= sphere]
            if k is not None and len(near) > k:
                # The k smallest distances, ties to the lower column (a stable sort, as
                # __call__'s), then summed in column order.
                near = sorted(sorted(near, key=di.__getitem__)[:k])
            if not near:
                out.append((0.0, 0.0))
                continue
            w = 1.0 / len(near)
            cx = cy = 0.0
            for j in near:  # one term at a time, in the robots' order
                cx += w * x[j]
                cy += w * y[j]
            ux, uy, _ = unit_xy(cx - x[i], cy - y[i])
            out.append((ux, uy))
        return out
