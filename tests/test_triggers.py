"""Triggers, and the FSA transitions they guard."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import make_world, percepts

from pushpull.behaviors import BindError
from pushpull.spec.parammodels import validate_params
from pushpull.triggers import (
    After,
    AllInRegion,
    Chance,
    Combined,
    CountInRegion,
    Far,
    InRegion,
    MovedLess,
    Near,
    NearObstacle,
    RoleAbsent,
    RoleState,
    StateTable,
    Urged,
)

TABLE = StateTable({"mark": {"Wait": 0, "Go": 1}, "pusher": {"Pause": 2, "Push": 3}})


def make(cls, world, agents, **params):
    return cls(cls.Params(**params), world, agents, TABLE)


def test_urged_counts_urging_agents_against_each_agents_threshold():
    w = make_world({"mark": 3, "pusher": 1}, attributes={"threshold": [1, 2, 2, np.nan]})
    trig = make(Urged, w, slice(0, 3), threshold_from="threshold")
    pts = [(40, 50), (41, 50), (42, 50), (30, 50)]
    urging = np.array([[False, False, True, True]])
    # Agent 0 sees 2 urging (agent 2 and the pusher) >= 1; agent 1 sees 2 >= 2; agent 2 sees
    # only the pusher (itself does not count): 1 < 2.
    assert trig(percepts(w, pts, urging=urging))[0].tolist() == [True, True, False]


def test_urged_counts_only_agents_in_sight():
    w = make_world({"mark": 1, "pusher": 1, "shill": 1}, obstacles=[((45.0, 50.0), 1.0)])
    trig = make(Urged, w, slice(0, 1), threshold=2)
    urging = np.array([[False, True, True]])
    # The shill at (50, 50) is behind the obstacle: only the pusher is seen, 1 < 2.
    hidden = percepts(w, [(40, 50), (40, 60), (50, 50)], urging=urging)
    assert trig(hidden)[0].tolist() == [False]
    # Move the shill into the open: 2 seen.
    seen = percepts(w, [(40, 50), (40, 60), (50, 58)], urging=urging)
    assert trig(seen)[0].tolist() == [True]


def test_urged_range_limits_the_count():
    w = make_world({"mark": 1, "pusher": 1})
    trig = make(Urged, w, slice(0, 1), threshold=1, range=5.0)
    urging = np.array([[False, True]])
    assert trig(percepts(w, [(40, 50), (45, 50)], urging=urging))[0].tolist() == [True]
    assert trig(percepts(w, [(40, 50), (45.01, 50)], urging=urging))[0].tolist() == [False]


def test_urged_needs_the_attribute():
    w = make_world({"mark": 2})
    with pytest.raises(BindError, match="no agent attribute 'threshold'"):
        make(Urged, w, slice(0, 2), threshold_from="threshold")


def test_urged_params_need_exactly_one_threshold():
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match="exactly one"):
        validate_params(Urged.Params, dict(threshold=1, threshold_from="threshold"))
    with pytest.raises(ValidationError, match="exactly one"):
        validate_params(Urged.Params, dict())


def test_role_state_watches_another_roles_state():
    w = make_world({"mark": 2, "pusher": 1})
    trig = make(RoleState, w, slice(0, 2), role="pusher", states=["Push"])
    pts = [(40, 50), (41, 50), (30, 50)]
    assert trig(percepts(w, pts, state=np.array([[0, 0, 2]])))[0].tolist() == [False, False]
    assert trig(percepts(w, pts, state=np.array([[0, 0, 3]])))[0].tolist() == [True, True]
    assert trig.watches() == [("pusher", "Push")]


def test_role_state_unknown_state_names_the_choices():
    w = make_world({"mark": 2, "pusher": 1})
    with pytest.raises(BindError, match=r"no state 'Psh'.*did you mean 'Push'"):
        make(RoleState, w, slice(0, 2), role="pusher", states=["Psh"])


def test_role_absent():
    w = make_world({"mark": 2, "pusher": 0})
    pts = [(40, 50), (41, 50)]
    assert make(RoleAbsent, w, slice(0, 2), role="pusher")(percepts(w, pts)).all()
    assert not make(RoleAbsent, w, slice(0, 2), role="mark")(percepts(w, pts)).any()


def test_after_counts_steps_in_the_current_state():
    w = make_world({"mark": 2})
    trig = make(After, w, slice(0, 2), steps=50)
    p = percepts(w, [(40, 50), (41, 50)], time_in_state=np.array([[49, 50]]))
    assert trig(p)[0].tolist() == [False, True]


def test_regions():
    w = make_world({"mark": 2})
    inside = make(InRegion, w, slice(0, 2), region="goal")
    every = make(AllInRegion, w, slice(0, 2), role="mark", region="goal")
    p = percepts(w, [(90, 60), (90, 60.001)])  # on the edge (radius 10), and just outside
    assert inside(p)[0].tolist() == [True, False]
    assert every(p)[0].tolist() == [False, False]
    p2 = percepts(w, [(90, 60), (85, 50)])
    assert every(p2)[0].tolist() == [True, True]


def test_all_in_region_is_false_for_an_empty_role():
    w = make_world({"mark": 0, "pusher": 1})
    trig = make(AllInRegion, w, slice(1, 1), role="mark", region="goal")
    assert not make(AllInRegion, w, slice(0, 1), role="mark", region="goal")(
        percepts(w, [(90, 50)])
    ).any()
    del trig


def test_combinators():
    w = make_world({"mark": 2})
    a = make(After, w, slice(0, 2), steps=10)
    r = make(InRegion, w, slice(0, 2), region="goal")
    p = percepts(w, [(90, 50), (10, 50)], time_in_state=np.array([[0, 20]]))
    assert Combined("any_of", [a, r], 2)(p)[0].tolist() == [True, True]
    assert Combined("all_of", [a, r], 2)(p)[0].tolist() == [False, False]
    assert Combined("not", [r], 2)(p)[0].tolist() == [False, True]
    assert Combined("any_of", [a, r], 2).describe() == "after 10 steps or in goal"


# --- FSA transitions in the runtime ---------------------------------------------------------
MISSION = """
role: mark
initial: A
states:
  A: {assemblage: Still}
  B: {assemblage: Still}
  C: {assemblage: Still, final: true}
