"""The small-team path (pushpull/runtime/smallteam.py) gives the numpy path's numbers, bit for bit, on
every shipped mission, scenario and option, and steps aside wherever it does not apply."""

from __future__ import annotations

import hashlib
import json
import textwrap
from dataclasses import dataclass

import numpy as np
import pytest

from pushpull.behaviors import BUILTIN_BEHAVIORS, Repel
from pushpull.behaviors.base import Behavior, has_kernel
from pushpull.cli.main import main
from pushpull.experiment.spec import load_experiment
from pushpull.parameters import param
from pushpull.runtime import smallteam
from pushpull.runtime.engine import Runtime
from pushpull.runtime.reference import REFERENCE_ENV
from pushpull.spec.compile import compile_team
from pushpull.spec.models import load_scenario
from pushpull.targets.simulator import Simulator
from pushpull.testing import ConformanceError, check_behavior, check_trigger
from pushpull.triggers import BUILTIN_TRIGGERS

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
        assert (rt.path == "scalar") == expect_small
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
        monkeypatch.setenv(REFERENCE_ENV, "1")
    else:
        kw["small"] = False
    team = compile_team(scenario)
    sim = Simulator(scenario.spec, team.world, 1, trials)
    assert Runtime(team, sim, 1, trials, **kw).path == "numpy"
    monkeypatch.delenv(REFERENCE_ENV, raising=False)
    if why in ("environment", "asked"):  # ... and runs otherwise
        assert Runtime(team, sim, 1, trials).path == "scalar"


def test_every_builtin_with_a_kernel_passes_the_conformance_check():
    """The kernels are proven equal to their classes' __call__ by the conformance checker
    (byte for byte over random scenes), not by anything that reads source text."""
    kernels = [c for c in (*BUILTIN_BEHAVIORS, *BUILTIN_TRIGGERS) if has_kernel(c)]
    assert {c.__name__ for c in kernels} >= {
        "Repel",
        "FollowShill",
        "Pursue",
        "StayNear",
        "GoToGoal",
        "AvoidObstacle",
        "Wander",
        "Urged",
        "RoleState",
        "RoleAbsent",
        "After",
        "InRegion",
        "AllInRegion",
    }
    for cls in kernels:
        report = (check_behavior if cls in BUILTIN_BEHAVIORS else check_trigger)(cls)
        assert any(c.startswith("kernel equal") for c in report.checks), cls.__name__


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
        assert rt.path == ("scalar" if small else "numpy")
    # The inherited kernel would give Repel's numbers, not twice them.
    assert not has_kernel(_Stronger)
    assert results[0].trace_pos.tobytes() == results[1].trace_pos.tobytes()


@dataclass(frozen=True, kw_only=True)
class _WallsParams:
    sphere: float = param(gt=0, description="distance from a wall within which it repels (m)")


class _Walls(Behavior[_WallsParams]):
    """docs/plugins.md's AvoidWalls with its kernel: a plugin's class like any other."""

    name = "AvoidWalls"
    Params = _WallsParams

    def __call__(self, p):
        xmin, ymin, xmax, ymax = self.world.bounds
        r = self.params.sphere
        pos = p.pos[:, self.agents]

        def push(d):
            return np.clip((r - d) / r, 0.0, None)

        x = push(pos[..., 0] - xmin) - push(xmax - pos[..., 0])
        y = push(pos[..., 1] - ymin) - push(ymax - pos[..., 1])
        return np.stack([x, y], axis=-1)

    def kernel(self, s):
        xmin, ymin, xmax, ymax = self.world.bounds
        r = self.params.sphere
        out = []
        for i in range(self.agents.start, self.agents.stop):
            x = max((r - (s.x[i] - xmin)) / r, 0.0) - max((r - (xmax - s.x[i])) / r, 0.0)
            y = max((r - (s.y[i] - ymin)) / r, 0.0) - max((r - (ymax - s.y[i])) / r, 0.0)
            out.append((x, y))
        return out


def test_a_plugin_class_with_a_kernel_is_checked_and_taken_with_the_same_numbers(root):
    report = check_behavior(_Walls, {"sphere": 30.0})
    assert any(c.startswith("kernel equal") for c in report.checks)
    scenario = load_scenario(root / "scenarios" / "default.yaml")

    def walls(b):
        return _Walls(_WallsParams(sphere=30.0), b.world, b.agents) if type(b) is Repel else b

    results = []
    for small in (True, False):
        team = _team_with(scenario, walls)
        rt = Runtime(team, Simulator(scenario.spec, team.world, 5, [0]), 5, [0], small=small)
        assert rt.path == ("scalar" if small else "numpy")
        results.append(rt.run(200, record=True, vectors=[0]))
    assert results[0].trace_terms.tobytes() == results[1].trace_terms.tobytes()
    assert results[0].trace_pos.tobytes() == results[1].trace_pos.tobytes()


def test_a_kernel_that_differs_from_its_call_fails_the_check():
    class Off(_Walls):
        def kernel(self, s):
            return [(x + 1e-12, y) for x, y in super().kernel(s)]

    with pytest.raises(ConformanceError, match="the kernel differs at agent"):
        check_behavior(Off, {"sphere": 30.0})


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
        monkeypatch.setenv(REFERENCE_ENV, env)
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
    from pushpull.runtime.engine import BehaviorFailure

    scenario = load_scenario(root / "scenarios" / "default.yaml")

    class Broken(Repel):
        def __call__(self, p):
            return np.full((p.pos.shape[0], self.n, 2), np.nan)

    def broken(b):
        return Broken(b.params, b.world, b.agents) if type(b) is Repel else b

    team = _team_with(scenario, broken)
    rt = Runtime(team, Simulator(scenario.spec, team.world, 5, [0]), 5, [0])
    assert rt.path == "scalar"
    with pytest.raises(BehaviorFailure, match="behaviour Repel"):
        rt.run(3)
