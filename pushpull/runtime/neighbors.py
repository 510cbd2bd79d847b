"""Neighbour queries: which robots are near which, and what each sees of the other.

Behaviours and triggers that respond to other robots ask the percepts for pairs,
`percepts.pairs(rows, cols, radius)`: for the row agents i (a behaviour's own agents) and the
column agents j (the robots it responds to) a `Pairs` holds, pair by pair, the distance, the
offset from j to i and whether i sees j (the segment between them misses every obstacle). It
comes in two forms that give the same numbers, bit for bit:

- `DensePairs` (small teams): every pair, as [B, n, m] blocks cut from the team's [B, N, N]
  arrays. For the paper's teams (6 to 16 robots) this is the cheapest: anything cleverer costs
  more in per-call overhead than it saves.
- `SparsePairs` (large teams): flat [P] arrays of the pairs closer than the radius, found on a
  uniform grid compiled with Numba when it is installed (pushpull.runtime.gridsearch), else with a
  KD-tree (scipy.spatial.cKDTree) per trial and agent set; nothing of size N^2 is built. The
  grid and the trees give the same answers, bit for bit.

The query contract: every pair with `dist <= radius` is present; pairs farther away may be
present too, so callers apply their own test on `dist`; the pair of an agent with itself may
be absent (an agent never sees itself). With `radius=None` every pair of the block is present:
on the sparse form that costs O(n m) time and memory, which is cheap when one side is a small
role (the pushers, the shills) and is the reason large-team scenarios give ranges.
`among` (bool [B, N]) says which column agents matter at all: the sparse form leaves the others
out (the dense form ignores it; callers mask as before).

The closest seen robot of a set has its own query, `percepts.nearest(rows, cols, radius)`: on
the sparse form a ring-by-ring search of the set's grid, or a nearest-neighbour search (k = 2,
bounded by the radius) on the columns' tree, with an exact search of every pair within the
radius only for the rows it cannot settle (the nearest is hidden by an obstacle, or another
column is as close to within rounding), so the answer, ties to the lowest column included, is
the dense form's.

Why the two forms agree exactly: pairs are kept in (trial, row, column) order and every
reduction over the columns adds one product at a time in that order, starting from zero (with
np.bincount; it is also the order of numpy's einsum over such blocks); pairs the sparse form
leaves out would only add exact zeros. Distances, offsets and line of sight are the same
elementwise operations on the same numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

from pushpull.runtime import gridsearch
from pushpull.runtime.obstacles import Obstacles

#: The dense path serves teams of at most this many agents whose [B, N, N] arrays have at most
#: DENSE_MAX_ENTRIES entries; larger ones use KD-trees (`choose`). Both limits are where the two
#: paths cost the same on this project's scale scenario (benchmarks/scale.py, docs/performance.md).
DENSE_MAX_AGENTS = 128
DENSE_MAX_ENTRIES = 100_000

#: Dense line of sight for more entries than this (B x N x N) first sets aside the pairs
#: that no obstacle can come between, by a bound, and tests only the others.
SIGHT_FILTER = 2048

#: A query whose block (rows x columns of one trial) has at most this many pairs enumerates
#: the whole block instead of searching a tree.
BLOCK_PAIRS = 4096

#: A query whose rows and (relevant) columns both number more than 1/SHARED_PAIRS of the team
#: takes its pairs from one search among all agents, shared by the queries of the same radius.
SHARED_PAIRS = 8

#: The radius handed to the KD-tree is widened by this factor, so that rounding in the tree's
#: own distance arithmetic never drops a pair whose distance computed here is within radius.
_WIDEN = 1.0 + 1e-9

#: Offsets from j to i (x and y parts), distances and line of sight, one entry per pair.
_Geometry = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def choose(n_agents: int, batch: int = 1) -> str:
    """'dense' or 'kdtree': the neighbour method for `batch` trials of `n_agents` agents."""
    small = n_agents <= DENSE_MAX_AGENTS and batch * n_agents * n_agents <= DENSE_MAX_ENTRIES
    return "dense" if small else "kdtree"


# --- geometry shared by both forms ---------------------------------------------------------------
def pairwise(pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Offsets [B, N, N, 2] (from j to i) and distances [B, N, N]."""
    ox, oy, dist = _components(pos)
    return np.stack([ox, oy], axis=-1), dist


