"""A shepherd after Strömbom et al. (2014), "Solving the shepherding problem".

The shepherd looks at the group it sees (its centroid c and its N members). When some member
is farther from c than f(N) = r_a * N^(2/3), the group is split (`group_split` holds) and the
shepherd collects: it heads for a point r_a behind the furthest member, on the line from c
through it, so that the straggler is pushed back toward the others. Otherwise it drives: it
heads for a point r_a * sqrt(N) behind c, on the far side from the goal. A mission switches
between the two with `group_split` (see missions/pusher.yaml).

With `stragglers: behind` only members on the far side of c from the goal can be stragglers:
in a push-and-pull team the shills pull the front members ahead, and collecting those would
push them back (see missions/pusher_rear.yaml).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pushpull.behaviors import Behavior, unit
from pushpull.behaviors.base import unit_xy
from pushpull.parameters import param
from pushpull.triggers import Trigger
from pushpull.world import Percepts
from pushpull_herding.group import (
    Group,
    GroupParams,
    GroupSense,
    ScalarGroup,
    ShepherdParams,
    region,
)

if TYPE_CHECKING:
    from pushpull.runtime.scalarpercepts import ScalarPercepts, Vec


@dataclass(frozen=True, kw_only=True)
class DriveParams(ShepherdParams):
    distance: float | None = param(
        None,
        ge=0,
        description="distance of the driving point behind the centroid (m); "
        "spacing * sqrt(N) when omitted",
    )


class Drive(Behavior):
    """Head for the driving point behind the group's centroid, on the far side from the goal."""

    name = "Drive"
    Params = DriveParams
    formula = (
        "1 toward c + D * unit(c - goal), c = centroid of the N counted robots, "
        "D = distance or spacing * sqrt(N); 0 when none is counted or one is within halt_within"
    )
    examples = (
        {"role": "mark", "ignore_in": "goal"},
        {"distance": 6.0, "view": 15.0, "halt_within": 6.0},
    )

    def __init__(self, params, world, agents):
        super().__init__(params, world, agents)
        self.sense = GroupSense(params, world, agents)
        self.goal = region(world, params.goal, "goal").center
        self.goal_xy = tuple(self.goal.tolist())  # the kernel's, as Python floats

    def __call__(self, p: Percepts) -> np.ndarray:
        g = self.sense(p)
        prm = self.params
        dist = prm.distance if prm.distance is not None else prm.spacing * np.sqrt(g.count)
        away, _ = unit(g.centroid - self.goal)
        target = g.centroid + np.asarray(dist)[..., None] * away
        return _toward(target, p, self.agents, g, self.params.halt_within)

    def kernel(self, s: ScalarPercepts) -> list[Vec]:
        prm = self.params
        g0, g1 = self.goal_xy
        x, y = s.x, s.y
        out: list[Vec] = []
        for i, g in enumerate(self.sense.kernel(s), self.agents.start):  # one per observer
            if not _moves(g, x[i], y[i], x, y, prm.halt_within):
                out.append((0.0, 0.0))
                continue
            dist = prm.distance if prm.distance is not None else prm.spacing * math.sqrt(g.count)
            ax, ay, _ = unit_xy(g.cx - g0, g.cy - g1)
            ux, uy, _ = unit_xy((g.cx + dist * ax) - x[i], (g.cy + dist * ay) - y[i])
            out.append((ux, uy))
        return out


@dataclass(frozen=True, kw_only=True)
class CollectParams(ShepherdParams):
    distance: float | None = param(
        None,
        ge=0,
        description="distance of the collecting point behind the furthest robot (m); "
        "spacing when omitted",
    )


class Collect(Behavior):
    """Head for the collecting point behind the robot furthest from the group's centroid."""

    name = "Collect"
    Params = CollectParams
    formula = (
        "1 toward f + D * unit(f - c), f = the counted robot furthest from their centroid c, "
        "D = distance or spacing; 0 when there is no straggler or one is within halt_within"
    )
    examples = (
        {"role": "mark", "ignore_in": "goal"},
        {"distance": 2.0, "view": 30.0, "halt_within": 6.0, "stragglers": "behind"},
    )

    def __init__(self, params, world, agents):
        super().__init__(params, world, agents)
        self.sense = GroupSense(params, world, agents)

    def __call__(self, p: Percepts) -> np.ndarray:
        g = self.sense(p)
        far, _ = g.furthest()
        prm = self.params
        out, _ = unit(far - g.centroid)
        target = far + (prm.distance if prm.distance is not None else prm.spacing) * out
        step = _toward(target, p, self.agents, g, self.params.halt_within)
        return np.where(g.candidates.any(axis=2)[..., None], step, 0.0)

    def kernel(self, s: ScalarPercepts) -> list[Vec]:
        prm = self.params
        behind = prm.distance if prm.distance is not None else prm.spacing
        x, y = s.x, s.y
        out: list[Vec] = []
        for i, g in enumerate(self.sense.kernel(s), self.agents.start):  # one per observer
            at, _ = g.furthest(x, y)
            if at is None or not _moves(g, x[i], y[i], x, y, prm.halt_within):
                out.append((0.0, 0.0))
                continue
            fx, fy = x[at], y[at]
            ox, oy, _ = unit_xy(fx - g.cx, fy - g.cy)
            ux, uy, _ = unit_xy((fx + behind * ox) - x[i], (fy + behind * oy) - y[i])
            out.append((ux, uy))
        return out


def _toward(target, p: Percepts, agents: slice, g: Group, halt_within: float | None):
    """1 toward `target`; 0 when nobody is counted or, with `halt_within`, someone is that close."""
    pos = p.pos[:, agents]
    direction, _ = unit(target - pos)
    move = g.count > 0
    if halt_within is not None:
        move = move & (g.closest(pos) > halt_within)
    return np.where(move[..., None], direction, 0.0)


def _moves(g: ScalarGroup, xi: float, yi: float, x: list, y: list, halt_within: float | None):
    """`_toward`'s condition for one observer at (xi, yi): someone is counted and, with
    `halt_within`, nobody counted is that close."""
    if g.count == 0:
        return False
    return halt_within is None or g.closest(xi, yi, x, y) > halt_within


class GroupSplit(Trigger):
    """The group is split: a straggler is farther than f(N) = spacing * N^(2/3) from the centroid.

    Stragglers are the counted robots, or with `stragglers: behind` those on the far side of the
    centroid from the goal.
    """

    name = "group_split"
    Params = GroupParams
    formula = (
        "max over stragglers j of |x_j - c| > spacing * N^(2/3), N = robots counted "
        "(false when there is no straggler)"
    )
    examples = (
        {"role": "mark", "ignore_in": "goal"},
        {"spacing": 2.0, "view": 40.0, "stragglers": "behind"},
    )

    def __init__(self, params, world, agents, states):
        super().__init__(params, world, agents, states)
        self.sense = GroupSense(params, world, agents)

    def __call__(self, p: Percepts) -> np.ndarray:
        g = self.sense(p)
        _, d = g.furthest()
        return (g.count > 0) & (d > self.sense.limits[g.count])

    def kernel(self, s: ScalarPercepts) -> list[bool]:
        x, y, limit = s.x, s.y, self.sense.limit_list
        out = []
        for g in self.sense.kernel(s):
            _, d = g.furthest(x, y)
            out.append(g.count > 0 and d > limit[g.count])
        return out

    def describe(self) -> str:
        return f"{self.params.role}s split"
