"""The small-team path (pushpull/smallteam.py) gives the numpy path's numbers, bit for bit, on
every shipped mission, scenario and option, and steps aside wherever it does not apply."""

from __future__ import annotations

import hashlib
import json
import textwrap

import numpy as np
import pytest

from pushpull import smallteam
from pushpull.behaviors import Repel
from pushpull.cli import main
from pushpull.compile import compile_team
from pushpull.experiment.spec import load_experiment
from pushpull.runtime import Runtime
from pushpull.sim import Simulator
from pushpull.spec import load_scenario

FIELDS = (
    "trace_pos",
    "trace_state",
    "trace_fired",
    "trace_terms",
    "trace_total",
    "occupancy",
    "steps_run",
    "all_in_step",
    "in_region",
)

SCENARIOS = [
    "scenarios/default.yaml",
    "scenarios/robotarium.yaml",
    "scenarios/gallery/sentry.yaml",
    "scenarios/gallery/relay.yaml",
    "scenarios/gallery/stuck.yaml",
    "scenarios/gallery/patrol.yaml",
    "behaviors/pushpull-herding/scenarios/herding.yaml",
]

# Options the paper's missions do not use by default, on the default world and on one with an
# obstacle in the marks' way: the fixed noise hold and the swirl schema. (Asynchronous updates
# take the numpy path: test_the_numpy_path_runs_where_the_small_one_does_not_apply.)
OPTIONS = """
experiment: options
scenario: {root}/scenarios/default.yaml
trials: 1
steps: 300
seed: 5
factors:
  - name: hold
    levels:
      - {{label: geometric, set: {{assemblages.FollowShill.behaviors.Wander.params.hold: geometric}}}}
      - {{label: fixed, set: {{assemblages.FollowShill.behaviors.Wander.params.hold: fixed}}}}
  - name: avoid
    levels:
      - {{label: radial, set: {{assemblages.FollowShill.behaviors.AvoidObstacle.behavior: AvoidObstacle}}}}
      - {{label: swirl, set: {{assemblages.FollowShill.behaviors.AvoidObstacle.behavior: SwirlObstacle}}}}
  - name: obstacle
    levels:
      - {{label: none, set: {{obstacles: []}}}}
      - {{label: near, set: {{obstacles: [{{center: [36.0, 40.0], radius: 4.0}}], team.mark.count: 6}}}}
"""


def _run(scenario, small: bool, steps: int = 260, trials=(0,), record=True):
    team = compile_team(scenario)
    sim = Simulator(scenario.spec, team.world, 5, list(trials))
    rt = Runtime(team, sim, 5, list(trials), small=small)
    vectors = list(range(team.world.n_agents)) if record else None
    return rt, rt.run(steps, record=record, vectors=vectors)


def _same(scenario, steps: int = 260, expect_small: bool | None = None) -> None:
    rt, fast = _run(scenario, True, steps)
    if expect_small is not None:
        assert (rt._small is not None) == expect_small
    _, ref = _run(scenario, False, steps)
    for f in FIELDS:
        a, b = getattr(ref, f), getattr(fast, f)
        assert a.dtype == b.dtype and a.shape == b.shape, f
        assert a.tobytes() == b.tobytes(), f"{scenario.spec.name}: {f} differs"


@pytest.mark.parametrize("path", SCENARIOS)
def test_shipped_scenarios_give_the_same_numbers(root, path):
    scenario = load_scenario(root / path)
    n = sum(rs.count for rs in scenario.spec.team.values())
    _same(scenario, expect_small=n <= smallteam.MAX_AGENTS)
    if n > smallteam.MAX_AGENTS:  # and with as few of its marks as the path takes
        scenario.spec.team["mark"].count -= n - smallteam.MAX_AGENTS
        _same(scenario, expect_small=True)


def _conditions(exp_file):
    exp = load_experiment(exp_file)
    return [(exp, c) for c in exp.conditions]


