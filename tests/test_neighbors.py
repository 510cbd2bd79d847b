"""The dense and the sparse neighbour paths give the same numbers, bit for bit (the sparse path
answered by the compiled grid and by KD-trees in turn)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import make_world

from pushpull.behaviors import BUILTIN_BEHAVIORS
from pushpull.runtime import neighbors
from pushpull.runtime.engine import Runtime
from pushpull.spec.compile import compile_team
from pushpull.spec.models import Circle, load_scenario
from pushpull.targets.simulator import Simulator
from pushpull.testing import BUILTIN_EXAMPLES
from pushpull.triggers import BUILTIN_TRIGGERS, StateTable
from pushpull.world import Percepts

pytestmark = pytest.mark.usefixtures("sparse_search")

ROLES = {"mark": 70, "shill": 6, "pusher": 3}
STATES = {
    "mark": ["AnchoredWander", "FollowShill"],
    "shill": ["A", "GoToGoal"],
    "pusher": ["P", "PushToGoal", "Done"],
}
OBSTACLES = [((50.0, 50.0), 6.0), ((30.0, 62.0), 2.0), ((70.0, 40.0), 3.0)]

# More parameter sets than the conformance examples: every radius branch of every query.
EXTRA = {
    "Repel": [{"sphere": 3.5, "roles": ["mark", "shill"]}, {"sphere": 25.0, "roles": ["shill"]}],
    "FollowShill": [{"sphere": 2.0}, {"sphere": 40.0}],
    "Pursue": [
        {"distance": 6.0, "view": 8.0, "role": "mark", "ignore_in": "goal"},
        {"distance": 0.0, "role": "mark"},
    ],
    "urged": [
        {"threshold": 2},
        {"threshold": 3, "range": 4.0},
        {"threshold_from": "threshold", "range": 12.0},
    ],
}


def _world(obstacles: bool):
    n = sum(ROLES.values())
    thr = np.full(n, np.nan)
    thr[: ROLES["mark"]] = np.where(np.arange(ROLES["mark"]) % 2, 1.0, 2.0)
    return make_world(
        ROLES,
        obstacles=OBSTACLES if obstacles else (),
        regions={"start": ((30.0, 50.0), 12.0), "goal": ((60.0, 55.0), 10.0)},
        attributes={"threshold": thr},
    )


def _scene(world, batch: int, seed: int):
    """Crowded, clustered robots, some on one spot, some at exactly a radius from another."""
    rng = np.random.default_rng(seed)
    n = world.n_agents
    pos = rng.normal([45.0, 52.0], 9.0, (batch, n, 2))
    pos[:, 5] = pos[:, 4]  # coincident
    for k, r in enumerate([2.0, 2.5, 3.5, 4.0, 8.0, 10.0, 12.0, 15.0]):
        pos[:, 10 + k] = pos[:, 20 + k] + [r, 0.0]  # exactly at the radius
    pos[:, ROLES["mark"]] = pos[:, 30] + [0.0, 2.0]  # a shill at a mark's sphere
    urging = rng.random((batch, n)) < 0.4
    state = np.zeros((batch, n), dtype=np.int64)
    return pos, urging, state, rng.random((batch, n, 2))


def _both(world, batch=3, seed=0):
    pos, urging, state, noise = _scene(world, batch, seed)
    uniform = np.random.default_rng(seed).random((*pos.shape[:2], 1))
    return [
        Percepts.sense(
            pos, world, state=state, urging=urging, noise=noise, method=m, uniform=uniform
        )
        for m in ("dense", "kdtree")
    ]


def _states():
    ids, k = {}, 0
    for role, names in STATES.items():
        ids[role] = {s: k + i for i, s in enumerate(names)}
        k += len(names)
    return StateTable(ids)


def _cases(classes, key):
    for cls in classes:
        for params in BUILTIN_EXAMPLES.get(cls, [{}]) + EXTRA.get(getattr(cls, key), []):
            yield pytest.param(cls, params, id=f"{cls.name}-{params}")


@pytest.fixture(params=["block", "tree"])
def search(request, monkeypatch):
    """Run each comparison with small blocks enumerated, and with every query through a tree."""
    if request.param == "tree":
        monkeypatch.setattr(neighbors, "BLOCK_PAIRS", 0)
    return request.param


@pytest.mark.parametrize("obstacles", [False, True], ids=["open", "obstacles"])
@pytest.mark.parametrize(("cls", "params"), list(_cases(BUILTIN_BEHAVIORS, "name")))
def test_behaviours_agree(cls, params, obstacles, search):
    world = _world(obstacles)
    dense, sparse = _both(world)
    for role, agents in world.roles.items():
        beh = cls(cls.Params(**params), world, agents)
        out = []
        for p in (dense, sparse):
            beh.reset(p.pos.shape[0])
            out.append(beh(p))
        assert out[0].shape == out[1].shape == (3, agents.stop - agents.start, 2)
        assert np.array_equal(out[0], out[1]), f"{cls.name} for {role} differs"
    assert not sparse.dense_built, "the KD-tree path built a dense [B, N, N] array"


@pytest.mark.parametrize("obstacles", [False, True], ids=["open", "obstacles"])
@pytest.mark.parametrize(("cls", "params"), list(_cases(BUILTIN_TRIGGERS, "name")))
def test_triggers_agree(cls, params, obstacles, search):
    world = _world(obstacles)
    dense, sparse = _both(world, seed=1)
    states = _states()
    for role, agents in world.roles.items():
        if cls.name == "urged" and "threshold_from" in params and role != "mark":
            continue  # only marks have the attribute
        trig = cls(cls.Params(**params), world, agents, states)
        a, b = trig(dense), trig(sparse)
        assert np.array_equal(a, b), f"{cls.name} for {role} differs"
        if cls.name == "urged" and params.get("range") and role == "mark":
            assert 0 < a.sum() < a.size, "the scene should make some agents urged and some not"
    assert not sparse.dense_built


def test_a_query_returns_every_pair_within_its_radius(search):
    world = _world(True)
    dense, sparse = _both(world, seed=2)
    rows, cols = world.roles["mark"], slice(0, world.n_agents)
    for r in (2.0, 3.5, 12.0):
        got = sparse.pairs(rows, cols, r)
        within = dense.dist[:, rows] <= r
        within[:, np.arange(70), np.arange(70)] = False  # an agent and itself
        found = np.zeros_like(within)
        found[got.b, got.i, got.j] = True
        assert (found | ~within).all()
        # ... in (trial, row, column) order, with the dense path's numbers.
        order = (got.b * got.n + got.i) * got.m + got.j
        assert (np.diff(order) > 0).all()
        assert np.array_equal(got.dist, dense.dist[:, rows][got.b, got.i, got.j])
        assert np.array_equal(got.visible, dense.visible[:, rows][got.b, got.i, got.j])


def test_the_method_is_chosen_by_team_size():
    most = neighbors.DENSE_MAX_AGENTS
    assert neighbors.choose(most) == "dense"
    assert neighbors.choose(most + 1) == "kdtree"
    # A big batch of a middling team has big dense arrays too.
    assert neighbors.choose(most, batch=neighbors.DENSE_MAX_ENTRIES // most**2 + 1) == "kdtree"
    assert neighbors.choose(16, batch=20) == "dense"  # the paper's teams
    world = _world(False)
    assert Percepts.sense(np.zeros((1, world.n_agents, 2)), world).method == "dense"
    with pytest.raises(ValueError, match="unknown neighbour method"):
        Percepts.sense(np.zeros((1, world.n_agents, 2)), world, method="grid")


def _scale_team(root, obstacle: bool):
    """A shortened, smaller scale scenario: its mark and assemblage variants, 80 robots."""
    sc = load_scenario(root / "scenarios/scale.yaml")
    team = sc.spec.team
    team["mark"].count, team["shill"].count = 70, 6
    if obstacle:
        c = sc.spec.regions["start"].center
        sc.spec.obstacles = [Circle(center=[c[0] + 20.0, c[1]], radius=4.0)]
    return sc, compile_team(sc)


@pytest.mark.parametrize("obstacle", [False, True], ids=["open", "obstacle"])
def test_whole_runs_agree(root, obstacle):
    sc, team = _scale_team(root, obstacle)
    traces = []
    for method in ("dense", "kdtree"):
        sim = Simulator(sc.spec, team.world, 5, [0, 1])
        r = Runtime(team, sim, 5, [0, 1], neighbors=method).run(160, record=True)
        traces.append(r)
    a, b = traces
    assert np.array_equal(a.trace_pos, b.trace_pos)
    assert np.array_equal(a.trace_state, b.trace_state)
    assert np.array_equal(a.occupancy, b.occupancy)
    moved = a.trace_state[-1] != a.trace_state[0]
    assert moved.any(), "the run should reach some transitions"


def _nearest_scene(world, batch: int, seed: int) -> np.ndarray:
    """Robots on a whole-metre lattice (so that equal distances are exactly equal), some on one
    spot, some with two columns at the same distance, some whose nearest is behind an obstacle."""
    rng = np.random.default_rng(seed)
    pos = rng.integers(20, 80, (batch, world.n_agents, 2)).astype(float)
    pos[:, 1] = pos[:, 0]  # coincident
    shills = world.roles["shill"]
    pos[:, 2] = [30.0, 70.0]
    pos[:, shills.start] = [33.0, 70.0]  # a tie: two shills 3 m from mark 2
    pos[:, shills.start + 1] = [27.0, 70.0]
    pos[:, 3] = [50.0, 50.0 - 6.0 - 3.0]  # nearest shill hidden by the obstacle at (50, 50)
    pos[:, shills.start + 2] = [50.0, 50.0 + 6.0 + 1.0]
    pos[:, shills.start + 3] = [50.0 - 18.0, 50.0 - 9.0]
    pos[:, shills.start + 4 :] = [79.0, 79.0]  # out of the way
    return pos


def _nearest_by_pairs(p: Percepts, rows, cols, radius):
    """The closest seen column within the radius, from the pairs' own `closest`."""
    near = p.pairs(rows, cols, radius)
    best, offset = near.closest(np.where(near.visible & (near.dist <= radius), near.dist, np.inf))
    offset[~np.isfinite(best)] = 0.0
    return best, offset


