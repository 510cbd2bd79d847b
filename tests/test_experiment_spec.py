"""Experiment files: the grid, settings and their located errors, seeds, and the loader hook."""

from __future__ import annotations

import pytest

from pushpull.cli.main import main
from pushpull.errors import SpecError
from pushpull.experiment.grid import condition_seed
from pushpull.experiment.spec import check_experiment, load_experiment
from pushpull.spec.models import load_scenario


def _experiment(write, root, body: str, name: str = "exp.yaml"):
    text = f"experiment: t\nscenario: {root / 'scenarios/default.yaml'}\ntrials: 2\n" + body
    return write(name, text)


def _problems(path) -> list[str]:
    with pytest.raises(SpecError) as info:
        check_experiment(load_experiment(path))
    return [str(p) for p in info.value.problems]


def test_the_grid_is_every_combination_in_order(write, root):
    f = _experiment(
        write,
        root,
        """
        factors:
          - name: a
            levels: [{label: x}, {label: y}]
          - name: b
            levels: [{label: 1}, {label: 2}, {label: 3}]
        """.replace("\n        ", "\n"),
    )
    exp = load_experiment(f)
    assert [c.labels for c in exp.conditions] == [
        {"a": a, "b": b} for a in ("x", "y") for b in ("1", "2", "3")
    ]
    assert [c.index for c in exp.conditions] == list(range(6))
    assert exp.conditions[4].key == "a=y;b=2"


def test_no_factors_is_one_condition(write, root):
    exp = load_experiment(_experiment(write, root, ""))
    assert len(exp.conditions) == 1 and exp.conditions[0].labels == {}


def test_the_paper_design_is_declared_exactly(root):
    exp = load_experiment(root / "experiments/paper.yaml")
    assert exp.spec.trials == 20 and exp.spec.steps == 2000
    assert exp.scenario_file == (root / "scenarios/default.yaml").resolve()
    assert len(exp.conditions) == 36
    checked = check_experiment(exp)
    seen = set()
    for cond, (scenario, _) in zip(exp.conditions, checked, strict=True):
        spec = scenario.spec
        team = {r: rs.count for r, rs in spec.team.items()}
        obstacles = [(tuple(o.center), o.radius) for o in spec.obstacles]
        seen.add((team["mark"], tuple(obstacles), team["pusher"], team["shill"]))
        assert str(team["mark"]) == cond.labels["marks"]
        assert (
            obstacles
            == {
                "none": [],
                "small": [((140.0, 40.0), 3.0)],
                "large": [((140.0, 40.0), 10.0)],
            }[cond.labels["obstacle"]]
        )
        p, s = {"1P2S": (1, 2), "1P1S": (1, 1), "1S": (0, 1), "2S": (0, 2), "3S": (0, 3)}.get(
            cond.labels["team"], (1, 0)
        )
        assert (team["pusher"], team["shill"]) == (p, s)
        # Half the marks threshold 1, half 2, whatever their number.
        assert spec.team["mark"].attributes["threshold"].blocks == [1.0, 2.0]
        assert scenario.stop_when is not None  # a trial stops once every mark is in
    assert len(seen) == 36


def test_settings_reach_scenario_mission_and_assemblage(write, root):
    f = _experiment(
        write,
        root,
        """
        set:
          motion.speed: 0.25
          missions.pusher.transitions.0.when.after.steps: 80
          assemblages.FollowShill.behaviors.Wander.gain: 0.5
          assemblages.FollowShill.behaviors.Repel(pusher).params.sphere: 12.0
          assemblages.FollowShill.behaviors.2.gain: 2.0
        """.replace("\n        ", "\n"),
    )
    exp = load_experiment(f)
    scenario, _ = exp.load(exp.conditions[0])
    assert scenario.spec.motion.speed == 0.25
    pusher = scenario.missions["pusher"]
    assert pusher.triggers[0].params.steps == 80
    follow = scenario.missions["mark"].assemblages["FollowShill"]
    by_label = {t.use.label or t.use.behavior: t for t in follow.terms}
    assert by_label["Wander"].use.gain == 0.5
    assert by_label["Repel(pusher)"].params.sphere == 12.0
    assert follow.terms[2].use.gain == 2.0
    # The files themselves are untouched: the base scenario loads as before.
    plain = load_scenario(root / "scenarios/default.yaml")
    base = plain.missions["mark"].assemblages["FollowShill"]
    assert [t.use.gain for t in base.terms] != [t.use.gain for t in follow.terms]


def test_an_optional_trigger_parameter_absent_from_the_file_can_be_set(write, root):
    f = _experiment(write, root, "set:\n  missions.mark.transitions.0.when.urged.range: 12.5\n")
    exp = load_experiment(f)
    scenario, _ = exp.load(exp.conditions[0])
    assert scenario.missions["mark"].triggers[0].params.range == 12.5
    # A misspelt trigger parameter is named as such, with the fix.
    f = _experiment(write, root, "set:\n  missions.mark.transitions.0.when.urged.rang: 3\n")
    (problem,) = _problems(f)
    assert "no field 'rang' in transitions.0.when.urged (did you mean 'range'?)" in problem