def test_paper_experiment_conditions_give_the_same_numbers(root):
    conditions = _conditions(root / "experiments" / "paper.yaml")
    for exp, cond in conditions:
        _same(exp.load(cond)[0], steps=150, expect_small=True)
    assert len(conditions) == 36


def test_options_give_the_same_numbers(root, tmp_path):
    path = tmp_path / "options.yaml"
    path.write_text(textwrap.dedent(OPTIONS.format(root=root)))
    for exp, cond in _conditions(path):
        scenario, _ = exp.load(cond)
        _same(scenario, steps=200, expect_small=True)


def test_the_wander_sweep_gives_the_same_numbers(root):
    for exp, cond in _conditions(root / "experiments" / "sweep_wander.yaml"):
        _same(exp.load(cond)[0], steps=200, expect_small=True)


def test_a_trial_that_stops_early_gives_the_same_numbers(root):
    scenario = load_scenario(root / "scenarios" / "default.yaml")
    _, ref = _run(scenario, False, steps=2000, record=False)
    assert ref.steps_run[0] < 2000  # every mark reached the goal
    _same(scenario, steps=2000)


@pytest.mark.parametrize(
    "why", ["batch", "asynchronous", "kdtree", "too many", "environment", "asked"]
)
def test_the_numpy_path_runs_where_the_small_one_does_not_apply(root, monkeypatch, why):
    scenario = load_scenario(root / "scenarios" / "default.yaml")
    trials, kw = [0], {}
    if why == "batch":
        trials = [0, 1]
    elif why == "asynchronous":
        scenario.spec.motion.updates = "asynchronous"
    elif why == "kdtree":
        kw["neighbors"] = "kdtree"
    elif why == "too many":
        scenario.spec.team["mark"].count = smallteam.MAX_AGENTS
    elif why == "environment":
        monkeypatch.setenv(smallteam.REFERENCE_ENV, "1")
    else:
        kw["small"] = False
    team = compile_team(scenario)
    sim = Simulator(scenario.spec, team.world, 1, trials)
    assert Runtime(team, sim, 1, trials, **kw)._small is None
    monkeypatch.delenv(smallteam.REFERENCE_ENV, raising=False)
    if why in ("environment", "asked"):  # ... and runs otherwise
        assert Runtime(team, sim, 1, trials)._small is not None


def test_kernels_match_their_behaviours():
    """A kernel repeats its class's code; when that code changes the kernel is switched off
    (the numbers stay right, through the numpy code) until it is checked again."""
    stale = [
        cls.__name__
        for cls, want in smallteam.FINGERPRINTS.items()
        if smallteam.fingerprint(cls) != want
    ]
    assert not stale, (
        f"the code of {', '.join(stale)} changed: check that its kernel in "
        "pushpull/smallteam.py still repeats it, then set its FINGERPRINTS entry to "
        "smallteam.fingerprint(cls)"
    )
    assert set(smallteam.FINGERPRINTS) == {*smallteam.BEHAVIORS, *smallteam.TRIGGERS}


def test_a_changed_behaviour_is_computed_by_its_own_code(root, monkeypatch):
    monkeypatch.setitem(smallteam.FINGERPRINTS, Repel, "changed")
    scenario = load_scenario(root / "scenarios" / "default.yaml")
    rt, fast = _run(scenario, True)
    assert smallteam._repel not in rt._small._behavior.values()
    _, ref = _run(scenario, False)
    assert fast.trace_pos.tobytes() == ref.trace_pos.tobytes()


class _Stronger(Repel):
    """A plugin's subclass of a behaviour with a kernel, with code of its own."""

    name = "StrongerRepel"

    def __call__(self, p):
        return 2.0 * super().__call__(p)


def _team_with(scenario, swap):
    team = compile_team(scenario)
    for role in team.roles:
        for asm in role.assemblages:
            asm.behaviors = [swap(b) for b in asm.behaviors]
    return team


