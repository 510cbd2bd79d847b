"""Broken files give located errors (FILE:LINE:COL), exit 2, and never a traceback."""

from __future__ import annotations

import random
import shutil

import pytest

from pushpull.cli.main import main

GOOD_MARK = """\
role: mark
initial: AnchoredWander
states:
  AnchoredWander:
    assemblage: AnchoredWander
  FollowShill:
    assemblage: FollowShill
    urges: true
    final: true
transitions:
  - from: AnchoredWander
    to: FollowShill
    when: {urged: {threshold_from: threshold}}
"""


@pytest.fixture
def project(tmp_path, root, monkeypatch):
    """A copy of the paper's files in a temporary folder, which is the working directory."""
    for sub in ("assemblages", "missions", "scenarios"):
        shutil.copytree(root / sub, tmp_path / sub)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def validate(capsys, *files, kind="mission"):
    code = main([kind, "validate", "-q", *map(str, files)])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err.strip().splitlines()


def test_the_paper_missions_are_valid(project, capsys):
    code, lines = validate(capsys, *sorted(project.glob("missions/*.yaml")))
    assert (code, lines) == (0, [])


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        (
            "initial: AnchoredWander",
            "initial: AnchoredWandr",
            "2:10: error: initial state 'AnchoredWandr' is not a state (did you mean 'AnchoredWander'?)",
        ),
        (
            "    assemblage: FollowShill",
            "    assemblage: FolowShill",
            "7:17: error: unknown assemblage 'FolowShill' (did you mean 'FollowShill'?)",
        ),
        (
            "    to: FollowShill",
            "    to: FollowShil",
            "12:9: error: unknown state 'FollowShil' (did you mean 'FollowShill'?)",
        ),
        (
            "{urged: {threshold_from: threshold}}",
            "{urgd: {threshold_from: threshold}}",
            "13:12: error: unknown trigger 'urgd' (did you mean 'urged'?)",
        ),
        (
            "{urged: {threshold_from: threshold}}",
            "{urged: {threshold: -1}}",
            "13:31: error: threshold: Input should be greater than or equal to 0 (got -1)",
        ),
        (
            "{urged: {threshold_from: threshold}}",
            "{urged: {threshold: 1, treshold_from: x}}",
            "13:34: error: unknown field 'treshold_from' (did you mean 'threshold_from'?)",
        ),
        (
            "    urges: true",
            "    urges: on",
            "8:12: error: states.FollowShill.urges: expected true or false",
        ),
        (
            "    urges: true",
            "    urgs: true",
            "8:5: error: unknown field 'urgs' (did you mean 'urges'?)",
        ),
        ("role: mark\n", "", "1:1: error: missing required field 'role'"),
        (
            "    final: true\n",
            "",
            "6:3: error: state 'FollowShill' has no way out (a trap state): add a transition from it, or mark it 'final: true'",
        ),
        (
            "transitions:",
            "  Orphan: {assemblage: FollowShill, final: true}\ntransitions:",
            "10:3: error: state 'Orphan' is unreachable from the initial state 'AnchoredWander'",
        ),
        (
            "  FollowShill:\n",
            "  AnchoredWander:\n",
            "6:3: error: duplicate key 'AnchoredWander' (first given at line 4)",
        ),
        ("states:", "states: [1, 2]\nx:", "3:9: error: states: Input should be a valid dictionary"),
    ],
)
def test_a_broken_mission_is_reported_at_its_line(project, capsys, old, new, expected):
    f = project / "missions/broken.yaml"
    assert old in GOOD_MARK
    f.write_text(GOOD_MARK.replace(old, new, 1))
    code, lines = validate(capsys, f)
    assert code == 2
    assert any(line.startswith(f"missions/broken.yaml:{expected}") for line in lines), lines


def test_problems_in_an_assemblage_are_reported_in_its_own_file(project, capsys):
    (project / "assemblages/bad.yaml").write_text(
        "assemblage: Bad\nbehaviors:\n  - behavior: Repell\n  - behavior: Repel\n"
        "    params: {sphere: -2}\n"
    )
    code, lines = validate(capsys, project / "missions/mark.yaml")
    assert code == 2
    assert lines[0].startswith(
        "assemblages/bad.yaml:3:15: error: unknown behavior 'Repell' (did you mean 'Repel'?)"
    )
    assert (
        lines[1]
        == "assemblages/bad.yaml:5:22: error: sphere: Input should be greater than 0 (got -2)"
    )


def test_an_assemblage_defined_twice_is_an_error(project, capsys):
    shutil.copy(project / "assemblages/hold.yaml", project / "assemblages/hold2.yaml")
    code, lines = validate(capsys, project / "missions/pusher.yaml")
    assert code == 2
    assert lines == [
        "assemblages/hold2.yaml:2:13: error: assemblage 'Hold' is already defined in "
        "assemblages/hold.yaml:2"
    ]


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"", "1:1: error: the file is empty"),
        (b"# only a comment\n", "1:1: error: the file is empty"),
        (b"- a\n- b\n", "1:1: error: a mission file must be a YAML mapping, not a list"),
        (b"just words", "1:1: error: a mission file must be a YAML mapping, not a str"),
        (b"role: [1\n", "error: invalid YAML"),
        (b"a: 1\n\tb: 2\n", "error: invalid YAML"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "error: the file is not UTF-8 text"),
        (b"role: mark\x00\n", "1:1: error: the file holds NUL bytes"),
        (b"a: \x07\n", "1:4: error: not a readable YAML text"),
        (b'!!python/object/apply:os.system ["echo hacked"]\n', "1:1: error: the tag"),
        (b"role: !!python/name:os.system x\n", "1:7: error: the tag"),
        (b"a: &a [*a]\n", "error: the document nests too deeply"),
        (b"[[[[[[[[[[" * 20 + b"]]]]]]]]]]" * 20, "error: the document nests too deeply"),
    ],
)
def test_unreadable_files_give_one_located_error(project, capsys, content, message):
    f = project / "missions/junk.yaml"
    f.write_bytes(content)
    code, lines = validate(capsys, f)
    assert code == 2
    assert len(lines) == 1 and lines[0].startswith("missions/junk.yaml:")
    assert message in lines[0], lines