def _components(pos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Offsets from j to i as x and y parts [B, N, N] (contiguous), and distances [B, N, N]."""
    x, y = pos[..., 0], pos[..., 1]
    ox = x[:, :, None] - x[:, None, :]
    oy = y[:, :, None] - y[:, None, :]
    return ox, oy, np.sqrt(ox * ox + oy * oy)


def line_of_sight(pos: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """[B, N, N] bool: the segment from agent i to agent j misses every circular obstacle.

    The point of the segment closest to an obstacle's centre is found by projection (clamped to
    the segment); the pair is hidden when it lies within the radius. An agent never sees itself.
    """
    obstacles = Obstacles.same(centers, radii, pos.shape[0])
    ox, oy, dist = _components(pos) if len(radii) else (None, None, None)
    return _dense_sight(pos, ox, oy, dist, obstacles)


def _squared(r, present):
    """The radius squared, or -1 (nothing is that close) for an empty slot."""
    return r * r if present is True else np.where(present, r * r, -1.0)


def _dense_sight(pos, ox, oy, dist, obstacles: Obstacles) -> np.ndarray:
    b, n, _ = pos.shape
    visible = np.ones((b, n, n), dtype=bool)
    if len(obstacles) and b * n * n < SIGHT_FILTER:
        # The segment i -> j is -offset (negation is exact, so these are the same numbers).
        slots = []
        for k in range(len(obstacles)):
            cx, cy, r, present = obstacles.slot(k, (1, 1))
            slots.append((cx, cy, _squared(r, present)))
        _hide(visible, pos[..., 0][:, :, None], pos[..., 1][:, :, None], -ox, -oy, slots)
    elif len(obstacles):
        x, y = np.ascontiguousarray(pos[..., 0]), np.ascontiguousarray(pos[..., 1])
        flat = visible.reshape(-1)
        for k in range(len(obstacles)):
            cx, cy, r, present = obstacles.slot(k, (1,))
            # Every point of the segment i -> j is at least (d_i + d_j - |ij|) / 2 from the
            # centre (d: the agents' distances to it): pairs with that bound clearly above the
            # radius cannot be hidden, so only the others go through the exact test, with the
            # same arithmetic on the same numbers as the full [B, N, N] test.
            dx, dy = x - cx, y - cy
            dc = np.sqrt(dx * dx + dy * dy)
            both = dc[:, :, None] + dc[:, None, :]
            big = np.max(np.abs(cx)) + np.max(np.abs(cy)) + np.max(r)
            slack = 1e-9 * (1.0 + big + float(dc.max()))
            reach = 2.0 * r if present is True else np.where(present, 2.0 * r, -np.inf)
            if present is not True:
                reach = reach[:, :, None]
            near = np.flatnonzero(both - dist <= reach + slack)  # the pairs tested
            if len(near):
                at = near // n  # the flat (trial, row) agent of each pair
                seen = np.ones(len(near), dtype=bool)
                xs, ys = x.ravel()[at], y.ravel()[at]
                if present is not True:  # each pair its trial's obstacle
                    trial = near // (n * n)
                    cx, cy, r = cx[trial, 0], cy[trial, 0], r[trial, 0]
                _hide(seen, xs, ys, -ox.ravel()[near], -oy.ravel()[near], [(cx, cy, r * r)])
                flat[near] &= seen
    visible.reshape(b, n * n)[:, :: n + 1] = False  # the diagonal
    return visible


def _hide(visible, xi, yi, sx, sy, slots) -> None:
    """Clear `visible` where the segment (xi, yi) + t (sx, sy), t in [0, 1], meets an obstacle:
    `slots` holds each one's centre and radius squared (numbers, or arrays that broadcast)."""
    len2 = sx * sx + sy * sy
    safe = np.where(len2 > 0, len2, 1.0)
    for cx, cy, r2 in slots:
        t = (sx * (cx - xi) + sy * (cy - yi)) / safe
        np.minimum(np.maximum(t, 0.0, out=t), 1.0, out=t)  # clip (np.clip is slower)
        gx = (xi + t * sx) - cx
        gy = (yi + t * sy) - cy
        visible &= gx * gx + gy * gy > r2


