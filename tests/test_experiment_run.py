"""Experiment runs: the CSV's schema, independence from batching and workers, and resuming."""

from __future__ import annotations

import csv
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pushpull.cli.main import main
from pushpull.experiment.runner import make_plan, run
from pushpull.experiment.spec import load_experiment
from pushpull.experiment.store import TrialStore, read_rows
from pushpull.experiment.trials import run_condition

COLUMNS = [
    "condition",
    "marks",
    "team",
    "shills",
    "pushers",
    "obstacle",
    "trial",
    "seed",
    "proportion_in_goal",
    "steps_to_all_in_goal",
    "steps_run",
    "in_goal",
    "measured",
]


def _small(tmp_path: Path, root: Path, trials: int = 3, steps: int = 150) -> Path:
    """8 conditions: marks {4, 12} x team {1P1S, 2S, 1P, 3S}, over a copy of the project's files.

    The copy keeps the test apart from edits to the repository's YAML files while it runs.
    """
    for folder in ("missions", "assemblages"):
        shutil.copytree(root / folder, tmp_path / folder, dirs_exist_ok=True)
    (tmp_path / "scenarios").mkdir(exist_ok=True)
    shutil.copy(root / "scenarios/default.yaml", tmp_path / "scenarios/default.yaml")
    f = tmp_path / "small.yaml"
    f.write_text(
        f"""experiment: small
scenario: scenarios/default.yaml
trials: {trials}
steps: {steps}
seed: 3
factors:
  - name: marks
    levels:
      - {{label: 4, set: {{team.mark.count: 4}}}}
      - {{label: 12, set: {{team.mark.count: 12}}}}
  - name: team
    levels:
      - {{label: 1P1S, set: {{team.pusher.count: 1, team.shill.count: 1}}}}
      - {{label: 2S, set: {{team.pusher.count: 0, team.shill.count: 2}}}}
      - {{label: 1P, set: {{team.pusher.count: 1, team.shill.count: 0}}}}
      - {{label: 3S, set: {{team.pusher.count: 0, team.shill.count: 3}}}}
"""
    )
    return f


ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> tuple[Path, Path]:
    """The small experiment run without interruption, in this process: (file, folder)."""
    tmp = tmp_path_factory.mktemp("reference")
    f = _small(tmp, ROOT)
    run(make_plan(load_experiment(f)), tmp / "out", workers=1, quiet=True)
    return f, tmp / "out"


def test_csv_schema(reference):
    _, out = reference
    with open(out / "trials.csv", newline="") as fh:
        reader = csv.DictReader(fh)
        assert reader.fieldnames == COLUMNS
        rows = list(reader)
    assert len(rows) == 8 * 3
    assert [(int(r["condition"]), int(r["trial"])) for r in rows] == [
        (c, t) for c in range(8) for t in range(3)
    ]
    for r in rows:
        assert r["marks"] == r["measured"] in ("4", "12")
        p, s = {"1P1S": (1, 1), "2S": (0, 2), "1P": (1, 0), "3S": (0, 3)}[r["team"]]
        assert (int(r["pushers"]), int(r["shills"])) == (p, s)
        assert r["obstacle"] == "none"
        assert 0 <= float(r["proportion_in_goal"]) <= 1
        assert float(r["proportion_in_goal"]) == int(r["in_goal"]) / int(r["measured"])
        assert 1 <= int(r["steps_run"]) <= 150
        if r["steps_to_all_in_goal"]:
            assert int(r["steps_to_all_in_goal"]) <= int(r["steps_run"])
            assert r["in_goal"] == r["measured"]
        else:
            assert int(r["steps_run"]) == 150  # a trial stops early only when all are in
    seeds = {r["condition"]: r["seed"] for r in rows}
    assert len(set(seeds.values())) == 8  # one seed per condition


def test_a_trial_does_not_depend_on_its_batch(reference):
    f, _ = reference
    exp = load_experiment(f)
    plan = make_plan(exp)
    whole, _ = run_condition(exp, 5, [0, 1, 2], plan.seeds[5], plan.steps)
    alone, _ = run_condition(exp, 5, [2], plan.seeds[5], plan.steps)
    assert whole[2] == alone[0]


def test_workers_do_not_change_the_results(reference, tmp_path):
    f, out = reference
    run(make_plan(load_experiment(f)), tmp_path / "two", workers=2, quiet=True)
    assert (tmp_path / "two/trials.csv").read_bytes() == (out / "trials.csv").read_bytes()


def _rows(folder: Path) -> int:
    try:
        return len(read_rows(folder))
    except Exception:
        return 0


