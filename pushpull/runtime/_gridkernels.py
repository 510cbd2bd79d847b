"""The compiled loops behind pushpull.runtime.gridsearch (imported only when Numba is installed).

Every distance is sqrt(ox * ox + oy * oy) with ox = x[i] - x[j], oy = y[i] - y[j], and line of
sight is pushpull.runtime.neighbors._hide's arithmetic, operation for operation: Numba compiles without
fast-math, so these are the numpy path's numbers.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _cell(v, v0, side, count):
    c = int((v - v0) / side)
    return min(max(c, 0), count - 1)


@njit(cache=True)
def count_into_cells(x, y, members, x0, y0, side, nx, ny):
    """Each cell's first entry in `order` (start [nx * ny + 1]) and the members' positions
    listed cell by cell, ascending within a cell (a stable counting sort)."""
    m = len(members)
    cell = np.empty(m, dtype=np.int64)
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for q in range(m):
        a = members[q]
        c = _cell(x[a], x0, side, nx) * ny + _cell(y[a], y0, side, ny)
        cell[q] = c
        start[c + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(m, dtype=np.int64)
    for q in range(m):
        c = cell[q]
        order[fill[c]] = q
        fill[c] += 1
    return start, order


@njit(cache=True)
def pairs_within(x, y, reach, x0, y0, side, nx, ny, start, order):
    """Directed pairs (i, j), i != j, with distance <= reach, sorted by i then j. The grid
    holds every agent (members 0..n-1) in cells of side >= reach, numbered column by column
    (cell = ax * ny + ay), so the three cells ay - 1 .. ay + 1 of a column are one run."""
    n = len(x)
    xs = np.empty(n)  # positions in cell order: the scan reads them one run after another
    ys = np.empty(n)
    for t in range(n):
        xs[t] = x[order[t]]
        ys[t] = y[order[t]]
    # Room for every candidate: each agent against the agents of its 3 x 3 cells.
    room = 1
    for ax in range(nx):
        for ay in range(ny):
            m = start[ax * ny + ay + 1] - start[ax * ny + ay]
            if m:
                lo, hi = max(ay - 1, 0), min(ay + 2, ny)
                for bx in range(max(ax - 1, 0), min(ax + 2, nx)):
                    room += m * (start[bx * ny + hi] - start[bx * ny + lo])
    found = np.empty(room, dtype=np.int64)
    seg = np.empty(n, dtype=np.int64)
    count = np.empty(n, dtype=np.int64)
    p = 0
    for ax in range(nx):
        for ay in range(ny):
            c = ax * ny + ay
            lo, hi = max(ay - 1, 0), min(ay + 2, ny)
            for s in range(start[c], start[c + 1]):
                xi, yi = xs[s], ys[s]
                q = p
                for bx in range(max(ax - 1, 0), min(ax + 2, nx)):
                    for t in range(start[bx * ny + lo], start[bx * ny + hi]):
                        ox = xi - xs[t]
                        oy = yi - ys[t]
                        # Written always, kept by moving on (no branch to mispredict).
                        found[q] = order[t]
                        q += (np.sqrt(ox * ox + oy * oy) <= reach) & (t != s)
                i = order[s]
                seg[i] = p
                count[i] = q - p
                p = q
    # The list holds each pair's mirror (the same distance), so handing every agent i, in
    # ascending order, to the lists of its neighbours fills each list in ascending order.
    first = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        first[i + 1] = first[i] + count[i]
    src = np.empty(first[n], dtype=np.int64)
    dst = np.empty(first[n], dtype=np.int64)
    fill = first[:-1].copy()
    for i in range(n):
        src[first[i] : first[i + 1]] = i
        for e in range(seg[i], seg[i] + count[i]):
            j = found[e]
            dst[fill[j]] = i
            fill[j] += 1
    return src, dst


@njit(cache=True)
def _sees(xi, yi, xj, yj, obs):
    """pushpull.runtime.neighbors._hide for one segment: False when an obstacle meets it."""
    sx = xj - xi
    sy = yj - yi
    len2 = sx * sx + sy * sy
    safe = len2 if len2 > 0 else 1.0
    for k in range(obs.shape[0]):
        cx, cy, r2 = obs[k, 0], obs[k, 1], obs[k, 2]
        t = (sx * (cx - xi) + sy * (cy - yi)) / safe
        if t < 0.0:
            t = 0.0
        if t > 1.0:
            t = 1.0
        gx = (xi + t * sx) - cx
        gy = (yi + t * sy) - cy
        if not gx * gx + gy * gy > r2:
            return False
    return True


@njit(cache=True)
def nearest_seen(x, y, rows, cols, radius, x0, y0, side, nx, ny, start, order, obs):
    """For each row agent the closest seen column within radius (ties: the lowest column),
    searched ring by ring of cells round the row's own until no nearer one can remain."""
    n = len(rows)
    best = np.full(n, np.inf)
    box = np.zeros(n)
    boy = np.zeros(n)
    # Rounding in the cell arithmetic moves a cell's edge by far less than this.
    tol = 1e-9 * (1.0 + abs(x0) + abs(y0) + side * (nx + ny))
    for r in range(n):
        i = rows[r]
        xi, yi = x[i], y[i]
        cx, cy = _cell(xi, x0, side, nx), _cell(yi, y0, side, ny)
        d_best, q_best, bx, by = np.inf, -1, 0.0, 0.0
        k = 0
        while True:
            for ax in range(max(cx - k, 0), min(cx + k + 1, nx)):
                edge = ax == cx - k or ax == cx + k
                step = 1 if edge else 2 * k
                ay = cy - k
                while ay <= cy + k:
                    if 0 <= ay < ny:
                        c = ax * ny + ay
                        for t in range(start[c], start[c + 1]):
                            q = order[t]
                            j = cols[q]
                            if j == i:
                                continue
                            ox = xi - x[j]
                            oy = yi - y[j]
                            d = np.sqrt(ox * ox + oy * oy)
                            better = d < d_best or (d == d_best and q < q_best)
                            if d <= radius and better and _sees(xi, yi, x[j], y[j], obs):
                                d_best, q_best, bx, by = d, q, ox, oy
                    ay += step
            # Every cell of the next ring is at least k sides away from the row agent.
            near = k * side - tol
            if near > d_best or near > radius:
                break
            if cx - k <= 0 and cx + k >= nx - 1 and cy - k <= 0 and cy + k >= ny - 1:
                break  # the ring covered the whole grid
            k += 1
        best[r], box[r], boy[r] = d_best, bx, by
    return best, box, boy