@lru_cache(maxsize=64)
def _slots(batch: int, n: int, m: int) -> np.ndarray:
    """The (trial, row) slot of every entry of a [batch, n, m] block, in C order."""
    return _frozen(np.repeat(np.arange(batch * n), m))


@lru_cache(maxsize=64)
def _flat_bases(batch: int, n: int, m: int, size: int, first: int):
    """For a [batch, n, m] block of rows first..first+n: each (trial, row)'s flat start in the
    block and in the team's [batch, size, size] arrays."""
    trials, rows = np.arange(batch)[:, None], np.arange(n)[None, :]
    return _frozen((trials * n + rows) * m), _frozen((trials * size + first + rows) * size)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _key(sel: slice | np.ndarray) -> tuple:
    if isinstance(sel, slice):
        return ("s", sel.start, sel.stop, sel.step)
    return ("a", np.asarray(sel).tobytes())


def _first_min(slot: np.ndarray, key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For pairs grouped by `slot` (columns ascending within a group): each group's slot and
    the index of its first pair holding the group's smallest `key` (ties: the lowest column)."""
    start = np.flatnonzero(np.concatenate(([True], slot[1:] != slot[:-1])))
    low = np.minimum.reduceat(key, start)
    hit = np.flatnonzero(key == np.repeat(low, np.diff(np.append(start, len(key)))))
    first = hit[np.concatenate(([True], slot[hit[1:]] != slot[hit[:-1]]))]
    return slot[first], first


def _ball(tree, points: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """Every tree point within `reach` of each of `points`: which point, and the tree point's
    index, grouped by point and ascending within a group."""
    found = tree.query_ball_point(points, reach, return_sorted=True)
    sizes = np.fromiter((len(f) for f in found), dtype=np.intp, count=len(found))
    j = np.concatenate([np.asarray(f, dtype=np.intp) for f in found])
    return np.repeat(np.arange(len(found)), sizes), j


# --- the two forms of a query's answer -----------------------------------------------------------
class Pairs:
    """The pairs a neighbour query found; see the module docstring for the contract.

    `dist`, `ox` and `oy` (the offset from j to i), `offset` (the same as [..., 2]) and
    `visible` have one entry per pair: [B, n, m] in the dense form, [P] in the sparse form.
    Elementwise arithmetic on them works the same in both forms; per-agent values come in
    through `rows` and `columns`, and results go out through `sum`, `count` and `closest`,
    which return [B, n, ...] arrays in both forms.
    """

    batch: int
    n: int  # row agents
    m: int  # column agents
    dist: np.ndarray
    ox: np.ndarray
    oy: np.ndarray
    visible: np.ndarray

    @property
    def offset(self) -> np.ndarray:
        """[..., 2] offsets from j to i (built from `ox` and `oy` on each use)."""
        out = np.empty((*self.ox.shape, 2))
        out[..., 0], out[..., 1] = self.ox, self.oy
        return out

    def rows(self, values: np.ndarray) -> np.ndarray:
        """Per-pair values of a per-row-agent array [B, n]."""
        raise NotImplementedError

    def columns(self, values: np.ndarray) -> np.ndarray:
        """Per-pair values of a per-column-agent array [B, m] or [B, m, k]."""
        raise NotImplementedError

    def sum(self, weight: np.ndarray, values: np.ndarray | None = None) -> np.ndarray:
        """[B, n, 2] sum over columns of weight * offset, or [B, n, k] of weight * values[B, m, k]."""
        raise NotImplementedError

    def count(self, mask: np.ndarray) -> np.ndarray:
        """[B, n] int: the number of pairs where `mask` holds."""
        raise NotImplementedError

    def closest(self, key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The smallest `key` per row agent ([B, n], inf when none) and that pair's offset.

        Ties go to the lowest column. Where no key is finite the offset is not meaningful.
        """
        raise NotImplementedError


class DensePairs(Pairs):
    """Every pair of the block, cut from the team's dense arrays (views where possible)."""

    def __init__(self, index: DenseIndex, rows: slice, cols: slice | np.ndarray):
        # No reference back to the index: the index caches these (no cycle, freed at once).
        self.batch = index.pos.shape[0]
        ox, oy, dist = index._components()
        visible = index.visible
        if isinstance(cols, slice):  # one view each
            at = (slice(None), rows, cols)
            self.ox, self.oy, self.dist, self.visible = ox[at], oy[at], dist[at], visible[at]
        else:
            self.ox = ox[:, rows][:, :, cols]
            self.oy = oy[:, rows][:, :, cols]
            self.dist = dist[:, rows][:, :, cols]
            self.visible = visible[:, rows][:, :, cols]
        self.n, self.m = self.dist.shape[1:]
        self._team = (ox, oy, index.n, rows, cols)

    def rows(self, values: np.ndarray) -> np.ndarray:
        return values[:, :, None]

    def columns(self, values: np.ndarray) -> np.ndarray:
        return values[:, None]

    def sum(self, weight: np.ndarray, values: np.ndarray | None = None) -> np.ndarray:
        # bincount adds in input order, one product at a time: for each (trial, row), column
        # after column, as einsum does over the block.
        size = self.batch * self.n
        if not np.logical_or.reduce(weight, axis=None):  # nothing to add: every sum is 0.0
            return np.zeros((self.batch, self.n, 2 if values is None else values.shape[2]))
        slot = _slots(self.batch, self.n, self.m)
        parts: Sequence[np.ndarray]
        if values is None:
            parts = (self.ox, self.oy)
        else:
            parts = [values[:, None, :, k] for k in range(values.shape[2])]
        out = np.empty((size, len(parts)))
        for k, v in enumerate(parts):
            out[:, k] = np.bincount(slot, weights=(weight * v).ravel(), minlength=size)
        return out.reshape(self.batch, self.n, len(parts))

    def count(self, mask: np.ndarray) -> np.ndarray:
        return mask.sum(axis=2)

    def closest(self, key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        b, n, m = self.batch, self.n, self.m
        if m == 0:
            return np.full((b, n), np.inf), np.zeros((b, n, 2))
        j = key.argmin(axis=2)
        # Flat positions of the chosen pairs in `key` and in the team's [B, N, N] arrays.
        ox, oy, size, rows, cols = self._team
        at_key, at_team = _flat_bases(b, n, m, size, rows.indices(size)[0])
        best = np.ascontiguousarray(key).ravel()[at_key + j]
        where = at_team + np.arange(size)[cols][j]
        offset = np.empty((b, n, 2))
        offset[..., 0] = ox.ravel()[where]
        offset[..., 1] = oy.ravel()[where]
        return best, offset


class SparsePairs(Pairs):
    """Flat lists of pairs in (trial, row, column) order."""

    def __init__(self, batch, n, m, b, i, j, ox, oy, dist, visible):
        self.batch, self.n, self.m = batch, n, m
        self.b, self.i, self.j = b, i, j
        self.slot = b * n + i if batch > 1 else i  # the (trial, row) each pair belongs to
        self.ox, self.oy, self.dist, self.visible = ox, oy, dist, visible

    def rows(self, values: np.ndarray) -> np.ndarray:
        return values[self.b, self.i]

    def columns(self, values: np.ndarray) -> np.ndarray:
        return values[self.b, self.j]

    def sum(self, weight: np.ndarray, values: np.ndarray | None = None) -> np.ndarray:
        parts: Sequence[np.ndarray]
        if values is None:
            parts = (self.ox, self.oy)
        else:
            picked = values[self.b, self.j]
            parts = [picked[:, k] for k in range(values.shape[2])]
        size = self.batch * self.n
        out = np.empty((size, len(parts)))
        for k, v in enumerate(parts):
            # bincount adds in input order: column by column within a row, like einsum.
            out[:, k] = np.bincount(self.slot, weights=weight * v, minlength=size)
        return out.reshape(self.batch, self.n, len(parts))

    def count(self, mask: np.ndarray) -> np.ndarray:
        size = self.batch * self.n
        return np.bincount(self.slot[mask], minlength=size).reshape(self.batch, self.n)

    def closest(self, key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        size = self.batch * self.n
        best = np.full(size, np.inf)
        offset = np.zeros((size, 2))
        if len(key):
            # Pairs come grouped by slot, columns ascending: the first pair holding its group's
            # smallest key is the closest, ties going to the lowest column.
            where, first = _first_min(self.slot, key)
            best[where] = key[first]
            offset[where, 0] = self.ox[first]
            offset[where, 1] = self.oy[first]
        return best.reshape(self.batch, self.n), offset.reshape(self.batch, self.n, 2)


# --- the indexes behind Percepts.pairs -----------------------------------------------------------
class DenseIndex:
    """The team's [B, N, N] arrays, computed on first use, and the blocks cut from them."""

    def __init__(self, pos, obstacles: Obstacles, offset=None, dist=None, visible=None):
        self.pos, self.obstacles = pos, obstacles
        self.n = pos.shape[1]
        self._parts = None
        if offset is not None:
            ox, oy = offset[..., 0], offset[..., 1]
            self._parts = (ox, oy, np.sqrt(ox * ox + oy * oy) if dist is None else dist)
        elif dist is not None:
            ox, oy, _ = _components(pos)
            self._parts = (ox, oy, dist)
        self._visible = visible
        self._cache: dict = {}

    def _components(self):
        if self._parts is None:
            self._parts = _components(self.pos)
        return self._parts

    @property
    def ox(self) -> np.ndarray:
        return self._components()[0]

    @property
    def oy(self) -> np.ndarray:
        return self._components()[1]

    @property
    def offset(self) -> np.ndarray:
        ox, oy, _ = self._components()
        return np.stack([ox, oy], axis=-1)

    @property
    def dist(self) -> np.ndarray:
        return self._components()[2]

    @property
    def visible(self) -> np.ndarray:
        if self._visible is None:
            ox, oy, dist = self._components() if len(self.obstacles) else (None, None, None)
            self._visible = _dense_sight(self.pos, ox, oy, dist, self.obstacles)
        return self._visible

    @property
    def built(self) -> bool:
        """Whether any dense array exists."""
        return self._parts is not None or self._visible is not None

    def query(self, rows, cols, radius=None, among=None) -> DensePairs:
        key = (rows.start, rows.stop, _key(cols))
        found = self._cache.get(key)
        if found is None:
            found = self._cache[key] = DensePairs(self, rows, cols)
        return found

    def nearest(self, rows, cols, radius: float) -> tuple[np.ndarray, np.ndarray]:
        near = self.query(rows, cols)
        key = np.where(near.visible & (near.dist <= radius), near.dist, np.inf)
        best, offset = near.closest(key)
        offset[best == np.inf] = 0.0
        return best, offset

    def seen_count(self, rows, cols, radius, among, cap: int) -> np.ndarray:
        near = self.query(rows, cols)
        seen = near.visible & near.columns(among[:, cols])
        if radius is not None:
            seen = seen & (near.dist <= radius)
        return np.minimum(near.count(seen), cap)


def _kdtree(points: np.ndarray) -> cKDTree:
    """A KD-tree of `points`; scipy.spatial is imported here, by the first run that needs one."""
    from scipy.spatial import cKDTree

    return cKDTree(points, balanced_tree=False, compact_nodes=False)


class SparseIndex:
    """KD-trees over the agents of each trial, built on demand and kept for the step."""

    def __init__(self, pos, obstacles: Obstacles):
        self.pos = pos
        self.batch, self.n = pos.shape[:2]
        # Per trial: each obstacle's centre and radius squared (the trial's own, when they vary).
        self._obstacles = [
            [
                (float(c[0]), float(c[1]), float(r) * float(r))
                for c, r in zip(*obstacles.trial(b), strict=True)
            ]
            for b in range(self.batch)
        ]
        self._trees: dict = {}
        self._cache: dict = {}
        self._flat: tuple[np.ndarray, np.ndarray] | None = None
        self._compiled = gridsearch.available()
        self._gridded: dict[int, bool] = {}

    def _grid_trial(self, b: int) -> tuple[np.ndarray, np.ndarray] | None:
        """Trial `b`'s agents' x and y [N] when the compiled grid searches answer its queries
        (Numba installed, every position finite), else None (the KD-trees answer)."""
        if not self._compiled:
            return None
        x, y = self._xy()
        x, y = x[b * self.n : (b + 1) * self.n], y[b * self.n : (b + 1) * self.n]
        ok = self._gridded.get(b)
        if ok is None:
            ok = self._gridded[b] = gridsearch.finite(x, y)
        return (x, y) if ok else None

    def _tree(self, key, b: int, idx: np.ndarray | slice) -> cKDTree:
        tree = self._trees.get((key, b))
        if tree is None:
            tree = self._trees[(key, b)] = _kdtree(self.pos[b, idx])
        return tree

    def _everyone(self, b: int) -> cKDTree:
        """The tree of all agents of trial `b`: one per step, shared by every query."""
        return self._tree(("s", 0, self.n, None), b, slice(0, self.n))

    def _geometry(self, b: int, ai: np.ndarray, aj: np.ndarray) -> _Geometry:
        """Offsets from agents `aj` to agents `ai` of trial `b`, distances and line of sight."""
        x, y = self._xy()
        if b:
            ai, aj = b * self.n + ai, b * self.n + aj
        xi, yi, xj, yj = x[ai], y[ai], x[aj], y[aj]
        ox, oy = xi - xj, yi - yj
        dist = np.sqrt(ox * ox + oy * oy)
        visible = ai != aj
        if self._obstacles[b] and len(ai):
            _hide(visible, xi, yi, xj - xi, yj - yi, self._obstacles[b])
        return ox, oy, dist, visible

    def _grid(self, b: int, reach: float, xy: tuple[np.ndarray, np.ndarray]) -> gridsearch.Grid:
        """A grid of every agent of trial `b` for searches within `reach`: one built this step
        for a reach between a quarter of this one and this one, else a new one with cells as
        wide as the reach (wider where the world is sparse; see gridsearch.Grid)."""
        grids = self._cache.setdefault(("grids", b), {})
        for asked, grid in grids.items():
            if reach / 4 <= asked <= reach:
                return grid
        grid = grids[reach] = gridsearch.Grid(*xy, np.arange(self.n), reach)
        return grid

    def _shared(self, b: int, reach: float) -> tuple[np.ndarray, np.ndarray]:
        """Every directed pair (i, j) of agents of trial `b` within `reach`, in (i, j) order:
        found once per step and reach, and cut by every query that uses it."""
        key = ("pairs", b, reach)
        found = self._cache.get(key)
        if found is None:
            xy = self._grid_trial(b)
            if xy is not None:
                found = self._cache[key] = gridsearch.pairs_within(*xy, reach)
                return found
            pq = self._everyone(b).query_pairs(reach, output_type="ndarray")
            code = np.concatenate([pq[:, 0] * self.n + pq[:, 1], pq[:, 1] * self.n + pq[:, 0]])
            code.sort()
            found = self._cache[key] = np.divmod(code, self.n)
        return found

    def _search(self, b, rows, ri, cols, ci, jl, among, reach):
        """Agent pairs (i, j) of trial `b` within `reach`, including every row-column pair
        within it (and maybe others: the caller keeps the row-column ones): the smaller side
        (the rows, or the columns that matter) searched with its own tree against everyone's."""
        n, m = len(ri), len(jl)
        if n <= m:
            tkey, idx = _key(rows), ri
        elif among is None:
            tkey, idx = _key(cols), ci
        else:
            tkey, idx = ("among", among[b].tobytes()), ci[jl]
        key = ("with", tkey, b, reach)
        found = self._cache.get(key)
        if found is None:
            xy = self._grid_trial(b)
            if xy is not None:
                at, other = gridsearch.within(*xy, idx, reach, self._grid(b, reach, xy))
                found = self._cache[key] = (idx[at], other)
            else:
                pairs = self._tree(tkey, b, idx).sparse_distance_matrix(
                    self._everyone(b), reach, output_type="ndarray"
                )
                found = self._cache[key] = (idx[pairs["i"]], pairs["j"].astype(np.intp))
        mine, other = found
        return (mine, other) if n <= m else (other, mine)

    def query(self, rows, cols, radius=None, among=None) -> SparsePairs:
        key = (
            rows.start,
            rows.stop,
            _key(cols),
            radius,
            None if among is None else among.tobytes(),
        )
        found = self._cache.get(key)
        if found is None:
            found = self._cache[key] = self._query(rows, cols, radius, among)
        return found

    def _query(self, rows, cols, radius, among) -> SparsePairs:
        everyone = np.arange(self.n)
        ri, ci = everyone[rows], everyone[cols]
        n, m = len(ri), len(ci)
        # Each agent's row and column position (-1: not a row, not a column agent). Row and
        # column agents come in ascending order, so (agent, agent) order is (row, column) order.
        slot = np.full(self.n, -1)
        slot[ri] = np.arange(n)
        colpos = np.full(self.n, -1)
        colpos[ci] = np.arange(m)
        parts: list[tuple[int, np.ndarray, np.ndarray, *_Geometry]] = []  # (trial, i, j, ...)
        for b in range(self.batch):
            jl = np.arange(m) if among is None else np.flatnonzero(among[b, ci])
            if n == 0 or len(jl) == 0:
                continue
            if radius is None or n * len(jl) <= BLOCK_PAIRS:
                i, j = np.repeat(np.arange(n), len(jl)), np.tile(jl, n)
                parts.append((b, i, j, *self._geometry(b, ri[i], ci[j])))
            elif among is None and min(n, m) * SHARED_PAIRS > self.n:
                src, dst = self._shared(b, radius * _WIDEN)
                if isinstance(rows, slice):  # a run of the list, the rows being contiguous
                    cut = slice(*np.searchsorted(src, [ri[0], ri[-1] + 1]))
                    src, dst = src[cut], dst[cut]
                j = colpos[dst]
                keep = j >= 0
                if not isinstance(rows, slice):
                    keep &= slot[src] >= 0
                if not np.logical_and.reduce(keep):
                    src, dst, j = src[keep], dst[keep], j[keep]
                parts.append((b, slot[src], j, *self._geometry(b, src, dst)))
            else:
                i, j = self._search(b, rows, ri, cols, ci, jl, among, radius * _WIDEN)
                i, j = slot[i], colpos[j]
                keep = (i >= 0) & (j >= 0)
                if among is not None:
                    keep &= among[b, ci[np.maximum(j, 0)]]
                i, j = np.divmod(np.sort(i[keep] * m + j[keep]), m)  # (row, column) order
                parts.append((b, i, j, *self._geometry(b, ri[i], ci[j])))
        if not parts:
            none = np.zeros(0, dtype=np.intp)
            return SparsePairs(self.batch, n, m, none, none, none, *self._geometry(0, none, none))
        if len(parts) == 1:
            trial, i, j, ox, oy, dist, visible = parts[0]
            trials = np.full(len(i), trial)
        else:
            trials = np.concatenate([np.full(len(p[1]), p[0]) for p in parts])
            i, j, ox, oy, dist, visible = (
                np.concatenate([p[k] for p in parts]) for k in range(1, 7)
            )
        return SparsePairs(self.batch, n, m, trials, i, j, ox, oy, dist, visible)

    def nearest(self, rows, cols, radius: float) -> tuple[np.ndarray, np.ndarray]:
        key = ("nearest", rows.start, rows.stop, _key(cols), radius)
        found = self._cache.get(key)
        if found is None:
            found = self._cache[key] = self._nearest(rows, cols, radius)
        return found

    def _nearest(self, rows, cols, radius: float) -> tuple[np.ndarray, np.ndarray]:
        everyone = np.arange(self.n)
        ri, ci = everyone[rows], everyone[cols]
        n, m = len(ri), len(ci)
        best = np.full((self.batch, n), np.inf)
        offset = np.zeros((self.batch, n, 2))
        if n == 0 or m == 0:
            return best, offset
        for b in range(self.batch):
            xy = self._grid_trial(b)
            if xy is not None:
                d, ox, oy = gridsearch.nearest_seen(*xy, ri, ci, radius, self._obstacles[b])
                best[b], offset[b, :, 0], offset[b, :, 1] = d, ox, oy
            else:
                self._nearest_trees(b, _key(cols), ri, ci, radius, best, offset)
        return best, offset

    def _nearest_trees(self, b, ckey, ri, ci, radius, best, offset) -> None:
        """`_nearest` for trial `b` on KD-trees (written into `best` and `offset`)."""
        n, m = len(ri), len(ci)
        reach = radius * _WIDEN
        k = min(2, m)
        slot = np.full(self.n, -1)
        slot[ri] = np.arange(n)
        # The two nearest columns by the tree's own distances (m: none within reach), asked in
        # the order of everyone's tree: neighbouring queries one after another search the same
        # branches (a quarter faster on the scale scenario).
        order = slot[self._everyone(b).indices]
        order = order[order >= 0]
        kd, kj = np.empty((n, k)), np.empty((n, k), dtype=np.intp)
        kd[order], kj[order] = (
            np.asarray(a).reshape(n, k)  # arrays (the stubs allow scalars, for one point)
            for a in self._tree(ckey, b, ci).query(
                self.pos[b, ri[order]], k=k, distance_upper_bound=reach
            )
        )
        row = np.flatnonzero(kj[:, 0] < m)
        ox, oy, dist, seen = self._geometry(b, ri[row], ci[kj[row, 0]])
        # Settled: the nearest is seen and every other column is farther, even allowing for
        # rounding in the tree's distances; or the nearest is beyond the radius, and with it
        # every other column.
        second = kd[row, 1] if k > 1 else np.full(len(row), np.inf)
        alone = seen & (second > dist * _WIDEN)
        beyond = dist > reach * _WIDEN
        take = alone & (dist <= radius)
        best[b, row[take]] = dist[take]
        offset[b, row[take], 0] = ox[take]
        offset[b, row[take], 1] = oy[take]
        rest = row[~(alone | beyond)]
        if len(rest):
            self._nearest_exact(b, ckey, ri, ci, rest, radius, best, offset)

    def _nearest_exact(self, b, ckey, ri, ci, rest, radius, best, offset) -> None:
        """The closest seen column within `radius` of each of the row agents `rest` of trial
        `b`, from every pair within the radius (written into `best` and `offset`)."""
        slot, j = _ball(self._tree(ckey, b, ci), self.pos[b, ri[rest]], radius * _WIDEN)
        if not len(j):
            return
        ox, oy, dist, seen = self._geometry(b, ri[rest[slot]], ci[j])
        where, first = _first_min(slot, np.where(seen & (dist <= radius), dist, np.inf))
        hit = np.isfinite(dist[first]) & seen[first] & (dist[first] <= radius)
        where, first = rest[where[hit]], first[hit]
        best[b, where] = dist[first]
        offset[b, where, 0] = ox[first]
        offset[b, where, 1] = oy[first]

    def seen_count(self, rows, cols, radius, among, cap: int) -> np.ndarray:
        everyone = np.arange(self.n)
        ri, ci = everyone[rows], everyone[cols]
        out = np.zeros((self.batch, len(ri)), dtype=np.intp)
        reach = np.inf if radius is None else radius * _WIDEN
        for b in range(self.batch):
            idx = ci[among[b, ci]]
            if cap == 0 or len(ri) == 0 or len(idx) == 0:
                continue
            tree = self._tree(("among", among[b].tobytes()), b, idx)
            # The cap + 1 nearest (an agent may be among the columns: itself does not count).
            k = min(cap + 1, len(idx))
            _, kj = tree.query(self.pos[b, ri], k=k, distance_upper_bound=reach)
            kj = kj.reshape(len(ri), k)
            row, slot = np.nonzero(kj < len(idx))
            _, _, dist, seen = self._geometry(b, ri[row], idx[kj[row, slot]])
            if radius is not None:
                seen &= dist <= radius
            count = np.bincount(row[seen], minlength=len(ri))
            # Settled: the cap is reached, or every column within reach was a candidate.
            settled = (count >= cap) | (kj[:, -1] == len(idx)) | (k == len(idx))
            rest = np.flatnonzero(~settled)
            if len(rest):
                at, j = _ball(tree, self.pos[b, ri[rest]], reach)
                at = rest[at]
                _, _, dist, seen = self._geometry(b, ri[at], idx[j])
                if radius is not None:
                    seen &= dist <= radius
                count[rest] = np.bincount(at[seen], minlength=len(ri))[rest]
            out[b] = np.minimum(count, cap)
        return out

    def _xy(self) -> tuple[np.ndarray, np.ndarray]:
        """The agents' x and y, flat [B * N] (trial-major)."""
        if self._flat is None:
            self._flat = (self.pos[..., 0].ravel(), self.pos[..., 1].ravel())
        return self._flat
