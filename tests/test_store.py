"""The results folder kept as a database would keep it: a lock, every row checked, no overwrite."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from pushpull.cli.main import main
from pushpull.experiment.runner import make_plan
from pushpull.experiment.spec import load_experiment
from pushpull.experiment.store import REJECTED, TrialStore

ROOT = Path(__file__).resolve().parent.parent


def tiny(tmp_path: Path, label: str = "4") -> Path:
    """2 conditions x 3 trials of 30 steps over a copy of the project's files."""
    for folder in ("missions", "assemblages", "scenarios"):
        shutil.copytree(ROOT / folder, tmp_path / folder, dirs_exist_ok=True)
    f = tmp_path / "tiny.yaml"
    f.write_text(
        f"""experiment: tiny
scenario: scenarios/default.yaml
trials: 3
steps: 30
seed: 5
factors:
  - name: marks
    levels:
      - {{label: "{label}", set: {{team.mark.count: 4}}}}
      - {{label: "6", set: {{team.mark.count: 6}}}}
"""
    )
    return f


@pytest.fixture(scope="module")
def done(tmp_path_factory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("tiny")
    f = tiny(tmp)
    assert (
        main(["experiment", "run", str(f), "--out", str(tmp / "out"), "--workers", "1", "-q"]) == 0
    )
    return f, tmp / "out"


def _copy(done, tmp_path: Path) -> Path:
    out = tmp_path / "copy"
    shutil.copytree(done[1], out)
    return out


def test_a_second_run_into_a_locked_folder_is_refused_naming_the_holder(done, tmp_path, capsys):
    f, _ = done
    out = _copy(done, tmp_path)
    plan = make_plan(load_experiment(f))
    with TrialStore.open(out, plan.manifest):
        assert main(["experiment", "run", str(f), "--out", str(out), "-q"]) == 2
        err = capsys.readouterr().err
        assert "another run is writing to" in err and "pid " in err
    assert main(["experiment", "run", str(f), "--out", str(out), "-q"]) == 0


def _field(line: str, k: int, value: str) -> str:
    fields = line.split(",")
    fields[k] = value
    return ",".join(fields)


LINES = {
    "duplicate": lambda lines: [*lines, lines[1]],
    "wrong seed": lambda lines: [lines[0], _field(lines[1], 6, "12345"), *lines[2:]],
    "unknown condition": lambda lines: [*lines, "9" + lines[1][1:]],
    "unknown trial": lambda lines: [*lines, _field(lines[1], 5, "77")],
    "wrong label": lambda lines: [lines[0], _field(lines[1], 1, "5"), *lines[2:]],
    "torn mid-file": lambda lines: [lines[0], lines[1][:9], *lines[2:]],
    "garbage": lambda lines: [*lines[:2], "\x01\x02 not a row at all", *lines[2:]],
    "bad outcome": lambda lines: [*lines, lines[1].rsplit(",", 1)[0] + ",-3"],
}


def _damage(out: Path, how) -> None:
    csv = out / "trials.csv"
    lines = csv.read_text().splitlines()
    csv.write_text("\n".join(how(lines)) + "\n")


@pytest.mark.parametrize("how", list(LINES))
def test_a_report_refuses_bad_rows_naming_their_lines(done, tmp_path, capsys, how):
    out = _copy(done, tmp_path)
    _damage(out, LINES[how])
    assert main(["experiment", "report", str(out), "-o", str(tmp_path / "rep")]) == 2
    err = capsys.readouterr().err
    assert "trials.csv:" in err and "not rows of this run" in err and "Traceback" not in err


@pytest.mark.parametrize("how", list(LINES))
def test_a_resume_sets_bad_rows_aside_and_runs_their_trials_again(done, tmp_path, capsys, how):
    f, ref = done
    out = _copy(done, tmp_path)
    _damage(out, LINES[how])
    assert main(["experiment", "run", str(f), "--out", str(out), "--workers", "1", "-q"]) == 0
    err = capsys.readouterr().err
    assert "repaired" in err and REJECTED in err
    assert (out / "trials.csv").read_bytes() == (ref / "trials.csv").read_bytes()
    assert (out / REJECTED).is_file()


def test_a_corrupt_manifest_is_a_clear_error(done, tmp_path, capsys):
    out = _copy(done, tmp_path)
    (out / "run.json").write_text('{"format": 1, "trials": "many"}')
    assert main(["experiment", "report", str(out), "-o", str(tmp_path / "rep")]) == 2
    err = capsys.readouterr().err
    assert "run.json is not the description of an experiment run" in err


def test_a_huge_label_is_refused_before_any_row_is_written(tmp_path, capsys):
    f = tiny(tmp_path, label="L" * 5000)
    assert main(["experiment", "run", str(f), "--out", str(tmp_path / "out"), "-q"]) == 2
    assert "at most 100 characters" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_mission_run_does_not_overwrite_an_earlier_run_without_force(tmp_path, capsys):
    out = tmp_path / "run"
    cmd = ["mission", "run", str(ROOT / "missions/mark.yaml"), "--steps", "5", "--out", str(out)]
    assert main(cmd) == 0
    before = (out / "summary.json").read_bytes()
    assert main([*cmd, "--seed", "9"]) == 2
    assert "holds an earlier run" in capsys.readouterr().err
    assert (out / "summary.json").read_bytes() == before
    assert main([*cmd, "--seed", "9", "--force"]) == 0
    assert (out / "summary.json").read_bytes() != before
