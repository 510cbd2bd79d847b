"""A cluster that does not answer, is not there, or loses its tasks: a clear error, no half folder."""

from __future__ import annotations

import shutil
import socket
import threading
import time
from pathlib import Path

import pytest

from pushpull.cli.main import main
from pushpull.experiment import cluster as cl
from pushpull.experiment.runner import make_plan, run
from pushpull.experiment.spec import load_experiment

distributed = pytest.importorskip("dask.distributed")

ROOT = Path(__file__).resolve().parent.parent


def _experiment(folder: Path) -> Path:
    for sub in ("missions", "assemblages", "scenarios"):
        shutil.copytree(ROOT / sub, folder / sub, dirs_exist_ok=True)
    f = folder / "e.yaml"
    f.write_text("experiment: e\nscenario: scenarios/default.yaml\ntrials: 2\nsteps: 10\n")
    return f


@pytest.fixture
def silent():
    """An address that accepts connections and never says a word."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    held = []

    def accept():
        while True:
            try:
                held.append(server.accept()[0])
            except OSError:
                return

    threading.Thread(target=accept, daemon=True).start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()
    for c in held:
        c.close()


def test_a_scheduler_that_never_answers_is_an_error_in_time(silent):
    t0 = time.perf_counter()
    with pytest.raises(cl.ClusterError, match="did not answer within 2 s"):
        cl.connect(silent, timeout=1.0)
    assert time.perf_counter() - t0 < 5


@pytest.mark.slow
def test_no_scheduler_leaves_no_folder(tmp_path, capsys):
    f = _experiment(tmp_path)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # free once closed: nothing listens there
    out = tmp_path / "out"
    t0 = time.perf_counter()
    code = main(
        [
            "experiment",
            "run",
            str(f),
            "--out",
            str(out),
            "-q",
            "--scheduler",
            f"tcp://127.0.0.1:{port}",
        ]
    )
    assert code == 2 and time.perf_counter() - t0 < 12
    err = capsys.readouterr().err
    assert "no Dask scheduler answers" in err or "did not answer" in err
    assert not out.exists()


def _lost(*args, **kwargs):
    raise RuntimeError("worker went away")


def test_tasks_lost_past_their_retries_are_reported_not_a_traceback(tmp_path, monkeypatch):
    f = _experiment(tmp_path)
    plan = make_plan(load_experiment(f))
    monkeypatch.setattr(cl, "cluster_task", _lost)
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
        ) as c,
        pytest.raises(cl.ClusterError, match="lost condition 0's trials"),
    ):
        run(plan, tmp_path / "out", quiet=True, scheduler=c.scheduler_address)
    assert (tmp_path / "out/trials.csv").read_text().count("\n") == 1  # the header only
