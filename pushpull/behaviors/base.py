"""The contract every behaviour (motor schema) fulfils."""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict

from pushpull.errors import did_you_mean

if TYPE_CHECKING:  # annotations only: validation need not import the world
    from pushpull.world import Percepts, Region, World

EPS = 1e-9


class BindError(Exception):
    """A parameter names something the scenario lacks (a role, a region, an attribute)."""

    def __init__(self, field: str, message: str):
        self.field = field
        super().__init__(message)


class NoParams(BaseModel):
    """For behaviours and triggers that take no parameters."""

    model_config = ConfigDict(extra="forbid", defer_build=True)


class Bound:
    """What behaviours and triggers share: their parameters, the world, their robots' slice,
    and the helpers that bind names the parameters give to the scenario's roles and regions.

    The helpers raise `BindError(field, message)` for a name the scenario lacks, so that the
    problem is reported at that parameter's line in the user's file.
    """

    #: True when the class reads obstacles only through `World.obstacles(batch)` or the
    #: percepts, so that trials of one batch may have different obstacles (an experiment's
    #: conditions that differ only in them then run as one batch). Left False, a team using
    #: the class runs each condition's trials in batches of their own.
    per_trial_obstacles: ClassVar[bool] = False

    def __init__(self, params: BaseModel, world: World, agents: slice):
        self.params = params
        self.world = world
        self.agents = agents
        self.n = agents.stop - agents.start

    def roles_mask(self, roles: list[str] | None, field: str = "roles") -> np.ndarray:
        """Boolean [N] mask of the robots of `roles` (every robot when None)."""
        unknown = [r for r in roles or [] if r not in self.world.roles]
        if unknown:
            name = unknown[0]
            raise BindError(
                field, f"the scenario has no role '{name}'{did_you_mean(name, self.world.roles)}"
            )
        return self.world.role_mask(roles)

    def columns(self, roles: list[str] | None, field: str = "roles") -> slice | np.ndarray:
        """The agent indices of the given roles (all when None): a slice when contiguous."""
        mask = self.roles_mask(roles, field)
        idx = np.flatnonzero(mask)
        if len(idx) == 0:
            return slice(0, 0)
        if idx[-1] - idx[0] + 1 == len(idx):
            return slice(int(idx[0]), int(idx[-1]) + 1)
        return idx

    def region(self, name: str, field: str) -> Region:
        """The scenario's region `name` (the parameter `field` gave it)."""
        if name not in self.world.regions:
            raise BindError(
                field,
                f"the scenario has no region '{name}'{did_you_mean(name, self.world.regions)}",
            )
        return self.world.regions[name]


class Behavior(Bound):
    """A motor schema: maps percepts to one motion vector per agent.

    Set in every subclass: `name` (how missions refer to it), `Params` (a pydantic model with
    `extra="forbid"`) and `__call__`. Optionally `formula` (shown in the docs and CLI) and
    `reset` (for behaviours that keep state across steps, such as a persistent wander).
    The assemblage applies the gain, sums and clips; a behaviour only returns its vectors.
    """

    name: ClassVar[str]
    Params: ClassVar[type[BaseModel]] = NoParams
    formula: ClassVar[str] = ""
    #: True for behaviours that keep state between steps; the runtime then calls them every
    #: step, even when no agent runs their assemblage, so that their state stays current.
    stateful: bool = False

    def reset(self, batch: int) -> None:
        """Forget any state kept from an earlier run (called before the first step)."""

    def contributes(self) -> bool:
        """False when this behaviour can only ever return zeros in this world (then skipped)."""
        return True

    def __call__(self, p: Percepts) -> np.ndarray:
        """[B, n, 2] float motion vectors for this behaviour's agents."""
        raise NotImplementedError


def unit(vec: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors along the last axis (zero where the vector is ~0) and the norms."""
    norm = np.sqrt(vec[..., 0] ** 2 + vec[..., 1] ** 2)
    inv = np.divide(1.0, norm, out=np.zeros(norm.shape), where=norm > EPS)
    return vec * inv[..., None], norm
