"""Experiments on a real Dask cluster (LocalCluster on loopback): same rows, lost workers, sweeps."""

from __future__ import annotations

import os
import shutil
import signal
import threading
import time
from pathlib import Path

import pytest

from pushpull.cli.main import main
from pushpull.experiment import cluster as cl
from pushpull.experiment.report import write_report
from pushpull.experiment.runner import make_plan, run
from pushpull.experiment.spec import load_experiment
from pushpull.experiment.store import read_rows
from pushpull.experiment.trials import run_condition

distributed = pytest.importorskip("dask.distributed")

ROOT = Path(__file__).resolve().parent.parent


def _sweep(folder: Path, trials: int = 4, steps: int = 150) -> Path:
    """A wander-gain sweep (3 levels) x marks {4, 12}, over a copy of the project's files."""
    for sub in ("missions", "assemblages"):
        shutil.copytree(ROOT / sub, folder / sub, dirs_exist_ok=True)
    (folder / "scenarios").mkdir(exist_ok=True)
    shutil.copy(ROOT / "scenarios/default.yaml", folder / "scenarios/default.yaml")
    (folder / "experiments").mkdir(exist_ok=True)
    f = folder / "experiments/sweep.yaml"
    gain = "assemblages.FollowShill.behaviors.Wander.gain"
    f.write_text(
        f"""experiment: sweep
scenario: ../scenarios/default.yaml
trials: {trials}
steps: {steps}
seed: 11
factors:
  - name: marks
    levels:
      - {{label: 4, set: {{team.mark.count: 4}}}}
      - {{label: 12, set: {{team.mark.count: 12}}}}
  - name: wander_gain
    levels:
      - {{label: "0.1", set: {{{gain}: 0.1}}}}
      - {{label: "0.25", set: {{{gain}: 0.25}}}}
      - {{label: "0.5", set: {{{gain}: 0.5}}}}
"""
    )
    return f


@pytest.fixture(scope="module")
def local_cluster():
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as c:
        yield c


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> tuple[Path, Path]:
    """The sweep run in this process: (experiment file, results folder)."""
    tmp = tmp_path_factory.mktemp("sweep")
    f = _sweep(tmp)
    run(make_plan(load_experiment(f)), tmp / "local", workers=1, quiet=True)
    return f, tmp / "local"


def _key(row: dict) -> tuple[int, int]:
    return int(row["condition"]), int(row["trial"])


def test_cluster_rows_equal_a_local_run(local_cluster, reference, tmp_path):
    f, local = reference
    out = tmp_path / "cluster"
    outcome = run(
        make_plan(load_experiment(f)), out, quiet=True, scheduler=local_cluster.scheduler_address
    )
    assert outcome.ran == 24 and outcome.workers == 2
    assert (out / "trials.csv").read_bytes() == (local / "trials.csv").read_bytes()
    again = run(
        make_plan(load_experiment(f)), out, quiet=True, scheduler=local_cluster.scheduler_address
    )
    assert again.ran == 0 and again.before == 24


def test_scheduler_from_the_environment(local_cluster, reference, tmp_path, monkeypatch, capsys):
    f, local = reference
    monkeypatch.setenv(cl.ENV, local_cluster.scheduler_address)
    out = tmp_path / "env"
    assert main(["experiment", "run", str(f), "--out", str(out), "-q", "--trials", "2"]) == 0
    assert "ran 12 trials" in capsys.readouterr().out
    want = [r for r in read_rows(local) if int(r["trial"]) < 2]
    assert read_rows(out) == want


def test_resume_on_the_cluster_runs_only_the_missing_trials(local_cluster, reference, tmp_path):
    f, local = reference
    out = tmp_path / "resume"
    shutil.copytree(local, out)
    lines = (out / "trials.csv").read_text().splitlines(keepends=True)
    (out / "trials.csv").write_text("".join(lines[:10]))  # header + 9 rows; 15 are missing
    outcome = run(
        make_plan(load_experiment(f)), out, quiet=True, scheduler=local_cluster.scheduler_address
    )
    assert outcome.before == 9 and outcome.ran == 15
    assert (out / "trials.csv").read_bytes() == (local / "trials.csv").read_bytes()