def test_a_python_tag_is_never_executed(project, capsys, tmp_path):
    marker = tmp_path / "executed"
    f = project / "missions/evil.yaml"
    f.write_text(f'!!python/object/apply:os.system ["touch {marker}"]\n')
    assert validate(capsys, f)[0] == 2
    assert not marker.exists()


def test_missing_files_and_folders(project, capsys):
    code, lines = validate(capsys, project / "missions/nope.yaml", project / "missions")
    assert code == 2
    assert lines == [
        "missions/nope.yaml:0:0: error: no such file",
        "missions:0:0: error: is a folder, not a regular file; give a mission file",
    ]


def test_random_bytes_never_raise(project, capsys):
    rng = random.Random(0)
    f = project / "missions/fuzz.yaml"
    alphabet = list(b"abc:{}[]-,&*!|>'\"#%@`\n\t  0.9e") + list(range(256))
    for _ in range(300):
        f.write_bytes(bytes(rng.choice(alphabet) for _ in range(rng.randint(0, 60))))
        code, _ = validate(capsys, f)
        assert code == 2


def test_scenario_reference_errors_point_at_their_files(project, capsys):
    sc = project / "scenarios/default.yaml"
    sc.write_text(
        sc.read_text()
        .replace(
            "placement: {uniform_in: start}\n    attributes",
            "placement: {uniform_in: strat}\n    attributes",
        )
        .replace("threshold: {blocks: [1, 2]}", "thresholds: {blocks: [1, 2]}")
    )
    fs = project / "assemblages/follow_shill.yaml"
    fs.write_text(fs.read_text().replace("roles: [pusher]", "roles: [pushers]"))
    code, lines = validate(capsys, sc, kind="scenario")
    assert code == 2
    assert "scenarios/default.yaml:13:29: error: no region 'strat' (did you mean 'start'?)" in lines
    assert not any("pushers" in line for line in lines)  # binding happens once names resolve
    sc.write_text(sc.read_text().replace("strat", "start"))
    code, lines = validate(capsys, sc, kind="scenario")
    assert code == 2
    assert any(
        line.startswith("assemblages/follow_shill.yaml:11:35") and "no role 'pushers'" in line
        for line in lines
    ), lines
    assert any(
        line.startswith("missions/mark.yaml:15:") and "no agent attribute 'threshold'" in line
        for line in lines
    ), lines


def test_run_reports_errors_without_a_traceback(project, capsys):
    (project / "missions/mark.yaml").write_text("role: mark\ninitial: X\nstates: {}\n")
    assert main(["mission", "run", "missions/mark.yaml"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.startswith("missions/mark.yaml:3:9: error:")


def test_run_with_a_mission_whose_role_is_not_in_the_team(project, capsys):
    (project / "missions/dog.yaml").write_text(GOOD_MARK.replace("role: mark", "role: dog"))
    assert main(["mission", "run", "missions/dog.yaml"]) == 2
    err = capsys.readouterr().err
    assert "missions/dog.yaml:1:7: error: role 'dog' is not in the team" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seed", "-1"], "argument --seed: must be a whole number of at least 0"),
        (["--steps", "0"], "argument --steps: must be a whole number of at least 1"),
        (["--out", "/proc/no/such/dir"], "pushpull: error: cannot create --out /proc/no/such/dir"),
    ],
)
def test_bad_run_options_are_refused_before_the_run(project, capsys, args, message):
    try:
        code = main(["mission", "run", "missions/mark.yaml", *args])
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and "Traceback" not in err


def test_validate_against_a_scenario_checks_what_the_mission_names(project, capsys):
    """A region the scenario lacks passes a mission check alone, but not with --scenario."""
    (project / "missions/sentry.yaml").write_text(
        GOOD_MARK.replace("{urged: {threshold_from: threshold}}", "{in_region: {region: goall}}")
    )
    assert validate(capsys, project / "missions/sentry.yaml") == (0, [])
    code = main(
        [
            "mission",
            "validate",
            "-q",
            "--scenario",
            "scenarios/default.yaml",
            "missions/sentry.yaml",
            "missions/shill.yaml",
        ]
    )
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert lines == [
        "missions/sentry.yaml:13:32: error: the scenario has no region 'goall' "
        "(did you mean 'goal'?)"
    ]


def test_no_default_scenario_is_a_located_error_naming_each_path_once(project, capsys):
    shutil.rmtree(project / "scenarios")
    assert main(["mission", "run", "missions/mark.yaml"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("missions/mark.yaml:2:7: error: no scenario to fly this mission in")
    assert err.count("scenarios/default.yaml") == 1, err
    assert "--scenario FILE" in err and "Traceback" not in err


def test_no_stop_runs_the_full_step_limit(project, capsys):
    import json

    (project / "scenarios/default.yaml").write_text(
        (project / "scenarios/default.yaml")
        .read_text()
        .replace(
            "stop_when: {all_in_region: {role: mark, region: goal}}",
            "stop_when: {after: {steps: 0}}",
        )
    )
    args = ["mission", "run", "missions/mark.yaml", "--steps", "30", "--json", "--quiet"]
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["steps"] == 0
    assert main([*args, "--no-stop"]) == 0
    assert json.loads(capsys.readouterr().out)["steps"] == 30
