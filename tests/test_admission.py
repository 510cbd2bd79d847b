"""Admission control: runs that cannot fit in memory are refused at once, with the estimate."""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import pytest

from pushpull.cli.main import main
from pushpull.experiment.runner import make_plan, run
from pushpull.experiment.spec import load_experiment
from pushpull.spec import admission
from pushpull.spec.models import load_scenario

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def project(tmp_path: Path) -> Path:
    for d in ("missions", "assemblages", "scenarios"):
        shutil.copytree(ROOT / d, tmp_path / d)
    return tmp_path


def _crowd(project: Path, marks: int) -> Path:
    path = project / "scenarios/default.yaml"
    path.write_text(path.read_text().replace("count: 4", f"count: {marks}", 1))
    return path


def test_a_million_robots_are_refused_at_once_with_the_estimate(project, capsys):
    scenario = _crowd(project, 1_000_000)
    t0 = time.perf_counter()
    code = main(
        ["mission", "run", str(project / "missions/mark.yaml"), "--scenario", str(scenario)]
    )
    took = time.perf_counter() - t0
    err = capsys.readouterr().err
    assert code == 2 and took < 20, (code, took)
    assert "default.yaml:9:" in err and "needs about" in err and "free" in err
    assert "Traceback" not in err and "MemoryError" not in err


def test_a_billion_trials_are_refused_at_once(project, tmp_path, capsys):
    f = project / "exp.yaml"
    f.write_text(
        "experiment: huge\nscenario: scenarios/default.yaml\ntrials: 1000000000\nsteps: 5\n"
    )
    t0 = time.perf_counter()
    code = main(["experiment", "run", str(f), "--out", str(tmp_path / "out"), "-q"])
    err = capsys.readouterr().err
    assert code == 2 and time.perf_counter() - t0 < 20
    assert "exp.yaml:3:" in err and "needs about" in err and "free" in err
    assert not (tmp_path / "out").exists()


def test_the_estimate_grows_with_robots_trials_and_the_trace(project):
    sc = load_scenario(project / "scenarios/default.yaml")
    one = admission.estimate_run(sc, batch=1, steps=100).total
    assert admission.estimate_run(sc, batch=10, steps=100).total == 10 * one
    assert admission.estimate_run(sc, batch=1, steps=100, record=True).total > one
    crowd = load_scenario(_crowd(project, 100_000))
    assert admission.estimate_run(crowd, batch=1, steps=100).total > 10**11


def test_a_condition_too_big_for_one_batch_runs_in_pieces_with_the_same_rows(
    project, tmp_path, monkeypatch
):
    f = project / "exp.yaml"
    f.write_text("experiment: e\nscenario: scenarios/default.yaml\ntrials: 6\nsteps: 20\n")
    plan = make_plan(load_experiment(f))
    whole = run(plan, tmp_path / "whole", workers=1, quiet=True)
    per_trial = plan.trial_bytes[0]
    monkeypatch.setattr(admission, "free_memory", lambda: int(2.5 * per_trial / admission.HEADROOM))
    pieces = run(plan, tmp_path / "pieces", workers=1, quiet=True)
    assert whole.conditions == 1 and pieces.conditions == 3  # 6 trials, 2 at a time
    assert (tmp_path / "pieces/trials.csv").read_bytes() == (
        tmp_path / "whole/trials.csv"
    ).read_bytes()