transitions:
  - {from: A, to: B, when: {after: {steps: 3}}}
  - {from: A, to: C, when: {after: {steps: 0}}}
  - {from: B, to: C, when: {after: {steps: 2}}}
assemblages: [still.yaml]
"""

SCENARIO = """
name: t
arena: {width: 100, height: 100}
regions: {start: {center: [10, 50], radius: 10}, goal: {center: [90, 50], radius: 10}}
team:
  mark: {mission: mark.yaml, count: 2, placement: {uniform_in: start}}
steps: 10
"""


def test_transitions_fire_in_file_order_once_per_step(write):
    write("still.yaml", "assemblage: Still\nbehaviors: []\n")
    write("mark.yaml", MISSION)
    sc = write("scenario.yaml", SCENARIO)
    from pushpull.spec.models import load_scenario
    from pushpull.targets.simulate import simulate

    # A -> B (after 3) is listed before A -> C (after 0) but cannot fire at first, so A -> C wins
    # at step 0 and the agent never visits B.
    _, result = simulate(load_scenario(sc), steps=6, record=True)
    names = result.state_names
    assert [names[s] for s in result.trace_state[:, 0, 0]] == ["mark.C"] * 7


def test_time_in_state_resets_on_each_transition(write):
    write("still.yaml", "assemblage: Still\nbehaviors: []\n")
    write("mark.yaml", MISSION.replace("after: {steps: 0}", "after: {steps: 99}"))
    sc = write("scenario.yaml", SCENARIO)
    from pushpull.spec.models import load_scenario
    from pushpull.targets.simulate import simulate

    _, result = simulate(load_scenario(sc), steps=8, record=True)
    seq = [result.state_names[s].split(".")[1] for s in result.trace_state[:, 0, 0]]
    # States used for the moves of steps 0..8: A for 3 steps, B for 2, then C.
    assert seq == ["A", "A", "A", "B", "B", "C", "C", "C", "C"]
    assert result.occupancy[0].tolist() == [6, 4, 6]  # agent-steps, 2 agents, 8 moves


def test_near_counts_seen_robots_of_the_role_within_range():
    w = make_world({"mark": 2, "shill": 2, "pusher": 1}, obstacles=[((60.0, 50.0), 2.0)])
    trig = make(Near, w, slice(0, 2), role="shill", range=15.0, count=2)
    # Mark 0 at (40, 50) sees both shills (10 and 15 m away); mark 1 at (75, 50) has one shill
    # 10 m off and the other hidden behind the obstacle; the pusher, close to both, never counts.
    pts = [(40, 50), (75, 50), (50, 50), (55, 50), (41, 50)]
    assert trig(percepts(w, pts))[0].tolist() == [True, False]
    one = make(Near, w, slice(0, 2), role="shill", range=15.0)
    assert one(percepts(w, pts))[0].tolist() == [True, False]  # (55, 50) -> (75, 50) is hidden
    closer = [(40, 50), (75, 50), (50, 50), (55.01, 50), (41, 50)]
    assert trig(percepts(w, closer))[0].tolist() == [False, False]  # 15.01 m is out of range


def test_near_never_counts_the_robot_itself():
    w = make_world({"mark": 1})
    assert make(Near, w, slice(0, 1), role="mark", range=5.0)(percepts(w, [(40, 50)]))[0] == [False]


def test_far_is_near_negated():
    w = make_world({"mark": 1, "pusher": 1})
    trig = make(Far, w, slice(0, 1), role="pusher", range=10.0)
    assert trig(percepts(w, [(40, 50), (45, 50)]))[0].tolist() == [False]
    assert trig(percepts(w, [(40, 50), (51, 50)]))[0].tolist() == [True]


def test_near_and_far_name_an_unknown_role():
    w = make_world({"mark": 1})
    with pytest.raises(BindError, match=r"no role 'shil' \(known: mark\)"):
        make(Near, w, slice(0, 1), role="shil", range=5.0)
    with pytest.raises(BindError, match="no role 'shil'"):
        make(Far, w, slice(0, 1), role="shil", range=5.0)


def test_count_in_region_bounds_the_count():
    w = make_world({"mark": 3, "shill": 1})
    pts = [(90, 50), (91, 50), (50, 50), (10, 50)]
    p = percepts(w, pts)
    two = make(CountInRegion, w, slice(3, 4), role="mark", region="goal", at_least=2)
    three = make(CountInRegion, w, slice(3, 4), role="mark", region="goal", at_least=3)
    few = make(CountInRegion, w, slice(3, 4), role="mark", region="goal", at_most=1)
    assert (two(p)[0].tolist(), three(p)[0].tolist(), few(p)[0].tolist()) == (
        [True],
        [False],
        [False],
    )


def test_count_in_region_seen_counts_only_robots_in_sight():
    w = make_world({"mark": 2, "shill": 1}, obstacles=[((70.0, 50.0), 3.0)])
    seen = make(CountInRegion, w, slice(2, 3), role="mark", region="goal", at_least=2, seen=True)
    every = make(CountInRegion, w, slice(2, 3), role="mark", region="goal", at_least=2)
    p = percepts(w, [(90, 50), (90, 55), (50, 50)])  # (90, 50) hidden behind the obstacle
    assert seen(p)[0].tolist() == [False]
    assert every(p)[0].tolist() == [True]


def test_count_in_region_needs_one_bound_and_a_known_region():
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match="exactly one"):
        validate_params(CountInRegion.Params, dict(role="mark", region="goal"))
    with pytest.raises(BindError, match="no region 'gaol'"):
        make(
            CountInRegion,
            make_world({"mark": 1}),
            slice(0, 1),
            role="mark",
            region="gaol",
            at_least=1,
        )


def test_near_obstacle_measures_from_the_surface():
    w = make_world({"mark": 2}, obstacles=[((50.0, 50.0), 5.0)])
    trig = make(NearObstacle, w, slice(0, 2), range=2.0)
    assert trig(percepts(w, [(57, 50), (57.01, 50)]))[0].tolist() == [True, False]
    none = make_world({"mark": 1})
    assert make(NearObstacle, none, slice(0, 1), range=2.0)(percepts(none, [(1, 1)]))[0] == [False]


def test_moved_less_detects_a_stuck_robot_after_steps_in_the_state():
    w = make_world({"mark": 2})
    trig = make(MovedLess, w, slice(0, 2), distance=1.0, steps=3)
    trig.reset(1)
    out = []
    for t in range(6):
        # Robot 0 stands still; robot 1 moves 0.5 m a step (1.5 m over 3 steps).
        pts = [(40, 50), (40 + 0.5 * t, 60)]
        time_in = np.array([[t, t]])
        out.append(trig(percepts(w, pts, time_in_state=time_in, step=t))[0].tolist())
    assert out[:3] == [[False, False]] * 3  # not yet 3 steps of history
    assert out[3:] == [[True, False]] * 3


def test_moved_less_ignores_the_time_before_the_state_was_entered():
    w = make_world({"mark": 1})
    trig = make(MovedLess, w, slice(0, 1), distance=1.0, steps=2)
    trig.reset(1)
    for t, time_in in enumerate([5, 6, 0, 1, 2]):
        got = trig(percepts(w, [(40, 50)], time_in_state=np.array([[time_in]]), step=t))
    assert got[0].tolist() == [True]
    trig.reset(1)
    for t, time_in in enumerate([5, 6, 0, 1]):
        got = trig(percepts(w, [(40, 50)], time_in_state=np.array([[time_in]]), step=t))
    assert got[0].tolist() == [False]  # only 1 step in the new state


def test_chance_reads_its_own_column_of_the_uniform_numbers():
    w = make_world({"mark": 2})
    trig = make(Chance, w, slice(0, 2), p=0.5)
    trig.first_draw = 1
    u = np.array([[[0.9, 0.2], [0.1, 0.7]]])
    assert trig(percepts(w, [(1, 1), (2, 2)], uniform=u))[0].tolist() == [True, False]


def test_labels_carry_every_parameter_that_changes_the_meaning():
    w = make_world({"mark": 2, "shill": 1, "pusher": 1})
    cases = [
        (Urged, {"threshold": 1, "range": 15.0}, "urged >= 1 within 15 m"),
        (Near, {"role": "mark", "range": 15.0, "count": 2}, ">= 2 mark within 15 m"),
        (Near, {"role": "mark", "range": 15.0}, ">= 1 mark within 15 m"),
        (Far, {"role": "pusher", "range": 7.5}, "no pusher within 7.5 m"),
        (CountInRegion, {"role": "mark", "region": "goal", "at_most": 3}, "<= 3 mark in goal"),
        (NearObstacle, {"range": 2.0}, "obstacle within 2 m"),
        (MovedLess, {"distance": 0.5, "steps": 40}, "moved < 0.5 m in 40 steps"),
        (Chance, {"p": 0.01}, "chance 0.01 per step"),
        (RoleState, {"role": "pusher", "states": ["Push"], "count": 2}, ">= 2 pusher: Push"),
    ]
    for cls, params, text in cases:
        assert make(cls, w, slice(0, 2), **params).describe() == text


CHANCE_MISSION = """
role: mark
initial: A
assemblages: [still.yaml]
states:
  A: {assemblage: Still}
  B: {assemblage: Still}
