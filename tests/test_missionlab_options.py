"""Options the paper's robots had in MissionLab: a fixed noise hold, the swirl obstacle schema,
and robots updated one at a time."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import make_world, percepts
from pydantic import ValidationError

from pushpull.behaviors import SwirlObstacle, Wander
from pushpull.spec.parammodels import validate_params
from pushpull.targets.simulate import scenario_with_mission, simulate


# --- Wander, hold: fixed (MissionLab's NOISE: a counter up to persistence) ------------------
def _directions(params, steps):
    w = make_world({"mark": 1})
    beh = Wander(Wander.Params(**params), w, slice(0, 1))
    beh.reset(1)
    rng = np.random.default_rng(0)
    out = []
    for t in range(steps):
        noise = rng.random((1, 1, 2))
        out.append(beh(percepts(w, [(50, 50)], noise=noise, step=t))[0, 0].copy())
    return np.array(out)


def test_fixed_hold_draws_at_the_first_step_and_every_persistence_plus_one():
    d = _directions({"persistence": 3, "hold": "fixed"}, 13)
    changes = [t for t in range(1, 13) if not np.allclose(d[t], d[t - 1])]
    assert changes == [4, 8, 12]  # held for exactly 3 + 1 steps
    assert np.allclose(np.linalg.norm(d, axis=1), 1.0)


def test_fixed_hold_zero_is_a_new_direction_every_step():
    d = _directions({"persistence": 0, "hold": "fixed"}, 6)
    assert all(not np.allclose(d[t], d[t - 1]) for t in range(1, 6))
    assert not Wander(
        Wander.Params(persistence=0, hold="fixed"), make_world({"m": 1}), slice(0, 1)
    ).stateful


def test_fixed_hold_asked_twice_in_a_step_gives_the_same_direction():
    w = make_world({"mark": 1})
    beh = Wander(Wander.Params(persistence=2, hold="fixed"), w, slice(0, 1))
    beh.reset(1)
    first = beh(percepts(w, [(50, 50)], noise=np.array([[[0.1, 0.1]]]), step=0)).copy()
    again = beh(percepts(w, [(50, 50)], noise=np.array([[[0.1, 0.1]]]), step=0))
    assert np.array_equal(first, again)


def test_hold_and_persistence_must_fit():
    with pytest.raises(ValidationError, match="at least 1"):
        validate_params(Wander.Params, dict(persistence=0.5))
    with pytest.raises(ValidationError, match="whole number"):
        validate_params(Wander.Params, dict(persistence=2.5, hold="fixed"))
    with pytest.raises(ValidationError):
        validate_params(Wander.Params, dict(hold="sometimes"))


# --- SwirlObstacle (MissionLab's SWIRL_STATIC_OBSTACLES) ------------------------------------
def _swirl(points, heading_from=None, **params):
    w = make_world({"mark": len(points)}, obstacles=[((50.0, 50.0), 3.0)])
    beh = SwirlObstacle(
        SwirlObstacle.Params(**{"sphere": 6.0, "margin": 0.5, **params}), w, slice(0, len(points))
    )
    beh.reset(1)
    if heading_from is not None:
        beh(percepts(w, heading_from))
    return beh(percepts(w, points))[0]


def test_swirl_turns_the_repulsion_toward_the_heading():
    # Heading +x (no move yet). Obstacle on the robot's left (robot below it): the repulsion
    # (-y) is to the right of the heading, turned counter-clockwise: +x, magnitude 0.5.
    assert _swirl([(50, 43.5)])[0] == pytest.approx([0.5, 0.0])
    # Obstacle on its right (robot above): repulsion +y, turned clockwise: +x again.
    assert _swirl([(50, 56.5)])[0] == pytest.approx([0.5, 0.0])
    # Obstacle dead ahead: repulsion -x (angle 180), turned clockwise: +y.
    assert _swirl([(43.5, 50)])[0] == pytest.approx([0.0, 0.5])


def test_swirl_heading_is_the_last_move():
    # Moving -x (from x = 51 to 50), below the obstacle: the repulsion -y is now to the left of
    # the heading, turned clockwise: -x, along the way the robot goes.
    v = _swirl([(50, 43.5)], heading_from=[(51, 43.5)])
    assert v[0] == pytest.approx([-0.5, 0.0])


def test_swirl_magnitude_and_inside_match_avoid_obstacle():
    assert np.linalg.norm(_swirl([(50, 40.5)])[0]) == pytest.approx(0.0)  # d = r + sphere
    assert np.linalg.norm(_swirl([(50, 46.4999)])[0]) == pytest.approx(1.0, abs=1e-4)
    # Within r = radius + margin: straight out from the centre, `inside` strong.
    assert _swirl([(50, 47.0)])[0] == pytest.approx([0.0, -1e6])


def test_swirl_does_not_contribute_without_obstacles():
    w = make_world({"mark": 1})
    assert not SwirlObstacle(SwirlObstacle.Params(sphere=6.0), w, slice(0, 1)).contributes()


# --- asynchronous updates ---------------------------------------------------------------------
def _scenario(root, updates):
    sc = scenario_with_mission(root / "missions/mark.yaml", None)
    sc.spec.motion.updates = updates
    return sc


def test_asynchronous_updates_are_reproducible_and_per_trial(root):
    sc = _scenario(root, "asynchronous")
    _, alone = simulate(sc, seed=3, trials=[2], steps=120, record=True)
    _, batch = simulate(sc, seed=3, trials=[0, 1, 2], steps=120, record=True)
    assert np.array_equal(alone.trace_pos[:, 0], batch.trace_pos[:, 2])
    _, sync = simulate(_scenario(root, "synchronous"), seed=3, trials=[2], steps=120, record=True)
    assert np.array_equal(sync.trace_pos[0], alone.trace_pos[0])  # the same placement
    assert not np.array_equal(sync.trace_pos[-1], alone.trace_pos[-1])


def test_asynchronous_robots_move_one_at_a_time(root):
    """Each robot's move is the one it would make on seeing the moves before its turn."""
    from pushpull.runtime.engine import Runtime
    from pushpull.spec.compile import compile_team
    from pushpull.targets.simulator import Simulator

    sc = _scenario(root, "asynchronous")
    team = compile_team(sc)
    sim = Simulator(sc.spec, team.world, 5, [0])
    rt = Runtime(team, sim, seed=5, trials=[0])
    moves = []
    real_act = sim.act

    def act(velocity, active):
        moves.append(np.flatnonzero(np.abs(velocity[0]).sum(axis=1) > 0))
        real_act(velocity, active)

    sim.act = act
    rt.run(3)
    n = team.world.n_agents
    assert len(moves) == 3 * n  # a move per robot per step, one robot at a time
    for step in range(3):
        turns = moves[step * n : (step + 1) * n]
        assert all(len(m) <= 1 for m in turns)
        movers = [int(m[0]) for m in turns if len(m)]
        assert len(movers) == len(set(movers)) >= n - 1  # the pusher holds still at first