@njit(cache=True)
def _within(x, y, queries, reach, rings, x0, y0, side, nx, ny, start, order, members, out_q, out_j):
    """The pairs (query position, member agent) within reach, searched `rings` cells round each
    query's own, written while out_q has room; returns how many there are."""
    p = 0
    for a in range(len(queries)):
        i = queries[a]
        xi, yi = x[i], y[i]
        cx, cy = _cell(xi, x0, side, nx), _cell(yi, y0, side, ny)
        lo, hi = max(cy - rings, 0), min(cy + rings + 1, ny)
        for ax in range(max(cx - rings, 0), min(cx + rings + 1, nx)):
            for t in range(start[ax * ny + lo], start[ax * ny + hi]):
                j = members[order[t]]
                ox = xi - x[j]
                oy = yi - y[j]
                if np.sqrt(ox * ox + oy * oy) <= reach:
                    if p < len(out_q):
                        out_q[p] = a
                        out_j[p] = j
                    p += 1
    return p


@njit(cache=True)
def within(x, y, queries, reach, rings, x0, y0, side, nx, ny, start, order, members):
    """Every (query position a, member agent j) with distance <= reach between agent
    queries[a] and j (j == queries[a] included), in no particular order."""
    grid = (x0, y0, side, nx, ny, start, order, members)
    none = np.empty(0, dtype=np.int64)
    total = _within(x, y, queries, reach, rings, *grid, none, none)
    out_q = np.empty(total, dtype=np.int64)
    out_j = np.empty(total, dtype=np.int64)
    _within(x, y, queries, reach, rings, *grid, out_q, out_j)
    return out_q, out_j