def test_factor_settings_override_common_ones(write, root):
    f = _experiment(
        write,
        root,
        """
        set: {team.mark.count: 6}
        factors:
          - name: marks
            levels: [{label: 4, set: {team.mark.count: 4}}, {label: 6}]
        """.replace("\n        ", "\n"),
    )
    exp = load_experiment(f)
    counts = [exp.load(c)[0].spec.team["mark"].count for c in exp.conditions]
    assert counts == [4, 6]


@pytest.mark.parametrize(
    ("setting", "expected"),
    [
        ("motion.sped: 0.3", "no field 'sped' in motion (did you mean 'speed'?)"),
        ("team.marks.count: 3", "no 'marks' in team (did you mean 'mark'?)"),
        (
            "assemblages.FolowShill.behaviors.Wander.gain: 2",
            "no assemblage 'FolowShill' is loaded by the scenario (did you mean 'FollowShill'?)",
        ),
        (
            "assemblages.FollowShill.behaviors.Repel.gain: 2",
            "2 items of behaviors are 'Repel'; name one by index or label: Repel(pusher), "
            "Repel(robots)",
        ),
        (
            "assemblages.FollowShill.behaviors.Wandr.gain: 2",
            "no item 'Wandr' in behaviors (did you mean 'Wander'?)",
        ),
        (
            "assemblages.FollowShill.behaviors.Wander.params.persistance: 2",
            "no field 'persistance' in behaviors.4.params (did you mean 'persistence'?)",
        ),
        (
            "missions.pushr.initial: Pause",
            "no role 'pushr' is loaded by the scenario (did you mean 'pusher'?)",
        ),
        ("obstacles.0.radius: 3", "obstacles has 0 items"),
        ("team.mark.count.x: 3", "team.mark.count is a single value (4)"),
        ("team..count: 3", "is not a dotted path"),
    ],
)
def test_a_path_that_names_nothing_is_located_at_the_experiment(write, root, setting, expected):
    f = _experiment(write, root, f"set:\n  {setting}\n")
    problems = _problems(f)
    assert len(problems) == 1, problems
    assert problems[0].startswith(f"{f}:5:3: error: ")
    assert expected in problems[0]


def test_a_bad_value_is_located_at_the_experiment(write, root):
    f = _experiment(
        write,
        root,
        "factors:\n  - name: o\n    levels:\n"
        "      - {label: a, set: {obstacles: [{center: [1, 2], radius: -3}]}}\n"
        "      - {label: b, set: {team.shill.count: many}}\n"
        "      - {label: c, set: {assemblages.FollowShill.behaviors.Wander.gain: x}}\n",
    )
    problems = _problems(f)
    assert any(
        p.startswith(f"{f}:7:") and "radius" in p and "greater than 0" in p for p in problems
    )
    assert any(p.startswith(f"{f}:8:") and "valid integer" in p for p in problems)
    assert any(p.startswith(f"{f}:9:") and "valid number" in p for p in problems)


def test_shape_errors_of_the_file(write, root):
    f = write(
        "e.yaml",
        """
        experiment: t
        scenario: nowhere.yaml
        trails: 3
        factors:
          - name: trial
            levels: [{label: a}, {label: a}]
          - name: b
            levels: [{label: x, set: {team.mark.count: 4}}]
          - name: c
            levels: [{label: y, set: {team.mark: {count: 4}}}]
        """,
    )
    with pytest.raises(SpecError) as info:
        load_experiment(f)
    text = str(info.value)
    assert "unknown field 'trails' (did you mean 'trials'?)" in text
    assert "missing required field 'trials'" in text
    f.write_text(f.read_text().replace("trails", "trials"))
    with pytest.raises(SpecError) as info:
        load_experiment(f)
    text = str(info.value)
    assert f"{f}:2:11: error: no scenario file 'nowhere.yaml'" in text
    assert "'trial' is a column of the results" in text
    assert "label 'a' is given twice (first at line 6)" in text
    assert "factor 'b' also sets 'team.mark.count' (line 8)" in text


def test_a_count_column_factor_must_be_labelled_with_the_count(write, root):
    f = _experiment(
        write,
        root,
        "factors:\n  - name: marks\n    levels:\n      - {label: few, set: {team.mark.count: 4}}\n",
    )
    (problem,) = _problems(f)
    assert problem.startswith(f"{f}:7:17: error: the column 'marks' holds the number of marks")


