"""Neighbour searches on a uniform grid, compiled with Numba: the large-world fast path.

`SparseIndex` (pushpull.runtime.neighbors) answers a large world's heaviest questions with these when
Numba is installed (`pip install 'pushpull-robotics[fast]'`): every pair of agents within a
reach, in (i, j) order (what `cKDTree.query_pairs` and a sort give), the closest seen agent of
a set (what a k = 2 tree query and its exact fallback give), and the agents within a reach of
each agent of a small set (what a small tree searched against everyone's gives). The answers are the
numpy path's bit for bit: distances and line of sight are the same IEEE operations in the same
order (no fast-math, so no fused multiply-adds), ties go to the lowest column, and the pair list
holds every pair the tree's would that a caller keeps (a pair within the radius). Without Numba,
or with PUSHPULL_REFERENCE=1, the trees answer (`available()` says which).

The grid: agents are counted into square cells (a counting sort, so each cell lists its agents
in ascending order); a pair within the reach lies in the same or a neighbouring cell when the
cell side is at least the reach. A grid over a wide, sparse world would be mostly empty cells,
so the side grows until there are at most CELLS_PER_AGENT cells per agent.
"""

from __future__ import annotations

import math

import numpy as np

from pushpull.runtime.reference import reference_forced

#: The grid has at most this many cells per agent (the cell side grows to keep it so).
CELLS_PER_AGENT = 2.0

#: Cell boundaries are found with floating-point division: a side this much longer than the
#: reach keeps every pair within the reach in neighbouring cells despite the rounding.
_SIDE_MARGIN = 1.0 + 1e-6

_kernels = None  # the compiled functions, once imported
_missing = False  # Numba was looked for and is not installed


def available() -> bool:
    """Whether the compiled searches run (Numba importable and PUSHPULL_REFERENCE unset)."""
    if reference_forced():
        return False
    return _load() is not None


def _load():
    global _kernels, _missing
    if _kernels is None and not _missing:
        try:
            from pushpull.runtime import _gridkernels
        except Exception:  # not installed, or an install that cannot load: the trees answer
            _missing = True
        else:
            _kernels = _gridkernels
    return _kernels


class Grid:
    """Agents `members` (agent indices, ascending) of one trial counted into square cells of
    side at least `side`, over the box that holds every agent of the trial (`x`, `y`, finite)."""

    def __init__(self, x: np.ndarray, y: np.ndarray, members: np.ndarray, side: float):
        x0, y0 = float(x.min()), float(y.min())
        width, height = float(x.max()) - x0, float(y.max()) - y0
        # At most about 2 * CELLS_PER_AGENT * m + 1 cells, whatever the box's shape.
        most = CELLS_PER_AGENT * max(len(members), 1)
        side = max(side, math.sqrt(width * height / most), (width + height) / most)
        if not side > 0:  # every agent at one point
            side = 1.0
        self.x0, self.y0, self.side = x0, y0, side
        self.nx = int(width / side) + 1
        self.ny = int(height / side) + 1
        self.members = members
        self.start, self.order = _load().count_into_cells(
            x, y, members, x0, y0, side, self.nx, self.ny
        )

    @property
    def cells(self) -> tuple:
        return self.x0, self.y0, self.side, self.nx, self.ny, self.start, self.order


def finite(x: np.ndarray, y: np.ndarray) -> bool:
    """Whether the agents' box is finite, its area included (a grid needs one)."""
    x0, x1, y0, y1 = float(x.min()), float(x.max()), float(y.min()), float(y.max())
    return math.isfinite((x1 - x0) * (y1 - y0) + x0 + y0)


def pairs_within(x: np.ndarray, y: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """Every directed pair (i, j), i != j, of the agents at (`x`, `y`) whose distance
    sqrt(ox * ox + oy * oy) is at most `reach`, sorted by i then j: (i [P], j [P])."""
    if len(x) < 2:
        none = np.zeros(0, dtype=np.intp)
        return none, none
    grid = Grid(x, y, np.arange(len(x)), reach * _SIDE_MARGIN)
    return _load().pairs_within(x, y, reach, *grid.cells)


def within(
    x: np.ndarray, y: np.ndarray, queries: np.ndarray, reach: float, grid: Grid
) -> tuple[np.ndarray, np.ndarray]:
    """Every (position a in `queries`, agent j of `grid`) with distance at most `reach`
    between agents queries[a] and j (an agent with itself included), in no set order."""
    # The cells round a query's own that a point within the reach can lie in (all of them
    # for an unbounded reach).
    span = grid.nx + grid.ny
    rings = math.ceil(reach / grid.side) if reach / grid.side < span else span
    return _load().within(x, y, queries, reach, rings, *grid.cells, grid.members)


def nearest_seen(
    x: np.ndarray,
    y: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    radius: float,
    obstacles: list[tuple[float, float, float]],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each row agent, the column agent (`cols` ascending) at the smallest distance within
    `radius` that it sees (not itself; no obstacle on the segment), ties to the lowest column:
    (distance [n], inf when none; ox [n] and oy [n], the offset from it, 0 when none).
    `obstacles`: (centre x, centre y, radius squared) of each."""
    grid = Grid(x, y, cols, 0.0)
    obs = np.array(obstacles, dtype=float).reshape(-1, 3)
    return _load().nearest_seen(x, y, rows, cols, radius, *grid.cells, obs)