def test_asynchronous_vectors_are_recorded_as_each_robot_summed_them(root):
    from pushpull.runtime.engine import Runtime
    from pushpull.spec.compile import compile_team
    from pushpull.targets.simulator import Simulator

    sc = _scenario(root, "asynchronous")
    team = compile_team(sc)
    sim = Simulator(sc.spec, team.world, 5, [0])
    result = Runtime(team, sim, seed=5, trials=[0]).run(20, record=True, vectors=[0, 1])
    terms, total = result.trace_terms, result.trace_total
    assert total.shape[:3] == (21, 1, 2) and np.abs(total[:-1]).sum() > 0
    # The terms add up to the sum each robot moved by.
    assert np.allclose(terms.sum(axis=3), total, atol=1e-5)


def test_asynchronous_transitions_are_recorded_at_each_robots_turn(root):
    sc = _scenario(root, "asynchronous")
    _, r = simulate(sc, seed=3, trials=2, steps=120, record=True)
    fired = r.trace_fired
    assert fired is not None and fired.shape[1:] == r.trace_state.shape[1:]
    # A robot whose state changed at a step has the transition that fired recorded there.
    changed = r.trace_state[1:] != r.trace_state[:-1]
    assert changed.any() and (fired[1 : len(changed) + 1][changed] >= 0).all()
