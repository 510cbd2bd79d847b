"""The group a shepherd perceives: the seen marks, their centroid, and the furthest of them.

Each computation comes twice: batched on numpy arrays (`GroupSense.__call__`, `Group`) and for
one trial on Python floats (`GroupSense.kernel`, `ScalarGroup`), for the behaviours' scalar
kernels. The two give the same numbers bit for bit: the same IEEE operations in the same order,
every sum over robots added one term at a time from 0.0 in the robots' order (`weighted_sum`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from pushpull.behaviors import BindError
from pushpull.behaviors.base import area_xy, indices
from pushpull.errors import did_you_mean
from pushpull.parameters import param
from pushpull.world import Percepts, Region, World

if TYPE_CHECKING:
    from pushpull.runtime.scalarpercepts import ScalarPercepts


@dataclass(frozen=True, kw_only=True)
class GroupParams:
    """Which robots make up the group (shared by the shepherd's behaviours and trigger)."""

    role: str = param("mark", description="the role of the robots to be herded")
    view: float | None = param(
        None, gt=0, description="only robots this close count (m); all seen when omitted"
    )
    ignore_in: str | None = param(
        None, description="a region whose occupants no longer count (for example the goal)"
    )
    spacing: float = param(
        2.0,
        gt=0,
        description="r_a: the robots' interaction distance (m); the group's size scales with it",
    )
    goal: str = param("goal", description="the region the group is driven to")
    stragglers: Literal["any", "behind"] = param(
        "any",
        description="which robots can be stragglers: any (Strömbom), or only those on the far "
        "side of the centroid from the goal (the ones no shill pulls along)",
    )


@dataclass(frozen=True, kw_only=True)
class ShepherdParams(GroupParams):
    """GroupParams plus the shepherd's rule for holding still."""

    halt_within: float | None = param(
        None,
        gt=0,
        description="hold still while a counted robot is this close (m); never when omitted",
    )


def region(world: World, name: str, field: str) -> Region:
    """The named region, or a BindError naming the field and the regions there are."""
    if name not in world.regions:
        raise BindError(
            field, f"the scenario has no region '{name}'{did_you_mean(name, world.regions)}"
        )
    return world.regions[name]


def role_columns(world: World, role: str) -> slice:
    """The agent indices of a role, or a BindError naming the roles there are."""
    if role not in world.roles:
        raise BindError(
            "role", f"the scenario has no role '{role}'{did_you_mean(role, world.roles)}"
        )
    return world.roles[role]


def weighted_sum(w: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """[B, n, 2] sum over j of w[b, i, j] * pos[b, j] ([B, n, m] weights, [B, m, 2] positions).

    The terms are added one at a time from 0.0, column after column: np.bincount adds its
    weights in input order, so a Python loop over the robots gives the same bits (einsum's and
    sum's orders are not defined: sum adds pairwise beyond 8 terms).
    """
    b, n, m = w.shape
    slot = np.arange(b * n).repeat(m)  # (trial, observer) of each term, columns in order
    out = np.empty((b, n, 2))
    for k in range(2):
        terms = (w * pos[:, None, :, k]).ravel()
        out[..., k] = np.bincount(slot, weights=terms, minlength=b * n).reshape(b, n)
    return out


def limits(spacing: float, m: int) -> np.ndarray:
    """f(N) = spacing * N^(2/3), how far from the centroid a robot may be in a gathered group,
    for N = 0 .. m: computed once by numpy for both forms (numpy's power and Python's do not
    always round alike)."""
    return spacing * np.arange(m + 1) ** (2.0 / 3.0)


@dataclass
class Group:
    """What each observer sees of the group, for B trials and n observers."""

    seen: np.ndarray  # [B, n, m] bool: observer i counts robot j of the role
    count: np.ndarray  # [B, n] how many it counts (N)
    centroid: np.ndarray  # [B, n, 2] their centre of mass (0 when none)
    pos: np.ndarray  # [B, m, 2] positions of the role's robots
    candidates: np.ndarray  # [B, n, m] bool: the counted robots that can be stragglers

    def furthest(self) -> tuple[np.ndarray, np.ndarray]:
        """[B, n, 2] position of the candidate furthest from the centroid, [B, n] its distance.

        The distance is 0 where there is no candidate.
        """
        rel = self.pos[:, None, :, :] - self.centroid[:, :, None, :]  # [B, n, m, 2]
        d = np.sqrt(rel[..., 0] ** 2 + rel[..., 1] ** 2)
        d = np.where(self.candidates, d, -1.0)
        if d.shape[2] == 0:
            return np.zeros_like(self.centroid), np.zeros(self.count.shape)
        j = np.argmax(d, axis=2)
        b, i = np.indices(j.shape, sparse=True)
        return self.pos[b, j], np.maximum(d[b, i, j], 0.0)

    def closest(self, pos: np.ndarray) -> np.ndarray:
        """[B, n] distance from each observer at `pos` [B, n, 2] to its closest counted robot."""
        rel = self.pos[:, None, :, :] - pos[:, :, None, :]
        d = np.sqrt(rel[..., 0] ** 2 + rel[..., 1] ** 2)
        return np.where(self.seen, d, np.inf).min(axis=2, initial=np.inf)


class GroupSense:
    """Binds GroupParams to a world and computes the Group each step."""

    def __init__(self, params: GroupParams, world: World, agents: slice):
        self.params = params
        self.agents = agents
        self.cols = role_columns(world, params.role)
        self.ignore = (
            None if params.ignore_in is None else region(world, params.ignore_in, "ignore_in")
        )
        self.behind = params.stragglers == "behind"
        self.goal = region(world, params.goal, "goal").center if self.behind else None
        # The kernel's numbers, as Python values (the regions and roles do not change).
        self.col_list = indices(self.cols, world.n_agents)
        self.ignore_area = None if self.ignore is None else area_xy(self.ignore)
        self.goal_xy = None if self.goal is None else tuple(self.goal.tolist())
        # f(N) for every N there can be: the same numbers for both forms.
        self.limits = limits(params.spacing, len(self.col_list))
        self.limit_list: list[float] = self.limits.tolist()

    def __call__(self, p: Percepts) -> Group:
        me, cols = self.agents, self.cols
        seen = p.visible[:, me, cols]  # [B, n, m]
        if self.params.view is not None:
            seen = seen & (p.dist[:, me, cols] <= self.params.view)
        pos = p.pos[:, cols]
        if self.ignore is not None:
            rel = pos - self.ignore.center
            outside = rel[..., 0] ** 2 + rel[..., 1] ** 2 > self.ignore.radius**2  # [B, m]
            seen = seen & outside[:, None, :]
        count = seen.sum(axis=2)
        w = seen / np.maximum(count, 1)[..., None]
        centroid = weighted_sum(w, pos)
        candidates = seen
        if self.behind:
            ahead = self.goal - centroid  # [B, n, 2]
            rel = pos[:, None, :, :] - centroid[:, :, None, :]  # [B, n, m, 2]
            along = rel[..., 0] * ahead[:, :, None, 0] + rel[..., 1] * ahead[:, :, None, 1]
            candidates = seen & (along < 0.0)
        return Group(seen, count, centroid, pos, candidates)

    def kernel(self, s: ScalarPercepts) -> list[ScalarGroup]:
        """`__call__` for the one trial of `s` on Python floats: one ScalarGroup per observer."""
        _, _, d, seen = s.geometry()
        x, y = s.x, s.y
        view = self.params.view
        cols = self.col_list
        if self.ignore_area is not None:
            c0, c1, r2 = self.ignore_area
            cols = [j for j in cols if (x[j] - c0) * (x[j] - c0) + (y[j] - c1) * (y[j] - c1) > r2]
        out = []
        for i in range(self.agents.start, self.agents.stop):
            vi = seen[i]
            if view is None:
                members = [j for j in cols if vi[j]]
            else:
                di = d[i]
                members = [j for j in cols if vi[j] and di[j] <= view]
            count = len(members)
            cx = cy = 0.0
            if count:
                w = 1.0 / count
                for j in members:  # one term at a time, in the robots' order
                    cx += w * x[j]
                    cy += w * y[j]
            candidates = members
            if self.behind and count:
                g0, g1 = self.goal_xy  # type: ignore[misc]
                ax, ay = g0 - cx, g1 - cy
                candidates = [j for j in members if (x[j] - cx) * ax + (y[j] - cy) * ay < 0.0]
            out.append(ScalarGroup(count, cx, cy, members, candidates))
        return out


@dataclass
class ScalarGroup:
    """What one observer sees of the group in one trial, as Python values (Group's numbers)."""

    count: int  # how many it counts (N)
    cx: float  # their centre of mass (0 when none)
    cy: float
    members: list[int]  # the agent indices it counts, in order
    candidates: list[int]  # those that can be stragglers

    def furthest(self, x: list[float], y: list[float]) -> tuple[int | None, float]:
        """The candidate furthest from the centroid (the first on a tie; None when there is no
        candidate) and its distance (0 when none), as Group.furthest."""
        best, at = -1.0, None
        cx, cy = self.cx, self.cy
        for j in self.candidates:
            rx, ry = x[j] - cx, y[j] - cy
            dj = math.sqrt(rx * rx + ry * ry)
            if dj > best:
                best, at = dj, j
        return at, max(best, 0.0)

    def closest(self, xi: float, yi: float, x: list[float], y: list[float]) -> float:
        """The distance from (xi, yi) to the closest counted robot (inf when none), as
        Group.closest."""
        best = math.inf
        for j in self.members:
            rx, ry = x[j] - xi, y[j] - yi
            dj = math.sqrt(rx * rx + ry * ry)
            if dj < best:
                best = dj
        return best
