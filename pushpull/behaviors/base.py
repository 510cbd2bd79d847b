"""The contract every behaviour (motor schema) fulfils."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, ClassVar, Generic, TypeVar

import numpy as np

from pushpull.errors import PushpullError, did_you_mean
from pushpull.parameters import NoParams

if TYPE_CHECKING:  # annotations only: validation need not import the world
    from pushpull.world import Percepts, Region, World

EPS = 1e-9


class BindError(PushpullError):
    """A parameter names something the scenario lacks (a role, a region, an attribute)."""

    def __init__(self, field: str, message: str):
        self.field = field
        super().__init__(message)


#: A class's parameters: an instance of its `Params` declaration (pushpull.parameters).
P = TypeVar("P")


class Bound(Generic[P]):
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

    def __init__(self, params: P, world: World, agents: slice):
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


class Behavior(Bound[P]):
    """A motor schema: maps percepts to one motion vector per agent.

    Set in every subclass: `name` (how missions refer to it), `Params` (a frozen dataclass of
    `pushpull.parameters.param` fields) and `__call__`. Optionally `formula` (shown in the docs and CLI) and
    `reset` (for behaviours that keep state across steps, such as a persistent wander).
    The assemblage applies the gain, sums and clips; a behaviour only returns its vectors.
    """

    name: ClassVar[str]
    Params: ClassVar[type[Any]] = NoParams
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

    # Optional, the scalar kernel: `def kernel(self, s: ScalarPercepts) -> list[Vec]`, the
    # same numbers as __call__ for one trial, one (x, y) per agent, on Python floats (see
    # pushpull.runtime.scalarpercepts and docs/plugins.md). It serves only where the class that
    # defines __call__ defines it too (`has_kernel`), and check_behavior proves it equal.


def has_kernel(cls: type) -> bool:
    """Whether `cls` has a scalar kernel for its own `__call__` (a subclass that overrides
    `__call__` and not `kernel` has none: the inherited one computes something else)."""
    found = _HAS_KERNEL.get(cls)
    if found is None:  # asked at every step of the scalar path: the MRO is walked once
        owner = next((k for k in cls.__mro__ if "__call__" in k.__dict__), None)
        found = _HAS_KERNEL[cls] = owner is not None and "kernel" in owner.__dict__
    return found


_HAS_KERNEL: dict[type, bool] = {}


def unit(vec: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors along the last axis (zero where the vector is ~0) and the norms."""
    norm = np.sqrt(vec[..., 0] ** 2 + vec[..., 1] ** 2)
    inv = np.divide(1.0, norm, out=np.zeros(norm.shape), where=norm > EPS)
    return vec * inv[..., None], norm


def unit_xy(vx: float, vy: float) -> tuple[float, float, float]:
    """`unit` for one vector, in the same operations: its unit vector (zero when ~0), its norm."""
    norm = math.sqrt(vx * vx + vy * vy)
    inv = 1.0 / norm if norm > EPS else 0.0
    return vx * inv, vy * inv, norm


def noise_directions(noise: np.ndarray) -> np.ndarray:
    """Unit vectors (cos 2 pi u0, sin 2 pi u0) of noise [..., 2] (as Wander draws them)."""
    angle = 2.0 * np.pi * noise[..., 0]
    fresh = np.empty(noise.shape)
    np.cos(angle, out=fresh[..., 0])
    np.sin(angle, out=fresh[..., 1])
    return fresh


def indices(sel: slice | np.ndarray, n: int) -> list[int]:
    """The agent indices a slice or index array over `n` agents selects, as a list (for
    kernels, which read them at every step)."""
    return np.arange(n)[sel].tolist()  # type: ignore[no-any-return]


def area_xy(region: Region) -> tuple[float, float, float]:
    """A region's centre x, centre y and radius squared, as Python floats (for kernels)."""
    c0, c1 = region.center.tolist()
    return c0, c1, region.radius**2
