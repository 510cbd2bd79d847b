"""Plugins that misbehave: every call into a behaviour's or trigger's code is contained.

Each case installs a fake distribution (test_plugins.fake_dist) whose behaviour or trigger
raises, exits, prints, returns what the runtime cannot use or writes into its percepts, and
runs it on the numpy path (several trials), on the scalar path (one trial of a small team) or
through the command line. What must hold: one PluginFailure (exit 1) whose message names the
class, its distribution, where the team uses it, the step and the cause, printable; no
traceback; stdout of --json stays JSON; nothing half written.
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest
import test_plugins
from hostile_names import HOSTILE_NAMES, REFUSED_NAMES

from pushpull.cli.main import main
from pushpull.escaping import printable
from pushpull.runtime.engine import Runtime
from pushpull.runtime.failures import PluginFailure
from pushpull.spec.compile import compile_team
from pushpull.spec.registry import default_registry
from pushpull.targets.simulate import scenario_with_mission
from pushpull.targets.simulator import Simulator

ROOT = Path(__file__).resolve().parent.parent
DEFAULT = ROOT / "scenarios" / "default.yaml"
DIST = "hostile-plugin 0.1"  # how the messages name the fake distribution

fake_dist = test_plugins.fake_dist
fresh_default = test_plugins.fresh_default

HEAD = """
import math
import sys

import numpy as np

from pushpull.behaviors import Behavior
from pushpull.triggers import Trigger

"""

#: A trigger that holds for nobody: the mission's transition guard, unless a case gives one.
QUIET = """
class Boom(Trigger):
    name = "Boom"

    def __call__(self, p):
        return np.zeros((p.pos.shape[0], self.n), dtype=bool)

    def describe(self):
        return "boom"
"""

#: A behaviour that does nothing wrong: the assemblage's term, unless a case gives one.
CALM = """
class Hostile(Behavior):
    name = "Hostile"

    def __call__(self, p):
        return np.zeros((p.pos.shape[0], self.n, 2))