def test_validate_command_exit_codes(write, root, capsys):
    good = _experiment(write, root, "")
    bad = _experiment(write, root, "set: {motion.sped: 1}\n", name="bad.yaml")
    assert main(["experiment", "validate", str(good)]) == 0
    assert "ok (1 conditions x 2 trials = 2 trials)" in capsys.readouterr().out
    assert main(["experiment", "validate", str(good), str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:4:7: error: 'motion.sped': no field 'sped'" in err
    assert "Traceback" not in err


def test_condition_seeds_depend_on_the_seed_and_the_condition_only(write, root):
    small = _experiment(
        write, root, "factors:\n  - name: a\n    levels: [{label: x}, {label: y}]\n"
    )
    big = _experiment(
        write,
        root,
        "factors:\n  - name: a\n    levels: [{label: w}, {label: x}, {label: y}]\n",
        name="big.yaml",
    )
    s, b = load_experiment(small), load_experiment(big)
    seeds_s = {c.key: s.seed_of(c) for c in s.conditions}
    seeds_b = {c.key: b.seed_of(c) for c in b.conditions}
    assert seeds_s == {k: seeds_b[k] for k in seeds_s}  # adding a level changes no other seed
    assert len(set(seeds_b.values())) == 3
    two = "  - name: {0}\n    levels: [{{label: p}}, {{label: q}}]\n"
    ab = _experiment(write, root, "factors:\n" + two.format("a") + two.format("b"), "ab.yaml")
    ba = _experiment(write, root, "factors:\n" + two.format("b") + two.format("a"), "ba.yaml")
    ab, ba = load_experiment(ab), load_experiment(ba)
    seeds = {frozenset(c.labels.items()): ab.seed_of(c) for c in ab.conditions}
    assert seeds == {frozenset(c.labels.items()): ba.seed_of(c) for c in ba.conditions}
    assert condition_seed(0, "a=x") != condition_seed(1, "a=x")
    assert condition_seed(7, "a=x") == condition_seed(7, "a=x")


def test_load_scenario_hook_sees_every_file_and_may_replace_data(root):
    seen = []

    def hook(doc, kind, problems):
        seen.append((kind, doc.file))
        if kind == "scenario":
            doc.data["team"]["mark"]["count"] = 7
        return doc

    sc = load_scenario(root / "scenarios/default.yaml", overrides=hook)
    assert sc.spec.team["mark"].count == 7
    kinds = [k for k, _ in seen]
    assert kinds[0] == "scenario" and kinds.count("mission") == 3
    assert kinds.count("assemblage") >= 3 * 5
    assert load_scenario(root / "scenarios/default.yaml").spec.team["mark"].count == 4


def test_a_file_read_again_is_the_same_data_and_not_shared(write):
    from pushpull.spec.yamlio import load_file

    f = write("a.yaml", "a: {b: [1, 2]}\n")
    one, two = load_file(f), load_file(f)
    assert one.data == two.data == {"a": {"b": [1, 2]}}
    one.data["a"]["b"].append(3)  # settings change loaded data; other loads must not see it
    assert load_file(f).data == {"a": {"b": [1, 2]}}
    assert two.where(("a", "b", 1)) == (1, 12)
    f.write_text("a: {b: [5]}\n")  # a changed file is parsed again
    assert load_file(f).data == {"a": {"b": [5]}}


# Appendix II values the scan leaves ambiguous ([?] in MODEL.md): the only printed values that
# the paper experiment may open for calibration.
_AMBIGUOUS = {
    "assemblages.FollowShill.behaviors.AvoidObstacle.gain",
    "assemblages.FollowShill.behaviors.Repel(pusher).gain",
    "assemblages.GoToGoal.behaviors.AvoidObstacle.params.sphere",
    "assemblages.GoToGoal.behaviors.AvoidObstacle.params.margin",
}
# Behaviour parameters Appendix II prints (every gain is printed, or 1 by "all gains not listed").
_PRINTED_PARAMS = {"sphere", "margin", "radius", "distance", "view", "goal", "anchors"}


def test_the_paper_opens_no_printed_value_and_starts_at_the_shipped_one(root, tmp_path):
    """Calibration opens only what Appendix II leaves open, and `start` is what ships."""
    from pushpull.experiment.calibrate import candidate_yaml

    exp = load_experiment(root / "experiments/paper.yaml")
    cal = exp.spec.calibration
    assert not set(cal.train_seeds) & set(cal.test_seeds)
    for prm in cal.parameters:
        for path in prm.paths:
            parts = path.split(".")
            if parts[0] != "assemblages" or path in _AMBIGUOUS:
                continue
            printed = parts[4] == "gain" or (parts[4] == "params" and parts[5] in _PRINTED_PARAMS)
            assert not printed, f"{prm.name} opens {path}, which Appendix II prints"
    starts = {p.name: p.start for p in cal.parameters}
    assert None not in starts.values()
    f = tmp_path / "start.yaml"
    f.write_text(candidate_yaml(exp, starts, tmp_path, None), "utf-8")
    at_start = load_experiment(f)
    for cond in (exp.conditions[i] for i in (6, 12)):  # 4 marks, small and large, 1P2S
        shipped, _ = exp.load(cond)
        started, _ = at_start.load(at_start.conditions[cond.index])
        assert started.spec == shipped.spec
        for role, mission in shipped.missions.items():
            for name, asm in mission.assemblages.items():
                terms = started.missions[role].assemblages[name].terms
                assert [(t.use.behavior, t.use.gain, t.params) for t in terms] == [
                    (t.use.behavior, t.use.gain, t.params) for t in asm.terms
                ], (role, name)
