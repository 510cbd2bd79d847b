"""Plugins: entry-point discovery, clear failures, the CLI, the example plugin and the tutorial."""

from __future__ import annotations

import importlib.metadata as md
import json
import re
import subprocess
import sys
import textwrap
import tomllib
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from pushpull import DISTRIBUTION
from pushpull.behaviors import BUILTIN_BEHAVIORS
from pushpull.behaviors.base import has_kernel
from pushpull.cli.main import main
from pushpull.errors import SpecError
from pushpull.runtime.engine import Runtime
from pushpull.runtime.reference import REFERENCE_ENV
from pushpull.spec.compile import compile_team
from pushpull.spec.models import load_mission, load_scenario
from pushpull.spec.registry import InvalidPlugin, NameClash, Registry, default_registry
from pushpull.targets.simulate import scenario_with_mission, simulate
from pushpull.targets.simulator import Simulator
from pushpull.testing import check_behavior, check_trigger
from pushpull.triggers import BUILTIN_TRIGGERS

ROOT = Path(__file__).resolve().parent.parent
HERDING = ROOT / "behaviors" / "pushpull-herding"

GOOD = """
    import numpy as np
    from pydantic import BaseModel, ConfigDict, Field

    from pushpull.behaviors import Behavior


    class SpinParams(BaseModel):
        model_config = ConfigDict(extra="forbid")
        rate: float = Field(default=1.0, description="how hard to turn")


    class {cls}(Behavior):
        \"\"\"Turn about the arena's centre.\"\"\"

        name = "{name}"
        Params = SpinParams

        def __call__(self, p):
            rel = p.pos[:, self.agents] - np.array([120.0, 30.0])
            return self.params.rate * np.stack([-rel[..., 1], rel[..., 0]], axis=-1) / 100.0
"""


@pytest.fixture
def fake_dist(tmp_path, monkeypatch):
    """fake_dist(name, version, {group: {ep_name: value}}, {module: source}) -> installs it.

    Writes `NAME-VERSION.dist-info/{METADATA,entry_points.txt}` and the modules into a folder
    put on sys.path, which is how an installed distribution looks to importlib.metadata.
    """
    site = tmp_path / "site"
    site.mkdir()
    monkeypatch.syspath_prepend(str(site))
    made: list[str] = []

    def make(name: str, version: str, eps: dict[str, dict[str, str]], modules=None) -> None:
        info = site / f"{name.replace('-', '_')}-{version}.dist-info"
        info.mkdir()
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
        text = "".join(
            f"[{group}]\n" + "".join(f"{k} = {v}\n" for k, v in entries.items()) + "\n"
            for group, entries in eps.items()
        )
        (info / "entry_points.txt").write_text(text)
        for mod, src in (modules or {}).items():
            (site / f"{mod}.py").write_text(textwrap.dedent(src))
            made.append(mod)

    yield make
    for mod in made:
        sys.modules.pop(mod, None)


@pytest.fixture
def fresh_default():
    """Let default_registry() see the fake distributions of this test, and forget them after."""
    default_registry.cache_clear()
    yield
    default_registry.cache_clear()


def _loaded() -> Registry:
    reg = Registry()
    reg.load_entry_points()
    return reg


def _assemblage(write, behavior: str, params: str = "{}"):
    write(
        "assemblages/a.yaml",
        f"assemblage: A\nbehaviors:\n  - behavior: {behavior}\n    params: {params}\n",
    )
    return write(
        "missions/mark.yaml",
        """
        role: mark
        initial: S
        states:
          S: {assemblage: A, final: true}
        """,
    )


# --- discovery ---------------------------------------------------------------------------------
def test_builtins_are_declared_as_entry_points_of_pushpull():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["entry-points"]
    declared = {
        "behavior": project["pushpull.behaviors"],
        "trigger": project["pushpull.triggers"],
    }
    for kind, classes in (("behavior", BUILTIN_BEHAVIORS), ("trigger", BUILTIN_TRIGGERS)):
        assert declared[kind] == {c.name: f"{c.__module__}:{c.__qualname__}" for c in classes}
    reg = default_registry()
    version = md.version(DISTRIBUTION)
    installed = {
        e.name for e in md.entry_points(group="pushpull.behaviors") if e.dist.name == DISTRIBUTION
    }
    assert installed == {c.name for c in BUILTIN_BEHAVIORS}, (
        "reinstall pushpull: pip uninstall pushpull; pip install -e ."
    )
    for cls in [*BUILTIN_BEHAVIORS, *BUILTIN_TRIGGERS]:
        kind = "behavior" if cls in BUILTIN_BEHAVIORS else "trigger"
        e = reg.get(kind, cls.name)
        assert (e.obj, e.provider, e.version) == (cls, DISTRIBUTION, version)