def _start(f: Path, out: Path) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "pushpull", "experiment", "run", str(f), "--out", str(out)]
    return subprocess.Popen(
        [*cmd, "--workers", "2", "-q"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _wait_for_rows(proc: subprocess.Popen, out: Path, more_than: int) -> int:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        n = _rows(out)
        if n > more_than or proc.poll() is not None:
            return n
        time.sleep(0.02)
    raise AssertionError("no rows appeared")


def test_resume_after_sigint_and_sigkill(reference, tmp_path, root):
    _, ref = reference
    f = _small(tmp_path, root)
    out = tmp_path / "out"
    total = 8 * 3

    proc = _start(f, out)
    _wait_for_rows(proc, out, 0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    after_int = _rows(out)
    assert 0 < after_int < total, "the run ended before it could be interrupted"
    assert "run the same command again" in err and "Traceback" not in err

    proc = _start(f, out)
    _wait_for_rows(proc, out, after_int)
    proc.kill()
    proc.communicate(timeout=30)  # returns once every process holding its pipes has ended
    after_kill = _rows(out)
    assert after_int <= after_kill
    # A torn last line, as a kill in the middle of a write would leave.
    with open(out / "trials.csv", "ab") as fh:
        fh.write(b"3,12,2S,2,0,none,1,123,0.5")

    # The killed run's workers end on their own: nothing holds the output pipes open.
    outcome = run(make_plan(load_experiment(f)), out, workers=1, quiet=True)
    assert outcome.before == after_kill and outcome.ran == total - after_kill
    rows = read_rows(out)
    keys = [(r["condition"], r["trial"]) for r in rows]
    assert len(keys) == len(set(keys)) == total
    assert (out / "trials.csv").read_bytes() == (ref / "trials.csv").read_bytes()


def test_an_unfinished_line_is_dropped_on_reopening(reference, tmp_path):
    f, _ = reference
    plan = make_plan(load_experiment(f))
    store = TrialStore.open(tmp_path / "o", plan.manifest)
    rows, _ = run_condition(plan.experiment, 0, [0, 1], plan.seeds[0], plan.steps)
    store.append(rows)
    with open(tmp_path / "o/trials.csv", "ab") as fh:
        fh.write(b"0,4,1P1S,1,1,none,2,")
    store.close()
    store = TrialStore.open(tmp_path / "o", plan.manifest)
    assert store.done() == {(0, 0), (0, 1)}
    assert (tmp_path / "o/trials.csv").read_bytes().endswith(b"\n")
    store.append(rows)  # rows already there are not written twice
    store.close()
    assert len(read_rows(tmp_path / "o")) == 2


def test_a_rerun_with_other_arguments_is_refused(reference, tmp_path, capsys):
    f, out = reference
    target = tmp_path / "copy"
    target.mkdir()
    for name in ("run.json", "trials.csv"):
        (target / name).write_bytes((out / name).read_bytes())
    assert main(["experiment", "run", str(f), "--out", str(target), "-q"]) == 0
    assert "nothing to run: all 24 trials" in capsys.readouterr().out
    assert main(["experiment", "run", str(f), "--out", str(target), "--seed", "4", "-q"]) == 2
    err = capsys.readouterr().err
    assert "started differently (seed 3 there, 4 now)" in err
    assert main(["experiment", "run", str(f), "--out", str(target), "--trials", "5", "-q"]) == 2
    assert "trials 3 there, 5 now" in capsys.readouterr().err
    (tmp_path / "other").mkdir()
    (tmp_path / "other/notes.txt").write_text("x")
    assert main(["experiment", "run", str(f), "--out", str(tmp_path / "other"), "-q"]) == 2
    assert "holds no experiment run" in capsys.readouterr().err


def test_changed_input_files_are_refused(tmp_path, root, capsys):
    f = _small(tmp_path, root, trials=1, steps=5)
    out = tmp_path / "out"
    assert main(["experiment", "run", str(f), "--out", str(out), "--workers", "1", "-q"]) == 0
    capsys.readouterr()
    f.write_text(f.read_text().replace("seed: 3", "seed: 3\ndescription: changed"))
    assert main(["experiment", "run", str(f), "--out", str(out), "-q"]) == 2
    assert "input files changed since: small.yaml" in capsys.readouterr().err
    (tmp_path / "small.yaml").write_text(f.read_text().replace("\ndescription: changed", ""))
    assert main(["experiment", "run", str(f), "--out", str(out), "-q"]) == 0
    edited = tmp_path / "assemblages/go_to_goal.yaml"
    edited.write_text(edited.read_text() + "# edited\n")
    assert main(["experiment", "run", str(f), "--out", str(out), "-q"]) == 2
    assert "input files changed since: assemblages/go_to_goal.yaml" in capsys.readouterr().err


def test_run_arguments_are_checked(tmp_path, root, capsys):
    f = _small(tmp_path, root)
    for bad in (["--workers", "0"], ["--trials", "x"], ["--seed", "-1"]):
        with pytest.raises(SystemExit) as info:
            main(["experiment", "run", str(f), "--out", str(tmp_path / "o"), *bad])
        assert info.value.code == 2
        assert "must be a whole number" in capsys.readouterr().err
    assert not os.path.exists(tmp_path / "o")


def test_a_broken_condition_stops_the_run_before_any_trial(tmp_path, root, capsys):
    f = _small(tmp_path, root)
    f.write_text(f.read_text().replace("team.shill.count: 3", "team.shill.count: -3"))
    assert main(["experiment", "run", str(f), "--out", str(tmp_path / "o"), "-q"]) == 2
    err = capsys.readouterr().err
    assert f"{f}:" in err and "greater than or equal to 0" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()
