"""The compiled grid searches against brute force, and a crowd run the same on grid and trees."""

from __future__ import annotations

import numpy as np
import pytest

from pushpull.runtime import gridsearch, neighbors
from pushpull.runtime.engine import Runtime
from pushpull.spec.compile import compile_team
from pushpull.spec.models import load_scenario
from pushpull.targets.simulator import Simulator

needs_numba = pytest.mark.skipif(
    not gridsearch.available(),
    reason="the compiled grid needs Numba (pip install 'pushpull-robotics[fast]')",
)


def _scenes():
    """Named point sets: each exercises a way a grid could go wrong."""
    rng = np.random.default_rng(3)
    lattice = rng.integers(0, 30, (400, 2)).astype(float)  # equal distances exactly equal
    clusters = np.concatenate([rng.normal(c, 2.0, (150, 2)) for c in ([0, 0], [7, 1], [3, 9])])
    yield "lattice", lattice
    yield "clusters", clusters
    yield "one point", np.full((40, 2), 5.0)
    yield "a line", np.c_[np.linspace(0.0, 90.0, 300), np.full(300, 2.0)]
    yield "far apart", np.concatenate([rng.normal(0, 3, (100, 2)), rng.normal(5e4, 3, (100, 2))])
    yield "far from the origin", 1e6 + rng.normal(0, 4, (300, 2))
    yield "two", np.array([[0.0, 0.0], [3.5, 0.0]])


SCENES = list(_scenes())


def _geometry(pos):
    ox = pos[:, None, 0] - pos[None, :, 0]
    oy = pos[:, None, 1] - pos[None, :, 1]
    return ox, oy, np.sqrt(ox * ox + oy * oy)


@needs_numba
@pytest.mark.parametrize("name,pos", SCENES, ids=[s[0] for s in SCENES])
@pytest.mark.parametrize("reach", [0.5, 2.0, 3.5, 10.0, np.inf])
def test_pairs_within_are_every_pair_within_the_reach_in_order(name, pos, reach):
    x, y = np.ascontiguousarray(pos[:, 0]), np.ascontiguousarray(pos[:, 1])
    _, _, dist = _geometry(pos)
    near = dist <= reach
    np.fill_diagonal(near, False)
    want_i, want_j = np.nonzero(near)  # row-major: sorted by i, then j
    got_i, got_j = gridsearch.pairs_within(x, y, reach)
    assert np.array_equal(got_i, want_i) and np.array_equal(got_j, want_j)


@needs_numba
@pytest.mark.parametrize("name,pos", SCENES, ids=[s[0] for s in SCENES])
@pytest.mark.parametrize("reach", [1.0, 3.5, 15.0, np.inf])
def test_within_finds_every_member_within_the_reach(name, pos, reach):
    x, y = np.ascontiguousarray(pos[:, 0]), np.ascontiguousarray(pos[:, 1])
    n = len(x)
    queries = np.arange(0, n, 7)
    grid = gridsearch.Grid(x, y, np.arange(n), 2.0)  # cells narrower or wider than the reach
    _, _, dist = _geometry(pos)
    want = {(a, j) for a, i in enumerate(queries) for j in np.flatnonzero(dist[i] <= reach)}
    a, j = gridsearch.within(x, y, queries, reach, grid)
    assert len(a) == len(want) and set(zip(a.tolist(), j.tolist(), strict=True)) == want


OBSTACLES = [(5.0, 5.0, 4.0), (20.0, 12.0, 1.0)]  # centre x, centre y, radius squared


def _brute_nearest(pos, rows, cols, radius, obstacles):
    ox, oy, dist = _geometry(pos)
    seen = np.ones(dist.shape, dtype=bool)
    np.fill_diagonal(seen, False)
    x, y = pos[:, 0][:, None], pos[:, 1][:, None]
    neighbors._hide(seen, x, y, -ox, -oy, obstacles)
    key = np.where(seen & (dist <= radius), dist, np.inf)[np.ix_(rows, cols)]
    j = key.argmin(axis=1)  # the first smallest: the lowest column
    best = key[np.arange(len(rows)), j]
    at = rows, cols[j]
    hit = np.isfinite(best)
    return best, np.where(hit, ox[at], 0.0), np.where(hit, oy[at], 0.0)


@needs_numba
@pytest.mark.parametrize("name,pos", SCENES, ids=[s[0] for s in SCENES])
@pytest.mark.parametrize("radius", [1.0, 3.0, 40.0, np.inf])
@pytest.mark.parametrize("obstacles", [[], OBSTACLES], ids=["open", "obstacles"])
def test_nearest_seen_is_the_closest_seen_column_ties_to_the_lowest(name, pos, radius, obstacles):
    x, y = np.ascontiguousarray(pos[:, 0]), np.ascontiguousarray(pos[:, 1])
    n = len(x)
    for rows, cols in [
        (np.arange(n), np.arange(0, n, 9)),  # rows among the columns: never itself
        (np.arange(1, n, 2), np.arange(0, n, 2)),
        (np.arange(n), np.arange(min(n, 3))),
    ]:
        got = gridsearch.nearest_seen(x, y, rows, cols, radius, obstacles)
        for g, w in zip(got, _brute_nearest(pos, rows, cols, radius, obstacles), strict=True):
            assert np.array_equal(g, w)


def test_the_grid_answers_only_with_numba_and_without_the_reference_switch(monkeypatch):
    monkeypatch.setenv("PUSHPULL_REFERENCE", "1")
    assert not gridsearch.available()
    monkeypatch.delenv("PUSHPULL_REFERENCE")
    monkeypatch.setattr(gridsearch, "_kernels", None)
    monkeypatch.setattr(gridsearch, "_missing", True)  # as when Numba is not installed
    assert not gridsearch.available()
    assert gridsearch.finite(np.zeros(3), np.ones(3))
    assert not gridsearch.finite(np.array([0.0, np.inf]), np.zeros(2))
    assert not gridsearch.finite(np.zeros(2), np.array([np.nan, 0.0]))
    assert not gridsearch.finite(np.array([-1e300, 1e300]), np.array([-1e300, 1e300]))


@needs_numba
def test_a_crowd_runs_the_same_on_the_grid_and_on_trees(root, monkeypatch):
    sc = load_scenario(root / "scenarios/scale.yaml")
    sc.stop_when = None
    team = compile_team(sc)
    assert team.world.n_agents > neighbors.DENSE_MAX_AGENTS
    runs = []
    for compiled in (True, False):
        monkeypatch.setattr(gridsearch, "available", lambda c=compiled: c)
        sim = Simulator(sc.spec, team.world, 3, [0])
        runs.append(Runtime(team, sim, 3, [0]).run(150, record=True))
    grid, trees = runs
    assert np.array_equal(grid.trace_pos, trees.trace_pos)
    assert np.array_equal(grid.trace_state, trees.trace_state)
    assert (grid.trace_state[-1] != grid.trace_state[0]).any(), "some marks should follow"