def test_nothing_is_registered_by_importing():
    code = (
        "import pushpull.cli.main, pushpull.spec.models, pushpull.spec.compile, pushpull.targets.simulate, pushpull.testing, "
        "pushpull.cli.plugins, pushpull_herding\n"
        "from pushpull.spec.registry import Registry, default_registry\n"
        "assert default_registry.cache_info().currsize == 0\n"
        "r = Registry()\n"
        "assert not r.behaviors and not r.triggers\n"
        "r.load_entry_points()\n"
        "assert 'Cohesion' in r.behaviors and 'Repel' in r.behaviors\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def test_a_plugin_is_registered_with_its_distribution_and_version(fake_dist, write):
    fake_dist(
        "pushpull-spin",
        "1.2.3",
        {"pushpull.behaviors": {"Spin": "spin_plugin:Spin"}},
        {"spin_plugin": GOOD.format(cls="Spin", name="Spin")},
    )
    reg = _loaded()
    e = reg.get("behavior", "Spin")
    assert (e.provider, e.version, e.source) == ("pushpull-spin", "1.2.3", "spin_plugin:Spin")
    assert reg.problems == []
    check_behavior(e.obj)
    mission = load_mission(_assemblage(write, "Spin", "{rate: 2.0}"), reg)
    assert mission.assemblages["A"].terms[0].params.rate == 2.0


# --- failures ----------------------------------------------------------------------------------
def test_a_plugin_that_fails_to_import_is_reported_and_the_rest_still_work(
    fake_dist, write, fresh_default, capsys
):
    fake_dist(
        "broken-plugin",
        "0.3",
        {"pushpull.behaviors": {"Broken": "broken_plugin:Broken"}},
        {"broken_plugin": "import not_a_real_module_xyz\n"},
    )
    reg = _loaded()
    (problem,) = reg.problems
    text = str(problem)
    for part in ("Broken", "broken_plugin:Broken", "broken-plugin 0.3", "ModuleNotFoundError"):
        assert part in text
    assert "not_a_real_module_xyz" in text
    assert "Repel" in reg.behaviors and "urged" in reg.triggers
    load_mission(_assemblage(write, "Repel", "{sphere: 2.0}"), reg)
    with pytest.raises(SpecError) as exc:
        load_mission(_assemblage(write, "Broken"), reg)
    p = exc.value.problems[0]  # then: the mission's state names an assemblage that failed
    assert p.file.endswith("a.yaml") and (p.line, p.col) == (3, 15)
    assert "'Broken' is unavailable" in p.message and "not_a_real_module_xyz" in p.message
    # The CLI: the list still shows the others, names the failure on stderr, exits 1.
    assert main(["behaviors", "list"]) == 1
    out, err = capsys.readouterr()
    assert re.search(r"^Repel\s+behavior\s+pushpull-robotics\s", out, flags=re.M)
    assert "broken-plugin 0.3" in err and "failed to import" in err
    assert main(["behaviors", "show", "Broken"]) == 2
    assert "not_a_real_module_xyz" in capsys.readouterr().err
    # Commands that do not use it still work, and say what failed.
    assert main(["mission", "validate", str(ROOT / "missions/mark.yaml")]) == 0
    err = capsys.readouterr().err
    assert err.startswith("pushpull: warning: behavior plugin 'Broken'") and "broken-plugin" in err


@pytest.mark.parametrize(
    ("source", "cause"),
    [
        ("def Thing(params, world, agents):\n    return None\n", "not a class"),
        ("class Thing:\n    name = 'Thing'\n", "not a subclass of pushpull.behaviors.Behavior"),
        (
            "from pydantic import BaseModel\nfrom pushpull.behaviors import Behavior\n"
            "class P(BaseModel):\n    x: float = 1.0\n"
            "class Thing(Behavior):\n    name = 'Thing'\n    Params = P\n"
            "    def __call__(self, p):\n        return 0\n",
            "extra='forbid'",
        ),
        (
            "from pushpull.behaviors import Behavior\nclass Thing(Behavior):\n    name = 'Thing'\n",
            "must define __call__",
        ),
        (
            "from pushpull.behaviors import Behavior\n"
            "class Thing(Behavior):\n    name = 'Other'\n"
            "    def __call__(self, p):\n        return 0\n",
            "the entry point is named 'Thing' but the class's name is 'Other'",
        ),
    ],
)
def test_something_that_is_not_a_valid_behavior_is_reported(fake_dist, source, cause):
    fake_dist(
        "odd-plugin",
        "2.0",
        {"pushpull.behaviors": {"Thing": "odd_plugin:Thing"}},
        {"odd_plugin": source},
    )
    reg = _loaded()
    (problem,) = reg.problems
    assert "odd-plugin 2.0" in str(problem) and cause in str(problem)
    assert "Thing" not in reg.behaviors and "Repel" in reg.behaviors


def test_a_trigger_plugin_may_not_take_a_combinator_name(fake_dist):
    src = (
        "from pushpull.triggers import Trigger\n"
        "class Any(Trigger):\n    name = 'any_of'\n"
        "    def __call__(self, p):\n        return p.state[:, self.agents] > 0\n"
    )
    fake_dist(
        "any-plugin",
        "1.0",
        {"pushpull.triggers": {"any_of": "any_plugin:Any"}},
        {"any_plugin": src},
    )
    (problem,) = _loaded().problems
    assert "reserved for combining triggers" in str(problem)


def test_two_distributions_providing_one_name_is_an_error_naming_both(fake_dist, write):
    for dist in ("alpha-herd", "beta-herd"):
        mod = dist.replace("-", "_")
        fake_dist(
            dist,
            "1.0" if dist.startswith("a") else "2.0",
            {"pushpull.behaviors": {"Flock": f"{mod}:Flock"}},
            {mod: GOOD.format(cls="Flock", name="Flock")},
        )
    reg = _loaded()
    assert "Flock" not in reg.behaviors
    assert len(reg.problems) == 2
    with pytest.raises(KeyError) as exc:
        reg.get("behavior", "Flock")
    message = exc.value.args[0]
    assert "alpha-herd 1.0 (alpha_herd:Flock)" in message
    assert "beta-herd 2.0 (beta_herd:Flock)" in message
    assert "or name the others in PUSHPULL_DISABLE_PLUGINS" in message
    with pytest.raises(SpecError) as spec_exc:
        load_mission(_assemblage(write, "Flock"), reg)
    p = spec_exc.value.problems[0]
    assert (
        p.file.endswith("a.yaml")
        and p.line == 3
        and "alpha-herd" in p.message
        and "beta-herd" in p.message
    )
    assert "Repel" in reg.behaviors  # the others are untouched


def test_disabling_one_of_two_clashing_distributions_registers_the_other(
    fake_dist, monkeypatch, write, capsys
):
    for dist in ("alpha-herd", "beta-herd"):
        mod = dist.replace("-", "_")
        fake_dist(
            dist,
            "1.0",
            {"pushpull.behaviors": {"Flock": f"{mod}:Flock"}},
            {mod: GOOD.format(cls="Flock", name="Flock")},
        )
    # A disabled distribution is never imported: this one would fail if it were.
    fake_dist(
        "broken-herd",
        "0.1",
        {"pushpull.behaviors": {"Stampede": "broken_herd:Stampede"}},
        {"broken_herd": "raise RuntimeError('imported although disabled')"},
    )
    reg = Registry()
    reg.load_entry_points(disable=["Beta_Herd", "broken-herd"])  # names compare as pip's do
    assert reg.problems == []
    assert reg.behaviors["Flock"].provider == "alpha-herd"
    assert sorted(reg.disabled) == [
        ("behavior", "Flock", "beta-herd"),
        ("behavior", "Stampede", "broken-herd"),
    ]
    with pytest.raises(KeyError, match="broken-herd is disabled by PUSHPULL_DISABLE_PLUGINS"):
        reg.get("behavior", "Stampede")
    with pytest.raises(SpecError) as exc:
        load_mission(_assemblage(write, "Stampede"), reg)
    assert "disabled by PUSHPULL_DISABLE_PLUGINS" in exc.value.problems[0].message
    # The environment variable does the same for every command; pushpull cannot be disabled.
    monkeypatch.setenv("PUSHPULL_DISABLE_PLUGINS", "alpha-herd, broken-herd,pushpull")
    reg = _loaded()
    assert reg.problems == [] and reg.behaviors["Flock"].provider == "beta-herd"
    assert "Repel" in reg.behaviors
    default_registry.cache_clear()
    try:
        assert main(["behaviors", "list"]) == 0
    finally:
        default_registry.cache_clear()
    err = capsys.readouterr().err
    assert "behavior 'Flock' from alpha-herd is not loaded (PUSHPULL_DISABLE_PLUGINS)" in err


def test_a_plugin_reusing_a_builtin_name_clashes_with_pushpull(fake_dist):
    fake_dist(
        "copycat",
        "0.1",
        {"pushpull.behaviors": {"Repel": "copycat:Repel"}},
        {"copycat": GOOD.format(cls="Repel", name="Repel")},
    )
    reg = _loaded()
    assert "Repel" not in reg.behaviors
    message = str(reg.problems[0])
    assert "copycat 0.1" in message and f"{DISTRIBUTION} " in message


def test_register_checks_the_contract_and_names_both_providers():
    reg = Registry()
    reg.register("behavior", BUILTIN_BEHAVIORS[0], "pushpull", "0.1.0")
    with pytest.raises(NameClash, match=r"pushpull 0\.1\.0 .* other 9"):
        reg.register("behavior", BUILTIN_BEHAVIORS[0], "other", "9")
    with pytest.raises(InvalidPlugin, match="not a class"):
        reg.register("behavior", object())


def test_a_missing_provider_is_reported_at_its_line_with_a_suggestion(write):
    with pytest.raises(SpecError) as exc:
        load_mission(_assemblage(write, "Cohesoin"))
    p = exc.value.problems[0]
    assert (p.line, p.col) == (3, 15)
    assert "unknown behavior 'Cohesoin' (did you mean 'Cohesion'?)" in p.message
    assert "check that the package is installed" in p.message
    _assemblage(write, "Repel", "{sphere: 2.0}")
    path = write(
        "missions/t.yaml",
        """
        role: mark
        initial: S
        states:
          S: {assemblage: A}
          T: {assemblage: A, final: true}
        transitions:
          - from: S
            to: T
            when: {grup_split: {}}
        """,
    )
    with pytest.raises(SpecError) as exc:
        load_mission(path)
    (p,) = exc.value.problems
    assert (p.line, p.col) == (9, 12)
    assert "did you mean 'group_split'?" in p.message and "installed" in p.message


# --- the CLI -----------------------------------------------------------------------------------
def test_behaviors_list_names_provider_and_version(capsys):
    assert main(["behaviors", "list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["NAME", "KIND", "PROVIDER", "VERSION"]
    rows = {ln.split()[0]: ln.split()[1:] for ln in lines[1:]}
    assert rows["Repel"] == ["behavior", DISTRIBUTION, md.version(DISTRIBUTION)]
    assert rows["Cohesion"] == ["behavior", "pushpull-herding", md.version("pushpull-herding")]
    assert rows["group_split"][:2] == ["trigger", "pushpull-herding"]
    assert main(["behaviors", "list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["problems"] == []
    by_name = {e["name"]: e for e in data["entries"]}
    assert by_name["Drive"]["source"] == "pushpull_herding.shepherd:Drive"
    assert by_name["urged"]["kind"] == "trigger"


def test_behaviors_show_gives_parameters_docs_and_formula(capsys):
    assert main(["behaviors", "show", "Repel"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"Repel (behavior) from {DISTRIBUTION} {md.version(DISTRIBUTION)}")
    assert "formula: sum over seen robots j with d < R of (R - d) / R, away from j" in out
    assert re.search(r"sphere\s+float\s+required\s+> 0\s+R: radius of the repulsion sphere", out)
    assert re.search(r"roles\s+list\[str\] \| None\s+None\s+roles of the robots", out)
    assert main(["behaviors", "show", "Cohesion"]) == 0
    out = capsys.readouterr().out
    assert "pushpull-herding" in out and "selfish-herd" in out
    assert re.search(r"neighbors\s+int \| None\s+None\s+>= 1", out)
    assert main(["behaviors", "show", "after", "--kind", "trigger"]) == 0
    assert re.search(r"steps\s+int\s+required\s+>= 0", capsys.readouterr().out)
    assert main(["behaviors", "show", "Cohesoin"]) == 2
    assert "did you mean 'Cohesion'?" in capsys.readouterr().err


# --- the example plugin, end to end ------------------------------------------------------------
def test_the_example_plugin_is_installed_and_conforms():
    try:
        dist = md.distribution("pushpull-herding")
    except md.PackageNotFoundError:
        pytest.fail(
            "the example plugin is not installed: pip install -e behaviors/pushpull-herding"
        )
    declared = tomllib.loads((HERDING / "pyproject.toml").read_text())["project"]["entry-points"]
    reg = default_registry()
    for group, kind in (("pushpull.behaviors", "behavior"), ("pushpull.triggers", "trigger")):
        for name, value in declared[group].items():
            e = reg.get(kind, name)
            assert (e.provider, e.version, e.source) == ("pushpull-herding", dist.version, value)


def test_the_example_plugin_herds_twelve_marks_in_a_mission(capsys):
    scenario = HERDING / "scenarios" / "herding.yaml"
    pusher = HERDING / "missions" / "pusher.yaml"
    assert main(["scenario", "validate", str(scenario)]) == 0
    assert main(["mission", "run", str(pusher), "--scenario", str(scenario), "--json"]) == 0
    out, err = capsys.readouterr()
    summary = json.loads(out.splitlines()[-1])
    assert err == ""
    assert summary["team"] == {"mark": 12, "shill": 1, "pusher": 1}
    assert summary["marks_in_goal"] == 12 and summary["all_in_goal_step"] is not None
    assert summary["time_in_state"]["pusher"]["PushToGoal"] > 1000


def test_the_herding_scenario_is_the_default_world_with_another_team(root):
    """The example scenario and the comparison script share pushpull's calibrated world."""
    herding = load_scenario(HERDING / "scenarios" / "herding.yaml").spec
    default = load_scenario(root / "scenarios" / "default.yaml").spec
    same = ("arena", "regions", "obstacles", "motion", "steps", "stop_when", "measure")
    for field in same:
        assert getattr(herding, field) == getattr(default, field), (
            f"{field} differs: update behaviors/pushpull-herding/scenarios/herding.yaml to match "
            "scenarios/default.yaml, and rerun scripts/compare.py for docs/plugins.md"
        )
    for role in ("mark", "shill", "pusher"):
        h, d = herding.team[role], default.team[role]
        assert (h.placement, h.attributes) == (d.placement, d.attributes), role
    assert herding.team["mark"].count == 12


def _split_scenario(write, mission: str) -> Path:
    """Twelve marks in two groups 30 m apart, no shill, and the shepherd of `mission`."""
    points = [[30.0, 40.0 + 0.5 * i] for i in range(6)] + [[30.0, 10.0 + 0.5 * i] for i in range(6)]
    return write(
        "scenarios/split.yaml",
        f"""
        name: split
        arena: {{width: 240.0, height: 60.0}}
        regions:
          start: {{center: [20.0, 40.0], radius: 10.0}}
          goal: {{center: [220.0, 40.0], radius: 10.0}}
        team:
          mark:
            mission: {HERDING / "missions/mark.yaml"}
            count: 12
            placement: {{at: {points}}}
            attributes: {{threshold: 1}}
          shill:
            mission: {ROOT / "missions/shill.yaml"}
            count: 0
            placement: {{uniform_in: start}}
          pusher:
            mission: {HERDING / "missions" / mission}
            count: 1
            placement: {{at: [[4.0, 25.0]]}}
        steps: 200
        """,
    )


@pytest.mark.parametrize("mission", ["pusher.yaml", "pusher_rear.yaml"])
def test_the_shepherd_collects_a_split_group_first(write, mission):
    """Marks placed in two groups: once its pause is over, the shepherd collects at once."""
    scenario = load_scenario(_split_scenario(write, mission))
    team, result = simulate(scenario, seed=0, trials=2, record=True)
    pusher = next(r for r in team.roles if r.name == "pusher")
    states = result.trace_state[:, :, pusher.agents.start]  # [T+1, B] global state ids
    collect = pusher.first_state + pusher.state_names.index("Collect")
    pause = pusher.first_state + pusher.state_names.index("Pause")
    first = np.argmax(states != pause, axis=0)  # [B]: the step it left its pause
    # One transition per step: to PushToGoal, then straight on to Collect.
    assert (states[first + 1, [0, 1]] == collect).all()
    # The group's two halves are 30 m apart, far beyond f(12) = 2 * 12^(2/3) = 10.5 m.
    assert (states == collect).sum(axis=0).min() > 50


def test_cohesive_marks_stay_closer_than_the_papers(root):
    """The Cohesion term is live in the mission: the following group is tighter with it."""
    radius = {}
    for variant, mission in (
        ("paper", root / "missions/mark.yaml"),
        ("cohesive", HERDING / "missions/mark.yaml"),
    ):
        scenario = scenario_with_mission(mission, HERDING / "scenarios" / "herding.yaml")
        _, result = simulate(scenario, seed=3, trials=2, steps=600, record=True)
        marks = result.trace_pos[200:, :, :12]  # [T, B, 12, 2], while following
        centre = marks.mean(axis=2, keepdims=True)
        radius[variant] = float(np.linalg.norm(marks - centre, axis=-1).max(axis=2).mean())
    assert radius["cohesive"] < 0.8 * radius["paper"], radius


# --- the example plugin's scalar kernels -------------------------------------------------------
HERDING_CLASSES = [
    ("behavior", "Cohesion"),
    ("behavior", "Drive"),
    ("behavior", "Collect"),
    ("trigger", "group_split"),
]

#: Parameters each herding class is checked with beside its `examples`: every option, and the
#: branches its kernel takes (nobody counted, a region that empties the group, k >= the seen).
KERNEL_PARAMS = {
    "Cohesion": [
        {},
        {"sphere": 5.0, "neighbors": 2},
        {"neighbors": 1, "roles": ["mark", "pusher"]},
        {"neighbors": 12},
        {"roles": ["pusher"]},
    ],
    "Drive": [
        {"stragglers": "behind", "ignore_in": "start"},
        {"distance": 0.0, "halt_within": 3.0, "view": 40.0, "goal": "start"},
        {"role": "shill", "spacing": 3.5},
    ],
    "Collect": [
        {},
        {"ignore_in": "start", "halt_within": 3.0},
        {"distance": 0.0, "view": 15.0, "stragglers": "behind", "goal": "start"},
    ],
    "group_split": [
        {},
        {"ignore_in": "start", "spacing": 0.5},
        {"role": "shill", "stragglers": "behind", "view": 15.0},
    ],
}


def _herding_class(kind: str, name: str) -> type:
    return default_registry().get(kind, name).obj


@pytest.mark.parametrize("role", ["mark", "pusher"])
@pytest.mark.parametrize(("kind", "name"), HERDING_CLASSES, ids=[n for _, n in HERDING_CLASSES])
def test_the_example_plugins_kernels_give_their_call_s_numbers(kind, name, role):
    """check_behavior / check_trigger compare each kernel with its __call__ byte for byte, over
    the standard world's random scenes and a crowd of 80 marks."""
    cls = _herding_class(kind, name)
    assert has_kernel(cls)
    params = [*cls.examples, *KERNEL_PARAMS[name]]
    report = (check_behavior if kind == "behavior" else check_trigger)(cls, params, role=role)
    assert sum(c.startswith("kernel equal") for c in report.checks) == len(params)


@pytest.mark.parametrize(("kind", "name"), HERDING_CLASSES, ids=[n for _, n in HERDING_CLASSES])
def test_the_example_plugins_kernels_give_their_call_s_numbers_in_the_herding_world(kind, name):
    """The same in the herding scenario's world (no obstacle, 12 marks), as its missions use them."""
    team = compile_team(load_scenario(HERDING / "scenarios" / "herding.yaml"))
    cls = _herding_class(kind, name)
    params = [*cls.examples, *KERNEL_PARAMS[name]]
    check = check_behavior if kind == "behavior" else check_trigger
    role = "mark" if name == "Cohesion" else "pusher"
    report = check(cls, params, role=role, world=team.world, states=team.states)
    assert sum(c.startswith("kernel equal") for c in report.checks) == len(params)


def test_the_centroids_are_summed_in_the_robots_order():
    """weighted_sum, the plugin's centroid, adds one term at a time in column order: what the
    kernels repeat in Python (numpy's sum would add pairwise over this many columns)."""
    from pushpull_herding.group import weighted_sum

    rng = np.random.default_rng(3)
    w = rng.uniform(0.0, 1.0, (3, 4, 100)) * (rng.random((3, 4, 100)) < 0.7)
    pos = rng.uniform(-250.0, 250.0, (3, 110, 2))[:, 5:105]  # a view, as p.pos[:, cols] is
    want = np.zeros((3, 4, 2))
    for b, i, k in np.ndindex(3, 4, 2):
        acc = 0.0
        for j in range(100):
            acc += float(w[b, i, j]) * float(pos[b, j, k])
        want[b, i, k] = acc
    assert weighted_sum(w, pos).tobytes() == want.tobytes()
    assert weighted_sum(w[:, :, :0], pos[:, :0]).tobytes() == np.zeros((3, 4, 2)).tobytes()


#: What a run records: compared byte for byte between the two paths.
RUN_FIELDS = (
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


def _both_paths(scenario, monkeypatch) -> dict:
    """One trial of `scenario` on the default path and with PUSHPULL_REFERENCE=1: for each,
    the runtime's path, the result (every robot's vectors recorded) and how often each herding
    class's __call__ ran."""
    calls: Counter = Counter()
    for kind, name in HERDING_CLASSES:
        cls = _herding_class(kind, name)

        def counted(self, p, _call=cls.__call__, _name=name):
            calls[_name] += 1
            return _call(self, p)

        monkeypatch.setattr(cls, "__call__", counted)
    out = {}
    for path, env in (("default", "0"), ("reference", "1")):
        monkeypatch.setenv(REFERENCE_ENV, env)
        calls.clear()
        team = compile_team(scenario)
        seed, trials = scenario.spec.seed, [0]
        rt = Runtime(team, Simulator(scenario.spec, team.world, seed, trials), seed, trials)
        vectors = list(range(team.world.n_agents))
        result = rt.run(scenario.spec.steps, record=True, vectors=vectors)
        out[path] = (rt.path, result, dict(calls))
    return out


def _assert_same(runs: dict) -> None:
    (_, fast, _), (_, ref, _) = runs["default"], runs["reference"]
    for f in RUN_FIELDS:
        a, b = getattr(ref, f), getattr(fast, f)
        assert a.dtype == b.dtype and a.shape == b.shape, f
        assert a.tobytes() == b.tobytes(), f"{f} differs"


def test_the_herding_scenario_runs_on_the_scalar_path_with_the_numpy_paths_numbers(monkeypatch):
    """One trial of scenarios/herding.yaml takes the small-team path, computes the plugin's
    classes by their kernels (their __call__ never runs), and records what the numpy path
    records, byte for byte, to the end of the run."""
    scenario = load_scenario(HERDING / "scenarios" / "herding.yaml")
    runs = _both_paths(scenario, monkeypatch)
    assert [runs[k][0] for k in ("default", "reference")] == ["scalar", "numpy"]
    assert runs["default"][2] == {}
    assert {"Cohesion", "Drive", "group_split"} <= runs["reference"][2].keys()
    _assert_same(runs)
    _, result, _ = runs["default"]
    assert result.steps_run[0] < scenario.spec.steps and result.in_region[0] == 12


@pytest.mark.parametrize("mission", ["pusher.yaml", "pusher_rear.yaml"])
def test_the_collecting_shepherd_runs_on_the_scalar_path_with_the_numpy_paths_numbers(
    write, monkeypatch, mission
):
    """The same where the shepherd collects (in the herding scenario's trial the group never
    splits): Collect's kernel in a run."""
    scenario = load_scenario(_split_scenario(write, mission))
    runs = _both_paths(scenario, monkeypatch)
    assert [runs[k][0] for k in ("default", "reference")] == ["scalar", "numpy"]
    assert runs["default"][2] == {}
    assert runs["reference"][2]["Collect"] > 50
    _assert_same(runs)


# --- the tutorial in docs/plugins.md is run as written ----------------------------------------
def _tutorial_files() -> dict[str, str]:
    text = (ROOT / "docs" / "plugins.md").read_text()
    files = {}
    for body in re.findall(r"```(?:python|toml|yaml)\n(.*?)```", text, flags=re.S):
        first = body.partition("\n")[0]
        m = re.fullmatch(r"# (pushpull-walls/\S+)", first.strip())
        if m:
            files[m.group(1)] = body
    return files


def test_the_tutorial_builds_a_working_plugin(tmp_path, monkeypatch, fresh_default, capsys):
    files = _tutorial_files()
    assert {
        "pushpull-walls/pyproject.toml",
        "pushpull-walls/src/pushpull_walls/__init__.py",
        "pushpull-walls/src/pushpull_walls/triggers.py",
        "pushpull-walls/tests/test_conformance.py",
        "pushpull-walls/tests/test_near_wall.py",
        "pushpull-walls/missions/mark.yaml",
        "pushpull-walls/missions/shill.yaml",
    } <= set(files)
    for rel, body in files.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(body)
    (tmp_path / "pushpull").symlink_to(ROOT)  # the page's folder holds a pushpull checkout
    project = tomllib.loads(files["pushpull-walls/pyproject.toml"])["project"]
    # What `pip install -e pushpull-walls` leaves behind: the sources and a dist-info.
    src = tmp_path / "pushpull-walls" / "src"
    info = src / f"pushpull_walls-{project['version']}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        f"Metadata-Version: 2.1\nName: {project['name']}\nVersion: {project['version']}\n"
    )
    eps = project["entry-points"]
    (info / "entry_points.txt").write_text(
        "".join(f"[{g}]\n" + "".join(f"{k} = {v}\n" for k, v in e.items()) for g, e in eps.items())
    )
    monkeypatch.syspath_prepend(str(src))
    try:
        assert main(["behaviors", "list"]) == 0
        assert re.search(
            r"^AvoidWalls\s+behavior\s+pushpull-walls\s+0\.1\.0$", capsys.readouterr().out, re.M
        )
        assert main(["behaviors", "show", "near_wall"]) == 0
        assert "formula: min over walls" in capsys.readouterr().out
        # The tutorial's own tests.
        for rel in ("tests/test_conformance.py", "tests/test_near_wall.py"):
            ns: dict = {}
            exec(compile(files[f"pushpull-walls/{rel}"], rel, "exec"), ns)
            for name, fn in ns.items():
                if name.startswith("test_"):
                    fn()
        # The trigger's mission: checked against the paper's world, drawn with its ranges.
        shill = tmp_path / "pushpull-walls" / "missions" / "shill.yaml"
        scenario = str(ROOT / "scenarios/default.yaml")
        assert main(["mission", "validate", "--scenario", scenario, str(shill)]) == 0
        svg = tmp_path / "shill.svg"
        assert main(["mission", "diagram", str(shill), "-o", str(svg)]) == 0
        assert "wall within 3 m" in svg.read_text() and "wall within 6 m" in svg.read_text()
        assert main(["mission", "run", str(shill), "--scenario", scenario, "--json"]) == 0
        capsys.readouterr()
        # The mission, validated and run in the paper's default world as the page says.
        mission = tmp_path / "pushpull-walls" / "missions" / "mark.yaml"
        assert main(["mission", "validate", str(mission)]) == 0
        args = ["mission", "run", str(mission), "--scenario", str(ROOT / "scenarios/default.yaml")]
        assert main([*args, "--json"]) == 0
        summary = json.loads(capsys.readouterr().out.splitlines()[-1])
        assert summary["marks_in_goal"] == 4
    finally:
        sys.modules.pop("pushpull_walls", None)


def test_without_installed_metadata_the_builtins_are_registered_from_the_package():
    reg = Registry()
    assert reg.load_entry_points(md.EntryPoints(())) == len(BUILTIN_BEHAVIORS) + len(
        BUILTIN_TRIGGERS
    )
    assert reg.problems == []
    e = reg.get("behavior", "Repel")
    assert (e.provider, e.source) == (DISTRIBUTION, "pushpull.behaviors.social:Repel")


def test_an_entry_point_clashing_with_a_registered_class_unregisters_both(fake_dist):
    fake_dist(
        "late-spin",
        "1.0",
        {"pushpull.behaviors": {"Spin": "late_spin:Spin"}},
        {"late_spin": GOOD.format(cls="Spin", name="Spin")},
    )
    from late_spin import Spin

    reg = Registry()
    reg.register("behavior", Spin, "my-notebook", "0")
    reg.load_entry_points()
    assert "Spin" not in reg.behaviors
    assert "my-notebook 0" in str(reg.problems[0]) and "late-spin 1.0" in str(reg.problems[0])
