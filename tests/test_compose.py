"""Missions that compose: params with defaults, states that run sub-missions, and their flat machine."""

from __future__ import annotations

import numpy as np
import pytest

from pushpull.errors import SpecError
from pushpull.spec.models import load_mission, load_scenario

STILL = "assemblage: Still\nbehaviors: []\n"

SCENARIO = """
name: compose
arena: {width: 100, height: 100}
regions:
  start: {center: [10, 50], radius: 10}
  goal: {center: [90, 50], radius: 10}
  a: {center: [30, 50], radius: 5}
team:
  mark: {mission: mark.yaml, count: 2, placement: {uniform_in: start}}
steps: 30
"""

# Inside Loop, the robot moves between In1 and In2 every step; the outer transition leaves Loop
# after 5 steps in it, counted from entering it.
PARENT = """
role: mark
initial: Start
assemblages: [still.yaml]
params:
  stay: 5
states:
  Start: {assemblage: Still}
  Loop:
    mission: loop.yaml
    params: {step: 1}
    exits: {Out: Start}
  End: {assemblage: Still, final: true}
transitions:
  - {from: Start, to: Loop, when: {after: {steps: 2}}}
  - {from: Loop, to: End, when: {after: {steps: "${stay}"}}}
"""

LOOP = """
description: two states, one step each
assemblages: [still.yaml]
params:
  step: 3
initial: In1
states:
  In1: {assemblage: Still}
  In2: {assemblage: Still}
  Out: {assemblage: Still, final: true}
transitions:
  - {from: In1, to: In2, when: {after: {steps: "${step}"}}}
  - {from: In2, to: Out, when: {after: {steps: 99}}}
  - {from: In2, to: In1, when: {after: {steps: "${step}"}}}
"""


@pytest.fixture
def nested(write):
    write("still.yaml", STILL)
    write("loop.yaml", LOOP)
    write("mark.yaml", PARENT)
    return write("scenario.yaml", SCENARIO)


def _states(scenario_file, steps=14):
    from pushpull.targets.simulate import simulate

    _, result = simulate(load_scenario(scenario_file), steps=steps, record=True)
    return [result.state_names[s].split(".", 1)[1] for s in result.trace_state[:, 0, 0]]


def test_a_sub_mission_runs_as_states_of_one_flat_machine(nested):
    from pushpull.spec.compile import compile_team

    team = compile_team(load_scenario(nested))
    assert team.state_names == [
        "mark.Start",
        "mark.Loop/In1",
        "mark.Loop/In2",
        "mark.End",
    ]  # the exit state Out is not a state: entering it enters Start
    seq = _states(nested)
    # Start for 2 moves; then Loop, moving between In1 and In2 each step; after 5 steps in Loop
    # (not 5 in one inner state) the outer transition takes the robot to End.
    assert seq[:2] == ["Start", "Start"]
    assert seq[2:7] == ["Loop/In1", "Loop/In2", "Loop/In1", "Loop/In2", "Loop/In1"]
    assert seq[7:] == ["End"] * (len(seq) - 7)


def test_exits_lead_to_the_parent_state(write, nested):
    write("loop.yaml", LOOP.replace("steps: 99", "steps: 0"))
    write("mark.yaml", PARENT.replace('"${stay}"', "50"))
    seq = _states(nested, steps=10)
    # In1 -> In2 -> Out, which is Start's entry: Start 2 moves, In1, In2, then Start again.
    assert seq[:6] == ["Start", "Start", "Loop/In1", "Loop/In2", "Start", "Start"]


def test_outer_transitions_are_tried_before_the_inner_ones(write, nested):
    write("mark.yaml", PARENT.replace('"${stay}"', "0"))
    seq = _states(nested, steps=6)
    assert "Loop/In2" not in seq  # Loop -> End holds at once and wins over In1 -> In2


def test_params_take_their_defaults_and_the_values_given(nested):
    m = load_mission(nested.parent / "mark.yaml")
    assert m.params == {"stay": 5}
    assert m.subs["Loop"].params == {"step": 1}
    assert m.spec.transitions[1].when == {"after": {"steps": 5}}  # a number, not text


def test_a_scenario_can_set_a_missions_params(write, nested):
    text = SCENARIO.replace("mission: mark.yaml,", "mission: mark.yaml, params: {stay: 2},")
    sc = write("scenario.yaml", text)
    assert load_scenario(sc).missions["mark"].params == {"stay": 2}