def test_a_subclass_is_computed_by_its_own_code(root):
    scenario = load_scenario(root / "scenarios" / "default.yaml")

    def stronger(b):
        return _Stronger(b.params, b.world, b.agents) if type(b) is Repel else b

    results = []
    for small in (True, False):
        team = _team_with(scenario, stronger)
        rt = Runtime(team, Simulator(scenario.spec, team.world, 5, [0]), 5, [0], small=small)
        results.append(rt.run(200, record=True))
        if small:
            mine = [b for b in _behaviors(rt) if type(b) is _Stronger]
            assert mine and not any(id(b) in rt._small._behavior for b in mine)
    assert results[0].trace_pos.tobytes() == results[1].trace_pos.tobytes()


def _behaviors(rt):
    return [b for terms in rt._terms for active, _ in terms for _, b in active]


def test_plugin_behaviours_go_through_their_own_code(root):
    scenario = load_scenario(root / "behaviors/pushpull-herding/scenarios/herding.yaml")
    scenario.spec.team["mark"].count = 4
    rt, _ = _run(scenario, True, steps=5)
    plugins = [b for b in _behaviors(rt) if not type(b).__module__.startswith("pushpull.")]
    assert plugins and not any(id(b) in rt._small._behavior for b in plugins)


def _digest(folder) -> dict:
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.iterdir())
        if p.suffix in (".csv", ".mcap", ".npz")
    }


def test_mission_run_files_are_the_same_on_both_paths(root, tmp_path, monkeypatch):
    """What `mission run` writes (the trace, the vectors, the MCAP recording) and prints."""
    mark = str(root / "missions" / "mark.yaml")
    digests, summaries = [], []
    for env in ("1", "0"):
        monkeypatch.setenv(smallteam.REFERENCE_ENV, env)
        out = tmp_path / f"run{env}"
        args = ["mission", "run", mark, "--steps", "200", "--out", str(out)]
        assert main([*args, "--record", str(tmp_path / f"run{env}.mcap"), "--json"]) == 0
        (tmp_path / f"run{env}.mcap").rename(out / "run.mcap")
        summary = json.loads((out / "summary.json").read_text())
        summaries.append({k: v for k, v in summary.items() if "file" not in k})
        digests.append(_digest(out))
    assert digests[0] and digests[0] == digests[1]
    assert summaries[0] == summaries[1]


def test_a_non_finite_behaviour_is_named(root, monkeypatch):
    from pushpull.runtime import BehaviorFailure

    scenario = load_scenario(root / "scenarios" / "default.yaml")

    class Broken(Repel):
        def __call__(self, p):
            return np.full((p.pos.shape[0], self.n, 2), np.nan)

    def broken(b):
        return Broken(b.params, b.world, b.agents) if type(b) is Repel else b

    team = _team_with(scenario, broken)
    rt = Runtime(team, Simulator(scenario.spec, team.world, 5, [0]), 5, [0])
    assert rt._small is not None
    with pytest.raises(BehaviorFailure, match="behaviour Repel"):
        rt.run(3)


def test_a_kernel_whose_code_cannot_be_read_is_off(root, monkeypatch):
    """Without the source files (a frozen install) nothing can be checked: every behaviour is
    computed by its own code, with the same numbers."""
    smallteam.fingerprint.cache_clear()
    monkeypatch.setattr(smallteam.linecache, "getlines", lambda *a, **k: [])
    try:
        assert all(smallteam.fingerprint(c) != w for c, w in smallteam.FINGERPRINTS.items())
        scenario = load_scenario(root / "scenarios" / "default.yaml")
        rt, fast = _run(scenario, True, steps=120)
        assert rt._small._behavior == {}
    finally:
        smallteam.fingerprint.cache_clear()
    _, ref = _run(scenario, False, steps=120)
    assert fast.trace_pos.tobytes() == ref.trace_pos.tobytes()
