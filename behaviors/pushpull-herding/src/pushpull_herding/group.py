"""The group a shepherd perceives: the seen marks, their centroid, and the furthest of them."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from pushpull.behaviors import BindError
from pushpull.errors import did_you_mean
from pushpull.parameters import param
from pushpull.world import Percepts, Region, World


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
        # f(N) for every N there can be.
        self.limits = limits(params.spacing, np.arange(world.n_agents)[self.cols].size)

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