transitions:
  - {from: A, to: B, when: {chance: {p: 0.2}}}
  - {from: B, to: A, when: {chance: {p: 0.2}}}
"""


def test_chance_is_per_trial_and_leaves_the_other_streams_alone(write):
    write("still.yaml", "assemblage: Still\nbehaviors: [{behavior: Wander}]\n")
    write("mark.yaml", CHANCE_MISSION)
    sc = write("scenario.yaml", SCENARIO)
    from pushpull.spec.models import load_scenario
    from pushpull.targets.simulate import simulate

    scenario = load_scenario(sc)
    _, three = simulate(scenario, trials=3, steps=40, record=True)
    _, alone = simulate(scenario, trials=[2], steps=40, record=True)
    assert np.array_equal(three.trace_state[:, 2], alone.trace_state[:, 0])
    assert len(set(three.trace_state[:, :, 0].ravel().tolist())) == 2  # both states visited
    # The wander noise is that of the same mission without random triggers.
    write("mark.yaml", CHANCE_MISSION.replace("p: 0.2", "p: 0.0"))
    _, fixed = simulate(load_scenario(sc), trials=3, steps=40, record=True)
    assert np.array_equal(three.trace_pos, fixed.trace_pos)


def test_two_chance_triggers_draw_different_numbers(write):
    write("still.yaml", "assemblage: Still\nbehaviors: []\n")
    write("mark.yaml", CHANCE_MISSION)
    from pushpull.spec.compile import compile_team
    from pushpull.spec.models import load_scenario

    team = compile_team(load_scenario(write("scenario.yaml", SCENARIO)))
    assert team.draws == 2
    assert sorted(t.trigger.first_draw for t in team.roles[0].transitions) == [0, 1]
