"""The compiled world (static) and the percepts of one step (batched over trials)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pushpull.runtime.neighbors import (
    DenseIndex,
    Pairs,
    SparseIndex,
    choose,
    line_of_sight,
    pairwise,
)
from pushpull.runtime.obstacles import Obstacles

__all__ = ["Percepts", "Region", "World", "line_of_sight", "pairwise", "read_only"]


def read_only(a: np.ndarray) -> np.ndarray:
    """A view of `a` that cannot be written to (`a` itself stays as writable as it was): what
    behaviours and triggers are handed, so that none can change what the others perceive, or
    move the robots by writing into their positions."""
    view = _VIEW(a)
    _SET_FLAGS(view, False)  # type: ignore[call-arg]  # (positional: cheaper, every step)
    return view


_VIEW = np.ndarray.view
_SET_FLAGS = np.ndarray.setflags
_view = read_only  # (Percepts' argument `read_only` hides the name there)


def _frozen(a: np.ndarray) -> np.ndarray:
    """`a`, made read-only in place: for arrays made for the percepts, which nothing writes to
    once they are handed out."""
    if a.flags.writeable:
        _SET_FLAGS(a, False)  # type: ignore[call-arg]
    return a


@dataclass(frozen=True)
class Region:
    """A circular named area (start, goal, ...)."""

    center: np.ndarray  # [2], read-only
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", read_only(np.asarray(self.center)))


@dataclass
class World:
    """Everything about a scenario that does not change during a run."""

    bounds: tuple[float, float, float, float]  # xmin, ymin, xmax, ymax
    regions: dict[str, Region]
    obstacle_centers: np.ndarray  # [K, 2]
    obstacle_radii: np.ndarray  # [K]
    roles: dict[str, slice]  # role -> contiguous agent indices
    attributes: dict[str, np.ndarray] = field(default_factory=dict)  # name -> [N], NaN if unset
    #: Set for a batch whose trials have obstacles of their own (an experiment's conditions
    #: that differ only there, run as one batch); the obstacle_* fields are then the first's.
    trial_obstacles: Obstacles | None = None
    _same: dict[int, Obstacles] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        # The arrays are read-only views: a behaviour given the world cannot change it for the
        # others (or for the runtime, which measures arrival in its regions).
        self.obstacle_centers = read_only(np.asarray(self.obstacle_centers))
        self.obstacle_radii = read_only(np.asarray(self.obstacle_radii))
        self.attributes = {k: read_only(np.asarray(v)) for k, v in self.attributes.items()}

    @property
    def n_agents(self) -> int:
        return max((s.stop for s in self.roles.values()), default=0)

    @property
    def has_obstacles(self) -> bool:
        """Whether any trial has an obstacle."""
        if self.trial_obstacles is not None:
            return bool(self.trial_obstacles.present.any())
        return len(self.obstacle_radii) > 0

    def obstacles(self, batch: int) -> Obstacles:
        """The obstacles of each of `batch` trials (see pushpull.runtime.obstacles)."""
        if self.trial_obstacles is None:
            found = self._same.get(batch)
            if found is None:  # (asked every step: made once per batch size)
                found = self._same[batch] = Obstacles.same(
                    self.obstacle_centers, self.obstacle_radii, batch
                )
            return found
        if self.trial_obstacles.batch != batch:
            raise ValueError(
                f"this world's obstacles are set for {self.trial_obstacles.batch} trials, "
                f"not {batch}"
            )
        return self.trial_obstacles

    def role_mask(self, roles: list[str] | None) -> np.ndarray:
        """Boolean [N] mask of the agents of the given roles (all agents when None)."""
        mask = np.zeros(self.n_agents, dtype=bool)
        for name in self.roles if roles is None else roles:
            mask[self.roles[name]] = True
        return mask


class Percepts:
    """What the agents perceive at one step, for B trials and N agents at once.

    Robots near a robot: `pairs(rows, cols, radius)` (see pushpull.runtime.neighbors), answered from
    dense [B, N, N] arrays for small teams and from KD-trees for large ones (`method`).

    The dense arrays themselves stay available, computed on first use: `visible[b, i, j]` is
    True when agent i sees agent j (the segment between their centres misses every obstacle;
    an agent never sees itself), `offset[b, i, j]` points from j to i, `dist[b, i, j]` is its
    length. They cost O(N^2) memory, so code meant for large teams uses `pairs` instead.

    Every array is read-only (`read_only=False` hands over the arrays given, as they are): a
    behaviour or trigger cannot change what the others perceive, nor move the robots by
    writing into their positions. Copy an array before changing it.
    """

    def __init__(
        self,
        step: int,
        pos: np.ndarray,  # [B, N, 2]
        offset: np.ndarray | None = None,  # [B, N, N, 2]
        dist: np.ndarray | None = None,  # [B, N, N]
        visible: np.ndarray | None = None,  # [B, N, N] bool
        state: np.ndarray | None = None,  # [B, N] int, global state ids
        time_in_state: np.ndarray | None = None,  # [B, N] int, steps in the current state
        urging: np.ndarray | None = None,  # [B, N] bool, the agent's current state urges others
        noise: np.ndarray | None = None,  # [B, N, 2] uniform [0, 1), the agents' own stream
        world: World | None = None,
        method: str = "dense",
        uniform: np.ndarray | None = None,  # [B, N, K] uniform [0, 1) for random triggers
        read_only: bool = True,
    ):
        if world is None:
            raise TypeError("Percepts needs the world")
        if method not in ("dense", "kdtree"):
            raise ValueError(f"unknown neighbour method '{method}' (dense or kdtree)")
        b, n = pos.shape[:2]
        if state is None or time_in_state is None:
            zeros = np.zeros((b, n), dtype=np.int64)
            state = zeros if state is None else state
            time_in_state = zeros if time_in_state is None else time_in_state
        urging = np.zeros((b, n), dtype=bool) if urging is None else urging
        noise = np.zeros((b, n, 2)) if noise is None else noise
        self._read_only = read_only
        if read_only:  # views: the arrays given (the target's positions...) stay writable
            # (written out: this runs at every step, and each call here costs)
            view, freeze = _VIEW, _SET_FLAGS
            pos, state, time_in_state = view(pos), view(state), view(time_in_state)
            urging, noise = view(urging), view(noise)
            freeze(pos, False)  # type: ignore[call-arg]
            freeze(state, False)  # type: ignore[call-arg]
            freeze(time_in_state, False)  # type: ignore[call-arg]
            freeze(urging, False)  # type: ignore[call-arg]
            freeze(noise, False)  # type: ignore[call-arg]
            if uniform is not None:
                uniform = _view(uniform)
            if offset is not None or dist is not None or visible is not None:
                offset, dist, visible = (
                    None if a is None else _view(a) for a in (offset, dist, visible)
                )
        self.step = step
        self.pos = pos
        self.state, self.time_in_state = state, time_in_state
        self.urging = urging
        self.noise = noise
        self.uniform = uniform
        self.world = world
        self.method = method
        obstacles = world.obstacles(b)
        self._dense = DenseIndex(pos, obstacles, offset, dist, visible)
        self._sparse = SparseIndex(pos, obstacles) if method == "kdtree" else None

    @classmethod
    def sense(
        cls,
        pos: np.ndarray,
        world: World,
        state: np.ndarray | None = None,
        urging: np.ndarray | None = None,
        time_in_state: np.ndarray | None = None,
        noise: np.ndarray | None = None,
        step: int = 0,
        method: str | None = None,
        uniform: np.ndarray | None = None,
        read_only: bool = False,
    ) -> Percepts:
        """Percepts of robots at `pos` [B, N, 2]; `method` None picks one by team size.

        `read_only`: hand over read-only views of the arrays, as the runtime does. Left False
        here (the helper of tests and examples), the arrays given are used as they are, so
        that a test can see what a behaviour wrote into them (pushpull.testing does).
        """
        pos = np.asarray(pos, dtype=float)
        return cls(
            step=step,
            pos=pos,
            state=state,
            time_in_state=time_in_state,
            urging=urging,
            noise=noise,
            world=world,
            method=choose(pos.shape[1], pos.shape[0]) if method is None else method,
            uniform=uniform,
            read_only=read_only,
        )

    def pairs(
        self,
        rows: slice,
        cols: slice | np.ndarray,
        radius: float | None = None,
        among: np.ndarray | None = None,
    ) -> Pairs:
        """The pairs of agents `rows` (a slice) and `cols` within `radius` (None: all pairs).

        `among` (bool [B, N]): only these column agents matter; others may be left out.
        """
        index = self._sparse if self._sparse is not None else self._dense
        return index.query(rows, cols, radius, among)

    def nearest(
        self, rows: slice, cols: slice | np.ndarray, radius: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The closest seen column agent within `radius` of each row agent: its distance [B, n]
        (inf where none) and the offset from it [B, n, 2] (zero where none).

        Ties go to the lowest column; the same numbers on either neighbour method.
        """
        index = self._sparse if self._sparse is not None else self._dense
        return index.nearest(rows, cols, radius)

    def seen_count(
        self,
        rows: slice,
        cols: slice | np.ndarray,
        radius: float | None,
        among: np.ndarray,
        cap: int,
    ) -> np.ndarray:
        """[B, n] int: how many column agents with `among` (bool [B, N]) each row agent sees
        within `radius` (None: at any distance), counted up to `cap`: min(count, cap).

        The same numbers on either neighbour method; the KD-tree path looks at no more than
        cap + 1 candidates for most rows, however crowded the world.
        """
        index = self._sparse if self._sparse is not None else self._dense
        return index.seen_count(rows, cols, radius, among, max(0, int(cap)))

    @property
    def offset(self) -> np.ndarray:
        """[B, N, N, 2] from j to i (built on first use)."""
        offset = self._dense.offset
        return _frozen(offset) if self._read_only else offset

    @property
    def dist(self) -> np.ndarray:
        """[B, N, N] distances (built on first use)."""
        dist = self._dense.dist
        return _frozen(dist) if self._read_only else dist

    @property
    def visible(self) -> np.ndarray:
        """[B, N, N] bool line of sight (built on first use)."""
        visible = self._dense.visible
        return _frozen(visible) if self._read_only else visible

    @property
    def dense_built(self) -> bool:
        """Whether any [B, N, N] array has been built for these percepts."""
        return self._dense.built