@pytest.mark.parametrize(
    ("file", "old", "new", "where", "message"),
    [
        # a problem inside the sub-mission is reported in the sub-mission's file
        ("loop.yaml", "to: In1,", "to: In3,", "loop.yaml:13:21", "unknown state 'In3'"),
        (
            "loop.yaml",
            '"${step}"}}}\n',
            '"${stp}"}}}\n',
            "loop.yaml:11:48",
            "unknown parameter '${stp}' (did you mean 'step'?)",
        ),
        (
            "mark.yaml",
            "params: {step: 1}",
            "params: {stpe: 1}",
            "mark.yaml:10:14",
            "has no parameter 'stpe' (did you mean 'step'?)",
        ),
        (
            "mark.yaml",
            "exits: {Out: Start}",
            "exits: {In1: Start}",
            "mark.yaml:11:13",
            "exit 'In1'",
        ),
        (
            "mark.yaml",
            "mission: loop.yaml",
            "mission: lop.yaml",
            "mark.yaml:9:14",
            "no mission file",
        ),
        (
            "mark.yaml",
            "mission: loop.yaml",
            "mission: mark.yaml",
            "mark.yaml:9:14",
            "the missions run each other in a circle",
        ),
        (
            "loop.yaml",
            '"${step}"}}}\n',
            "{x: 1}}}}\n",
            "loop.yaml:11:48",
            "Input should be a valid integer",
        ),
    ],
)
def test_problems_are_located_in_the_file_that_has_them(
    write, nested, file, old, new, where, message
):
    text = {"loop.yaml": LOOP, "mark.yaml": PARENT}[file]
    assert old in text
    write(file, text.replace(old, new, 1))
    with pytest.raises(SpecError) as info:
        load_scenario(nested)
    shown = [str(p) for p in info.value.problems]
    assert any(where in s and message in s for s in shown), shown


def test_a_param_used_in_a_trigger_is_checked_against_the_scenario(write, nested):
    from pushpull.spec.compile import compile_team

    write(
        "loop.yaml",
        LOOP.replace(
            '{after: {steps: "${step}"}}}\n', '{in_region: {region: "${r}"}}}\n', 1
        ).replace("  step: 3", "  step: 3\n  r: b"),
    )
    with pytest.raises(SpecError) as info:
        compile_team(load_scenario(nested))
    assert any(
        "the scenario has no region 'b'" in str(p) and "loop.yaml:12:53" in str(p)
        for p in info.value.problems
    ), info.value.problems


def test_role_state_on_a_state_running_a_sub_mission_counts_every_state_inside(write, nested):
    from pushpull.spec.compile import compile_team

    text = SCENARIO.replace(
        "team:\n",
        "team:\n  shill: {mission: shill.yaml, count: 1, placement: {uniform_in: start}}\n",
    )
    write(
        "shill.yaml",
        """
role: shill
initial: Wait
assemblages: [still.yaml]
states:
  Wait: {assemblage: Still}
  Go: {assemblage: Still, final: true}
transitions:
  - {from: Wait, to: Go, when: {role_state: {role: mark, states: [Loop]}}}
""",
    )
    team = compile_team(load_scenario(write("scenario.yaml", text)))
    trig = team.roles[0].transitions[0].trigger
    ids = {team.state_names[i] for i in trig.ids}
    assert ids == {"mark.Loop/In1", "mark.Loop/In2"}


def test_the_fsa_graph_is_below_spec_and_diagram():
    import subprocess
    import sys

    code = (
        "import sys, pushpull.spec.fsa; "
        "assert 'pushpull.spec.models' not in sys.modules and 'pushpull.views.diagram' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    code = "import sys, pushpull.spec.models; assert 'pushpull.views.diagram' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_chance_inside_a_sub_mission_gets_its_own_numbers(write, nested):
    from pushpull.spec.compile import compile_team

    write("loop.yaml", LOOP.replace('{after: {steps: "${step}"}}', "{chance: {p: 0.5}}"))
    team = compile_team(load_scenario(nested))
    assert team.draws == 2
    assert (
        np.unique([t.first_draw for t in team.triggers() for t in t.leaves() if t.draws]).size == 2
    )


def test_sub_missions_that_multiply_beyond_a_bound_are_refused(write):
    """Ten states each running a file of ten states each running ... is refused, not built."""
    write("still.yaml", STILL)
    leaf = "assemblages: [still.yaml]\ninitial: S0\nstates:\n"
    leaf += "".join(f"  S{i}: {{assemblage: Still, final: true}}\n" for i in range(10))
    leaf += "transitions:\n" + "".join(
        f"  - {{from: S0, to: S{i}, when: {{after: {{steps: 1}}}}}}\n" for i in range(1, 10)
    )
    write(
        "l0.yaml", leaf.replace("S0: {assemblage: Still, final: true}", "S0: {assemblage: Still}")
    )
    for k in range(1, 5):
        text = "assemblages: [still.yaml]\ninitial: S0\nstates:\n"
        text += "".join(f"  S{i}: {{mission: l{k - 1}.yaml, final: true}}\n" for i in range(10))
        text += "transitions:\n" + "".join(
            f"  - {{from: S0, to: S{i}, when: {{after: {{steps: 1}}}}}}\n" for i in range(1, 10)
        )
        write(
            f"l{k}.yaml",
            text.replace("S0: {mission: l", "S0: {mission: l", 1).replace(
                f"S0: {{mission: l{k - 1}.yaml, final: true}}", f"S0: {{mission: l{k - 1}.yaml}}"
            ),
        )
    top = write("top.yaml", "role: mark\n" + (write("x.yaml", "").parent / "l4.yaml").read_text())
    with pytest.raises(SpecError, match="more than 10000 states once flattened"):
        load_mission(top)