@pytest.mark.parametrize("obstacles", [False, True], ids=["open", "obstacles"])
@pytest.mark.parametrize("radius", [2.0, 3.0, 10.0, 40.0, 500.0])
def test_nearest_is_the_closest_seen_pair_ties_to_the_lowest_column(obstacles, radius):
    world = _world(obstacles)
    pos = _nearest_scene(world, 3, seed=int(radius))
    views = [Percepts.sense(pos, world, method=m) for m in ("dense", "kdtree")]
    marks = world.roles["mark"]
    cols_sets = [world.roles["shill"], slice(0, world.n_agents), np.array([0, 2, 71, 72, 73, 77])]
    for cols in cols_sets:
        results = [p.nearest(marks, cols, radius) for p in views]
        for p in views:  # the pairs' answer, and a brute force one from the dense arrays
            results.append(_nearest_by_pairs(p, marks, cols, radius))
        d = views[0].dist[:, marks][:, :, cols]
        key = np.where(views[0].visible[:, marks][:, :, cols] & (d <= radius), d, np.inf)
        j = key.argmin(axis=2)
        brute = np.take_along_axis(key, j[..., None], axis=2)[..., 0]
        for best, offset in results:
            assert np.array_equal(best, brute)
            ox = views[0].offset[:, marks][:, :, cols, 0]
            want = np.take_along_axis(ox, j[..., None], axis=2)[..., 0]
            assert np.array_equal(offset[..., 0], np.where(np.isfinite(brute), want, 0.0))
    # The scene has the cases it is meant to: a tie, and (with the obstacle) a hidden nearest.
    best, offset = views[1].nearest(marks, world.roles["shill"], 40.0)
    assert np.array_equal(offset[:, 2], np.tile([-3.0, 0.0], (3, 1)))  # the lower shill
    assert np.array_equal(best[:, 3], np.full(3, 18.0 if obstacles else 16.0))
    assert not views[1].dense_built


@pytest.mark.parametrize("obstacles", [False, True], ids=["open", "obstacles"])
@pytest.mark.parametrize("radius", [None, 4.0, 12.0])
def test_seen_count_is_the_count_of_seen_pairs_up_to_the_cap(obstacles, radius):
    world = _world(obstacles)
    dense, sparse = _both(world, seed=4)
    urging = dense.urging
    d, vis = dense.dist, dense.visible
    for rows in (world.roles["mark"], world.roles["shill"]):
        seen = vis[:, rows] & urging[:, None, :]
        if radius is not None:
            seen &= d[:, rows] <= radius
        full = seen.sum(axis=2)
        for cap in (0, 1, 2, 3, 8, 1000):
            want = np.minimum(full, cap)
            for p in (dense, sparse):
                got = p.seen_count(rows, slice(0, world.n_agents), radius, urging, cap)
                assert np.array_equal(got, want), (rows, cap)
        if radius == 4.0:
            assert 0 < (full >= 3).mean() < 1, "the scene should have rows on both sides of a cap"
    assert not sparse.dense_built