"""


@pytest.fixture
def team_of(fake_dist, fresh_default, write):
    """team_of(behavior=..., trigger=..., when=...) -> the default scenario with a mark mission
    whose assemblage holds the fake plugin's behaviour `Hostile` beside Wander, and whose one
    transition is guarded by `when` (default: the plugin's trigger `Boom`)."""

    def make(behavior: str = CALM, trigger: str = QUIET, when: str = "{Boom: {}}", stop=None):
        source = HEAD + textwrap.dedent(behavior) + "\n" + textwrap.dedent(trigger)
        fake_dist(
            "hostile-plugin",
            "0.1",
            {
                "pushpull.behaviors": {"Hostile": "hostile_plugin:Hostile"},
                "pushpull.triggers": {"Boom": "hostile_plugin:Boom"},
            },
            {"hostile_plugin": source},
        )
        write(
            "assemblages/a.yaml",
            "assemblage: A\nbehaviors:\n  - behavior: Hostile\n  - behavior: Wander\n",
        )
        write("assemblages/b.yaml", "assemblage: B\nbehaviors:\n  - behavior: Wander\n")
        mission = write(
            "missions/mark.yaml",
            f"""
            role: mark
            initial: S
            assemblages: [../assemblages]
            states:
              S: {{assemblage: A}}
              T: {{assemblage: B, final: true}}
            transitions:
              - {{from: S, to: T, when: {when}}}
            """,
        )
        scenario_file = DEFAULT
        if stop is not None:
            text = DEFAULT.read_text().replace("stop_when: {all_in_region", f"stop_when: {stop}\n#")
            scenario_file = write(
                "scenarios/s.yaml", text.replace("../missions/", str(ROOT) + "/missions/")
            )
        return mission, scenario_with_mission(mission, scenario_file)

    return make


def run(scenario, trials: int = 3, steps: int = 6):
    """Run `trials` trials: 3 take the numpy path, 1 the scalar path (asserted)."""
    team = compile_team(scenario)
    indices = list(range(trials))
    sim = Simulator(scenario.spec, team.world, 1, indices)
    rt = Runtime(team, sim, 1, indices, small=True)  # (whatever PUSHPULL_REFERENCE says)
    assert rt.path == ("scalar" if trials == 1 else "numpy")
    return rt.run(steps)


PATHS = pytest.mark.parametrize("trials", [3, 1], ids=["numpy", "scalar"])


def failure_of(scenario, trials=3, steps=6) -> str:
    with pytest.raises(PluginFailure) as info:
        run(scenario, trials, steps)
    return str(info.value)


def names_the_behaviour(text: str, step: int | None = 0) -> None:
    assert text.startswith(f"behaviour Hostile ({DIST}, hostile_plugin:Hostile)"), text
    assert "in assemblage A (role mark)" in text, text
    if step is not None:
        assert f"at step {step}:" in text, text


def names_the_trigger(text: str, step: int | None = 0) -> None:
    assert f"trigger Boom ({DIST}, hostile_plugin:Boom)" in text, text
    assert "on the transition S -> T (role mark)" in text, text
    if step is not None:
        assert f"at step {step}:" in text, text


def returns(expr: str, kernel: str | None = None) -> str:
    """A behaviour whose __call__ returns `expr` (p: the percepts; b, n: trials and robots)."""
    out = f"""
    class Hostile(Behavior):
        name = "Hostile"

        def __call__(self, p):
            b, n = p.pos.shape[0], self.n
            return {expr}
    """
    if kernel is not None:
        out += f"""
        def kernel(self, s):
            n = self.n
            return {kernel}
    """
    return out


# --- behaviours: what they return -------------------------------------------------------------
@PATHS
@pytest.mark.parametrize(
    ("expr", "cause"),
    [
        ("np.full((b, n, 2), np.nan)", "returned non-finite values (NaN or infinity"),
        ("[[0.0, 0.0]] * n", "returned a list; it must return a numpy array of shape"),
        ("np.zeros((b, n, 3))", "returned an array of shape [{b}, 4, 3]; it must return"),
        ("np.zeros((1, 1, 2))", "returned an array of shape [1, 1, 2]; it must return"),
        ("np.zeros((b, n, 2), dtype=int)", "returned an array of dtype int"),
        ("np.zeros((b, n, 2), dtype=object)", "returned an array of dtype object"),
        ("None", "returned a NoneType"),
    ],
    ids=["nan", "list", "three-columns", "broadcastable", "ints", "objects", "none"],
)
def test_a_result_the_runtime_cannot_use_is_refused_naming_the_behaviour(
    team_of, trials, expr, cause
):
    _, scenario = team_of(returns(expr))
    text = failure_of(scenario, trials)
    names_the_behaviour(text)
    assert cause.format(b=trials) in text, text


@PATHS
def test_a_non_finite_value_at_a_later_step_names_that_step(team_of, trials):
    _, scenario = team_of(returns("np.full((b, n, 2), np.inf if p.step == 3 else 0.0)"))
    names_the_behaviour(failure_of(scenario, trials), step=3)


def test_a_float32_result_or_an_ndarray_subclass_is_used_as_an_array(team_of):
    _, scenario = team_of(
        returns("np.ma.zeros((b, n, 2)) if p.step % 2 else np.zeros((b, n, 2), np.float32)")
    )
    for trials in (3, 1):
        assert run(scenario, trials).steps_run.tolist() == [6] * trials


# --- behaviours: what they raise --------------------------------------------------------------
@PATHS
@pytest.mark.parametrize(
    ("statement", "cause"),
    [
        ("1 / 0", "__call__ raised ZeroDivisionError: division by zero"),
        ("sys.exit(3)", "__call__ raised SystemExit: 3"),
        (
            "raise ValueError('no \\x1b[2J\\u202e way')",
            "__call__ raised ValueError: no \\x1b[2J\\u202e way",
        ),
        ("self.helper()", "__call__ raised AttributeError"),
        ("raise MemoryError", "__call__ raised MemoryError"),
    ],
    ids=["zero-division", "sys-exit", "escape-sequences", "attribute", "memory"],
)
def test_an_exception_in_a_step_is_one_failure_naming_the_behaviour(
    team_of, trials, statement, cause
):
    body = f"""
    class Hostile(Behavior):
        name = "Hostile"

        def __call__(self, p):
            if p.step == 2:
                {statement}
            return np.zeros((p.pos.shape[0], self.n, 2))
    """
    _, scenario = team_of(body)
    with pytest.raises(PluginFailure) as info:
        run(scenario, trials)
    text = str(info.value)
    names_the_behaviour(text, step=2)
    assert cause in text, text
    assert "\x1b" not in text and "\u202e" not in text
    assert info.value.exit_code == 1


@PATHS
def test_ctrl_c_inside_a_behaviour_is_still_ctrl_c(team_of, trials):
    _, scenario = team_of(returns("(_ for _ in ()).throw(KeyboardInterrupt)"))
    with pytest.raises(KeyboardInterrupt):
        run(scenario, trials)


@PATHS
@pytest.mark.parametrize(
    ("method", "where"),
    [
        ("def reset(self, batch):\n        raise RuntimeError('reset failed')", "at reset"),
        ("def contributes(self):\n        raise RuntimeError('asked')", "when the run was set up"),
    ],
    ids=["reset", "contributes"],
)
def test_reset_and_contributes_are_contained(team_of, trials, method, where):
    body = CALM + "\n    " + method + "\n"
    _, scenario = team_of(body)
    text = failure_of(scenario, trials)
    names_the_behaviour(text, step=None)
    assert where in text and "RuntimeError: " in text, text


def test_an_init_that_raises_is_named_with_its_line(team_of):
    body = (
        CALM
        + "\n    def __init__(self, params, world, agents):\n        raise ValueError('nope')\n"
    )
    _, scenario = team_of(body)
    with pytest.raises(PluginFailure) as info:
        compile_team(scenario)
    text = str(info.value)
    assert text.startswith(f"behaviour Hostile ({DIST}, hostile_plugin:Hostile) in assemblage A")
    assert "a.yaml:3:" in text and "__init__ raised ValueError: nope" in text, text


# --- behaviours: writing into what they are given ---------------------------------------------
@PATHS
@pytest.mark.parametrize(
    "statement",
    [
        "p.pos[:] = 0.0",
        "p.state[:] = 0",
        "p.noise[...] = 0.5",
        "p.dist[:] = 0.0",
        "p.visible[:] = False",
        "p.time_in_state += 1",
        "self.world.obstacle_centers[:] = 0.0",
        "self.world.regions['goal'].center[:] = 0.0",
        "self.world.attributes['threshold'][:] = 0.0",
    ],
)
def test_percepts_and_the_world_are_read_only(team_of, trials, statement):
    body = f"""
    class Hostile(Behavior):
        name = "Hostile"

        def __call__(self, p):
            {statement}
            return np.zeros((p.pos.shape[0], self.n, 2))
    """
    _, scenario = team_of(body)
    text = failure_of(scenario, trials)
    names_the_behaviour(text)
    assert "ValueError: " in text and "read-only" in text, text


@PATHS
def test_a_behaviour_that_reads_the_percepts_changes_nothing(team_of, trials):
    """Read-only percepts give the numbers writable ones gave, and the target's own positions
    stay writable (the runtime moves the robots by writing them)."""
    import sys

    body = """
    READ = True

    class Hostile(Behavior):
        name = "Hostile"

        def __call__(self, p):
            out = np.zeros((p.pos.shape[0], self.n, 2))
            if READ:  # every array of the percepts, read
                out += 0.0 * (p.pos[:, self.agents] + p.noise[:, self.agents])
                out += 0.0 * (p.dist.sum() + p.visible.sum() + p.state.sum())
            return out
    """
    _, scenario = team_of(body)
    found = []
    for read in (True, False):
        sys.modules["hostile_plugin"].READ = read
        team = compile_team(scenario)
        indices = list(range(trials))
        sim = Simulator(scenario.spec, team.world, 1, indices)
        Runtime(team, sim, 1, indices).run(8)
        assert sim.pos.flags.writeable
        found.append(sim.pos.copy())
    assert np.array_equal(found[0], found[1])


# --- the scalar path's kernels ----------------------------------------------------------------
@pytest.mark.parametrize(
    ("kernel", "cause", "step"),
    [
        ("[(0.0, 0.0)] * (n - 1)", "kernel returned 3 values for 4 robots", 0),
        ("[(math.nan, 0.0)] * n", "kernel returned non-finite values (NaN or infinity", 0),
        ("[(0.0, 0.0, 0.0)] * n", "kernel returned a tuple for robot 0; it must be an (x, y)", 0),
        ("[('x', 0.0)] * n", "kernel returned a str in robot 0's pair, not a number", 0),
        ("np.zeros((n, 2))", "kernel returned a ndarray; it must return a list of 4", 0),
        ("[(0.0, 0.0)] * n if s.step < 2 else [('x', 0.0)] * n", "kernel returned a str", 2),
        ("[(0.0, 0.0)] * n if s.step < 2 else [(0.0, 0.0)]", "kernel returned 1 values", 2),
        ("[(0.0, 0.0)] * n if s.step < 2 else 1 / 0", "kernel raised ZeroDivisionError", 2),
    ],
    ids=["short", "nan", "triples", "strings", "array", "strings-later", "short-later", "raises"],
)
def test_a_kernel_s_result_is_checked(team_of, kernel, cause, step):
    _, scenario = team_of(returns("np.zeros((b, n, 2))", kernel))
    text = failure_of(scenario, trials=1)
    names_the_behaviour(text, step)
    assert cause in text, text


def test_a_kernel_writing_into_the_scalar_percepts_moves_no_robot_into_another_state(team_of):
    """The runtime reads the states from its own copy, whatever a trigger's kernel does to
    the lists it is given."""
    import sys

    trigger = """
    SPOIL = True

    class Boom(Trigger):
        name = "Boom"

        def __call__(self, p):
            return np.zeros((p.pos.shape[0], self.n), dtype=bool)

        def kernel(self, s):
            if SPOIL:
                s.state[:] = [s.state[-1]] * len(s.state)
            return [False] * self.n

        def describe(self):
            return "boom"
    """
    _, scenario = team_of(trigger=trigger)
    states = []
    for spoil in (True, False):
        sys.modules["hostile_plugin"].SPOIL = spoil
        team = compile_team(scenario)
        result = Runtime(team, Simulator(scenario.spec, team.world, 1, [0]), 1, [0]).run(
            8, record=True
        )
        states.append(result.trace_state)
    assert np.array_equal(states[0], states[1])


# --- triggers ---------------------------------------------------------------------------------
def boom(expr: str, kernel: str | None = None, describe: str = '"boom"') -> str:
    out = f"""
    class Boom(Trigger):
        name = "Boom"

        def __call__(self, p):
            b, n = p.pos.shape[0], self.n
            return {expr}

        def describe(self):
            return {describe}
    """
    if kernel is not None:
        out += f"""
        def kernel(self, s):
            n = self.n
            return {kernel}
    """
    return out


@PATHS
@pytest.mark.parametrize(
    ("expr", "cause"),
    [
        ("1 / 0", "__call__ raised ZeroDivisionError"),
        ("sys.exit(3)", "__call__ raised SystemExit: 3"),
        ("np.zeros((b, n))", "returned an array of dtype float64; it must return"),
        ("np.zeros(b, dtype=bool)", "returned an array of shape [{b}]; it must return"),
        ("[False] * n", "returned a list; it must return a numpy array of shape"),
    ],
    ids=["raises", "sys-exit", "floats", "one-per-trial", "list"],
)
def test_a_trigger_that_fails_is_named_with_its_transition(team_of, trials, expr, cause):
    _, scenario = team_of(trigger=boom(expr))
    text = failure_of(scenario, trials)
    names_the_trigger(text)
    assert cause.format(b=trials) in text, text


@PATHS
def test_a_failing_trigger_inside_a_combination_is_the_one_named(team_of, trials):
    when = "{any_of: [{after: {steps: 1000}}, {all_of: [{Boom: {}}, {not: {after: {steps: 0}}}]}]}"
    _, scenario = team_of(
        trigger=boom("np.zeros((b, n), bool) if p.step < 2 else 1 / 0"), when=when
    )
    text = failure_of(scenario, trials)
    names_the_trigger(text, step=2)
    assert "ZeroDivisionError" in text and "combined" not in text, text


@pytest.mark.parametrize(
    ("kernel", "cause"),
    [
        ("[0.5] * n", "kernel returned a float for robot 0, not a bool"),
        ("[False] * (n + 1)", "kernel returned 5 values for 4 robots"),
        ("None", "kernel returned a NoneType"),
    ],
    ids=["floats", "long", "none"],
)
def test_a_trigger_kernel_s_result_is_checked(team_of, kernel, cause):
    _, scenario = team_of(trigger=boom("np.zeros((b, n), bool)", kernel))
    text = failure_of(scenario, trials=1)
    names_the_trigger(text)
    assert cause in text, text


@PATHS
def test_a_stop_when_trigger_that_fails_is_named(team_of, trials):
    _, scenario = team_of(
        trigger=boom("np.zeros((b, n), bool) if p.step < 1 else 1 / 0"), stop="{Boom: {}}"
    )
    text = failure_of(scenario, trials)
    assert f"trigger Boom ({DIST}, hostile_plugin:Boom)" in text
    assert "in the scenario's stop_when, at step 1" in text, text


@pytest.mark.parametrize(
    ("describe", "cause"),
    [("1 / 0", "describe raised ZeroDivisionError"), ("None", "describe() returned a NoneType")],
    ids=["raises", "none"],
)
def test_describe_is_checked_when_the_team_is_compiled(team_of, describe, cause):
    _, scenario = team_of(trigger=boom("np.zeros((b, n), bool)", describe=describe))
    with pytest.raises(PluginFailure) as info:
        compile_team(scenario)
    names_the_trigger(str(info.value), step=None)
    assert cause in str(info.value)


def test_watches_is_checked_when_the_team_is_compiled(team_of):
    trigger = QUIET + "\n    def watches(self):\n        return [('pusher', 3)]\n"
    _, scenario = team_of(trigger=trigger)
    with pytest.raises(PluginFailure) as info:
        compile_team(scenario)
    names_the_trigger(str(info.value), step=None)
    assert "watches() must return a list of (role, state) pairs" in str(info.value)


def test_a_trigger_s_init_calling_sys_exit_is_named(team_of):
    trigger = QUIET + "\n    def __init__(self, *args):\n        sys.exit(4)\n"
    _, scenario = team_of(trigger=trigger)
    with pytest.raises(PluginFailure) as info:
        compile_team(scenario)
    names_the_trigger(str(info.value), step=None)
    assert "__init__ raised SystemExit: 4" in str(info.value)


# --- importing a plugin -----------------------------------------------------------------------
def _importing(fake_dist, source: str) -> None:
    fake_dist(
        "hostile-plugin",
        "0.1",
        {"pushpull.behaviors": {"Hostile": "hostile_plugin:Hostile"}},
        {"hostile_plugin": HEAD + textwrap.dedent(source)},
    )


def _mission_using_hostile(write) -> Path:
    write(
        "assemblages/a.yaml",
        "assemblage: A\nbehaviors:\n  - behavior: Hostile\n  - behavior: Wander\n",
    )
    return write(
        "missions/mark.yaml",
        """
        role: mark
        initial: S
        assemblages: [../assemblages]
        states:
          S: {assemblage: A, final: true}
        """,
    )


METACLASS = """
class Meta(type):
    def __getattribute__(cls, attr):
        if attr == "name":
            raise RuntimeError("no name for you")
        return super().__getattribute__(attr)


class Hostile(Behavior, metaclass=Meta):
    def __call__(self, p):
        return np.zeros((p.pos.shape[0], self.n, 2))
"""


@pytest.mark.parametrize(
    ("source", "cause"),
    [
        ("sys.exit(3)\n" + CALM, "failed to import: SystemExit: 3"),
        (
            "raise SystemExit('bye \\x1b]0;title\\x07')\n" + CALM,
            "failed to import: SystemExit: bye \\x1b]0;title\\x07",
        ),
        ("raise GeneratorExit\n" + CALM, "failed to import: GeneratorExit"),
        (METACLASS, "failed when its class was read: RuntimeError: no name for you"),
    ],
    ids=["exit-code", "exit-message", "generator-exit", "metaclass"],
)
def test_a_plugin_that_fails_on_import_is_reported_naming_its_entry_point(
    fake_dist, fresh_default, write, capsys, source, cause
):
    _importing(fake_dist, source)
    reg = default_registry()
    (problem,) = [p for p in reg.problems if p.name == "Hostile"]
    text = str(problem)
    assert text == f"behavior plugin 'Hostile' (hostile_plugin:Hostile) from {DIST}: {cause}"
    assert "\x1b" not in text and "\x07" not in text
    # The command goes on and says so: `behaviors list` exits 1 naming it ...
    assert main(["behaviors", "list"]) == 1
    out, err = capsys.readouterr()
    assert "Repel" in out and "hostile_plugin:Hostile" in err and DIST in err
    assert "Traceback" not in out + err
    # ... and a mission using it is refused at its line, naming the plugin.
    mission = _mission_using_hostile(write)
    assert main(["mission", "run", str(mission), "--scenario", str(DEFAULT), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "'Hostile' is unavailable" in err and DIST in err and cause.split(": ")[1] in err, err
    assert "Traceback" not in err


def test_ctrl_c_while_a_plugin_imports_is_still_ctrl_c(fake_dist, fresh_default):
    _importing(fake_dist, "raise KeyboardInterrupt\n" + CALM)
    with pytest.raises(KeyboardInterrupt):
        default_registry()


@pytest.mark.parametrize("json_flag", [True, False], ids=["json", "text"])
def test_what_a_plugin_prints_on_import_goes_to_stderr(
    fake_dist, fresh_default, write, capfd, json_flag
):
    """print() and writes to file descriptor 1 alike: --json's output stays one JSON object."""
    noisy = "print('hello from the plugin')\nimport os\nos.write(1, b'raw bytes on fd 1\\n')\n"
    _importing(fake_dist, noisy + CALM)
    mission = _mission_using_hostile(write)
    args = ["mission", "run", str(mission), "--scenario", str(DEFAULT), "--steps", "3", "--quiet"]
    assert main(args + (["--json"] if json_flag else [])) == 0
    out, err = capfd.readouterr()
    assert "hello from the plugin" in err and "raw bytes on fd 1" in err
    assert "hello" not in out and "raw bytes" not in out
    if json_flag:
        assert json.loads(out)["steps"] == 3


# --- through the command line -----------------------------------------------------------------
@pytest.mark.parametrize(
    ("body", "cause"),
    [
        (returns("np.full((b, n, 2), np.nan)"), "returned non-finite values"),
        (returns("[[0.0, 0.0]] * n"), "returned a list"),
        (returns("np.zeros((b, n, 3))"), "returned an array of shape [1, 4, 3]"),
        (returns("1 / 0"), "__call__ raised ZeroDivisionError: division by zero"),
        (returns("sys.exit(3)"), "__call__ raised SystemExit: 3"),
        (returns("p.pos.__setitem__(slice(None), 0.0)"), "read-only"),
    ],
    ids=["nan", "list", "three-columns", "raises", "sys-exit", "writes-positions"],
)
@pytest.mark.parametrize("reference", ["", "1"], ids=["scalar", "numpy"])
def test_mission_run_prints_one_error_naming_the_plugin(
    team_of, capsys, monkeypatch, body, cause, reference
):
    mission, _ = team_of(body)
    monkeypatch.setenv("PUSHPULL_REFERENCE", reference)
    code = main(["mission", "run", str(mission), "--scenario", str(DEFAULT), "--quiet", "--json"])
    out, err = capsys.readouterr()
    assert code == 1 and out == ""
    assert err.startswith(f"pushpull: error: behaviour Hostile ({DIST}, hostile_plugin:Hostile)")
    assert "in assemblage A (role mark), at step 0" in err and cause in err, err
    assert "Traceback" not in err and err.count("\n") == 1


def test_a_failed_run_leaves_no_files_and_the_folder_can_be_used_again(team_of, capsys, tmp_path):
    import sys

    body = """
    FAIL = True

    class Hostile(Behavior):
        name = "Hostile"

        def __call__(self, p):
            if FAIL and p.step == 4:
                raise RuntimeError("late")
            return np.zeros((p.pos.shape[0], self.n, 2))
    """
    mission, _ = team_of(body)
    out = tmp_path / "run"
    args = ["mission", "run", str(mission), "--scenario", str(DEFAULT), "--steps", "8"]
    args += ["--quiet", "--out", str(out), "--animate", str(tmp_path / "run.html")]
    assert main(args) == 1
    assert "RuntimeError: late" in capsys.readouterr().err
    assert not (tmp_path / "run.html").exists()
    assert not out.exists() or list(out.iterdir()) == []
    sys.modules["hostile_plugin"].FAIL = False
    assert main(args) == 0, capsys.readouterr().err
    assert {p.name for p in out.iterdir()} >= {"summary.json", "trace.csv"}


def test_an_experiment_names_the_plugin_and_exits_1(team_of, capsys, write, tmp_path):
    mission, _ = team_of(
        returns("np.full((b, n, 2), np.nan) if p.step == 2 else np.zeros((b, n, 2))")
    )
    scenario = write(
        "scenarios/s.yaml",
        DEFAULT.read_text()
        .replace("../missions/mark.yaml", str(mission))
        .replace("../missions/", str(ROOT / "missions") + "/"),
    )
    experiment = write(
        "experiments/e.yaml",
        f"""
        experiment: e
        scenario: {scenario}
        trials: 2
        steps: 5
        seed: 7
        factors:
          - name: g
            levels:
              - {{label: "a", set: {{assemblages.A.behaviors.Wander.gain: 0.1}}}}
        """,
    )
    args = ["experiment", "run", str(experiment), "--out", str(tmp_path / "results")]
    assert main([*args, "--workers", "1", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert f"behaviour Hostile ({DIST}, hostile_plugin:Hostile)" in err and "at step 2" in err
    assert "Traceback" not in err


# --- text from plugin code, in the messages --------------------------------------------------
@pytest.mark.parametrize("name", REFUSED_NAMES)
def test_what_a_plugin_raises_is_quoted_printable(team_of, name):
    """An exception's message is quoted as text: control characters, bidirectional controls
    and lone surrogates written as repr writes them, never raw (a no file may hold them, but
    plugin code may raise them)."""
    import sys

    body = """
    NAMES = []

    class Hostile(Behavior):
        name = "Hostile"

        def __call__(self, p):
            raise LookupError(NAMES[0])
    """
    _, scenario = team_of(body)
    for text in [name, *HOSTILE_NAMES]:
        sys.modules["hostile_plugin"].NAMES[:] = [text]
        message = failure_of(scenario, trials=1)
        names_the_behaviour(message)
        assert printable(message) == message, message
        assert (f"LookupError: {printable(text)}" if text else "LookupError")[:300] in message