def test_a_worker_killed_mid_run_loses_and_duplicates_nothing(tmp_path):
    f = _sweep(tmp_path, trials=6, steps=250)
    plan = make_plan(load_experiment(f))
    local = tmp_path / "local"
    run(plan, local, workers=1, quiet=True)
    out = tmp_path / "cluster"
    csv = out / "trials.csv"
    killed: dict[str, int] = {}
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as c,
        distributed.Client(c) as client,
    ):
        pids = sorted(client.run(os.getpid).values())
        stop = threading.Event()

        def kill_after_first_rows() -> None:
            while not stop.is_set():
                if csv.is_file() and len(csv.read_text().splitlines()) > 1:
                    killed["rows"] = len(csv.read_text().splitlines()) - 1
                    os.kill(pids[0], signal.SIGKILL)
                    return
                time.sleep(0.005)

        watcher = threading.Thread(target=kill_after_first_rows)
        watcher.start()
        try:
            outcome = run(plan, out, quiet=True, scheduler=c.scheduler_address)
        finally:
            stop.set()
            watcher.join()
        assert "rows" in killed and killed["rows"] < outcome.ran == 36  # killed mid-run
        assert pids[0] not in client.run(os.getpid).values()
    rows = read_rows(out)
    assert len(rows) == len({_key(r) for r in rows}) == 36
    assert csv.read_bytes() == (local / "trials.csv").read_bytes()


def test_what_travels_needs_no_files_on_the_worker(reference, tmp_path):
    f, local = reference
    copy = tmp_path / "copy"
    shutil.copytree(f.parent.parent, copy, ignore=shutil.ignore_patterns("local"))
    plan = make_plan(load_experiment(copy / "experiments/sweep.yaml"))
    data = cl.bundle(plan)
    assert data[0] == "experiments/sweep.yaml"
    assert {p for p, _ in data[1]} >= {"scenarios/default.yaml", "missions/mark.yaml"}
    shutil.rmtree(copy)  # the worker sees only the bundle
    index, rows, _ = cl.cluster_task(data, 3, [1, 2], plan.seeds[3], plan.steps)
    want = [r for r in read_rows(local) if int(r["condition"]) == 3 and int(r["trial"]) in (1, 2)]
    assert index == 3
    assert [{k: str(v) for k, v in r.items()} for r in rows] == want
    expected, _ = run_condition(load_experiment(f), 3, [1, 2], plan.seeds[3], plan.steps)
    assert rows == expected


def test_chunks_cover_every_trial_once():
    tasks = [(0, [0, 1, 2, 3, 4]), (1, [2, 5])]
    parts = cl.chunks(tasks, slots=2)
    assert [(i, t) for i, ts in parts for t in ts] == [(i, t) for i, ts in tasks for t in ts]
    assert max(len(ts) for _, ts in parts) == 2
    assert cl.chunks(tasks, slots=1, size=10) == tasks


def test_no_scheduler_is_a_clear_error():
    with pytest.raises(cl.ClusterError, match=r"no Dask scheduler answers at tcp://127\.0\.0\.1:9"):
        cl.connect("tcp://127.0.0.1:9", timeout=0.5)


def test_sweep_report_has_outcome_against_the_swept_values(reference, tmp_path):
    _, local = reference
    outcome = write_report([local], tmp_path / "report")
    names = {p.name for p in outcome.figures}
    assert {"sweep_wander_gain.png", "sweep_marks.png", "conditions.png"} <= names
    text = outcome.report.read_text()
    assert "![sweep_wander_gain](sweep_wander_gain.png)" in text
    assert "mean proportion" in text  # the table of every condition


def test_the_example_sweep_is_valid(capsys):
    assert main(["experiment", "validate", str(ROOT / "experiments/sweep_wander.yaml")]) == 0
    assert "3 conditions x 5 trials" in capsys.readouterr().out
