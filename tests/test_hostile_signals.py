"""Interrupting `experiment run` at any moment while its workers start and run: Ctrl-C (SIGINT to
the whole process group, as a terminal sends it), SIGTERM to the run's process (kill), SIGTERM
to the whole group (systemd, a batch system). No process prints a traceback, none outlives the
run, trials.csv holds complete rows only, and running the command again finishes it with the
same trials.csv as an uninterrupted run."""

from __future__ import annotations

import csv
import io
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from pushpull.experiment import runner
from pushpull.experiment.runner import WorkerLost, held, make_plan, run
from pushpull.experiment.spec import load_experiment

ROOT = Path(__file__).resolve().parent.parent
#: Interruptions tried, spread over the start-up window (and the run after it).
TRIES = 9
#: What no interruption may print.
NEVER = ("Traceback", "Exception ignored", "Error", "leaked", "Warning")


def _experiment(folder: Path) -> Path:
    """4 conditions x 2 trials of 40 steps: a run of a second or two, most of it start-up."""
    for sub in ("missions", "assemblages", "scenarios"):
        shutil.copytree(ROOT / sub, folder / sub, dirs_exist_ok=True)
    f = folder / "e.yaml"
    f.write_text(
        "experiment: e\nscenario: scenarios/default.yaml\ntrials: 2\nsteps: 40\nseed: 3\n"
        "factors:\n  - name: marks\n    levels:\n"
        + "".join(f"      - {{label: {n}, set: {{team.mark.count: {n}}}}}\n" for n in (4, 6, 8, 10))
    )
    return f


def _start(f: Path, out: Path) -> tuple[subprocess.Popen, float]:
    """The run in a session of its own, once it has printed its first line (imports done, the
    fork server started, the conditions checked: the workers' start-up is next)."""
    cmd = [sys.executable, "-m", "pushpull", "experiment", "run", str(f), "--out", str(out)]
    proc = subprocess.Popen(
        [*cmd, "--workers", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    first = proc.stderr.readline()
    assert first.startswith("experiment e:"), first + proc.communicate()[1]
    return proc, time.monotonic()


def _alive_in(session: int) -> list[str]:
    """The processes of a session still running (a zombie has ended)."""
    ps = subprocess.run(
        ["ps", "-o", "pid=,stat=,args=", "-s", str(session)], capture_output=True, text=True
    )
    return [line for line in ps.stdout.splitlines() if line.split()[1][0] not in "ZX"]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """(experiment file, trials.csv of an uninterrupted run, seconds from its first line to its
    end)."""
    tmp = tmp_path_factory.mktemp("signals")
    f = _experiment(tmp)
    proc, t = _start(f, tmp / "whole")
    _, err = proc.communicate(timeout=120)
    window = time.monotonic() - t
    assert proc.returncode == 0, err
    return f, (tmp / "whole/trials.csv").read_bytes(), window


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "killpg"), reason="process groups are POSIX")
def test_an_interruption_at_any_moment_leaves_no_trace_and_a_run_that_resumes(
    uninterrupted, tmp_path
):
    f, whole, window = uninterrupted
    kinds = [
        ("Ctrl-C", signal.SIGINT, os.killpg),
        ("kill", signal.SIGTERM, os.kill),
        ("group SIGTERM", signal.SIGTERM, os.killpg),
    ]
    interrupted = 0
    for k in range(TRIES):
        name, signum, send = kinds[k % len(kinds)]
        delay = window * (k + 0.5) / TRIES
        where = f"{name} {delay:.2f} s after the run's first line"
        out = tmp_path / f"try-{k}"
        proc, t = _start(f, out)
        time.sleep(max(0.0, t + delay - time.monotonic()))
        send(proc.pid, signum)
        _, err = proc.communicate(timeout=60)
        left = _alive_in(proc.pid)
        for pid in (int(line.split()[0]) for line in left):
            os.kill(pid, signal.SIGKILL)
        assert not left, f"{where}: processes outlived the run: {left}"
        assert not any(word in err for word in NEVER), f"{where}:\n{err}"
        # 130: pushpull stopped on the signal; -signum: it came as the process was exiting, after
        # pushpull's handlers were gone (the signal's own action ended it, printing nothing).
        assert proc.returncode in (0, 130, -signum), f"{where}: exit {proc.returncode}\n{err}"
        if proc.returncode == 0:
            continue  # it ended before the signal came
        interrupted += 1
        assert proc.returncode == -signum or "interrupted" in err, f"{where}:\n{err}"
        raw = (out / "trials.csv").read_bytes() if (out / "trials.csv").exists() else b""
        assert raw == b"" or raw.endswith(b"\n"), f"{where}: a torn row"
        lines = raw.splitlines(keepends=True)
        assert len(set(lines)) == len(lines), f"{where}: a row twice"
        assert set(lines) <= set(whole.splitlines(keepends=True)), f"{where}: a row not the run's"
        # Running it again finishes it, with the same trials.csv.
        run(make_plan(load_experiment(f)), out, workers=1, quiet=True)
        assert (out / "trials.csv").read_bytes() == whole, where
    assert interrupted >= TRIES // 2, "most runs ended before their signal: nothing was tested"


# --- the pieces, in this process ----------------------------------------------------------
def test_held_signals_act_when_the_block_ends():
    before = signal.getsignal(signal.SIGINT)
    reached = False
    with pytest.raises(KeyboardInterrupt), held():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)
        reached = True  # not cut short
    assert reached
    assert signal.getsignal(signal.SIGINT) is before


def test_held_blocks_nest_and_act_once_at_the_outermost():
    seen = []
    previous = signal.signal(signal.SIGTERM, lambda s, f: seen.append(s))
    try:
        with held():
            with held():
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.05)
            assert seen == []
        assert seen == [signal.SIGTERM]
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_held_acts_on_a_signal_even_when_the_block_fails():
    with pytest.raises(KeyboardInterrupt) as info, held():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)
        raise ValueError("the block's own error")
    assert isinstance(info.value.__context__, ValueError)


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads /proc")
def test_the_fork_server_and_so_every_worker_never_see_sigint():
    from multiprocessing import forkserver

    if "forkserver" not in __import__("multiprocessing").get_all_start_methods():
        pytest.skip("no fork server here")
    runner.warm_up()
    pid = forkserver._forkserver._forkserver_pid
    status = Path(f"/proc/{pid}/status").read_text()
    blocked = int(next(x for x in status.splitlines() if x.startswith("SigBlk:")).split()[1], 16)
    assert blocked & (1 << (signal.SIGINT - 1))
    mine = Path("/proc/self/status").read_text()
    blocked = int(next(x for x in mine.splitlines() if x.startswith("SigBlk:")).split()[1], 16)
    assert not blocked & (1 << (signal.SIGINT - 1))  # this process still sees Ctrl-C


@pytest.mark.parametrize(
    ("codes", "expect"),
    [
        ([-signal.SIGTERM, None], KeyboardInterrupt),
        ([-signal.SIGINT], KeyboardInterrupt),
        ([-signal.SIGKILL, 0], WorkerLost),
        ([-signal.SIGKILL, -signal.SIGTERM], WorkerLost),
        ([], WorkerLost),
        ([3], WorkerLost),
        ([255], WorkerLost),
    ],
)
def test_a_worker_that_ends_mid_run_is_an_interruption_or_a_clear_error(codes, expect):
    err = runner._lost([SimpleNamespace(exitcode=c) for c in codes])
    assert isinstance(err, expect)
    if expect is WorkerLost:
        assert err.exit_code == 1 and "run the same command again" in str(err)
        if -signal.SIGKILL in codes:
            assert "killed by SIGKILL (perhaps for lack of memory)" in str(err)


def test_a_worker_killed_mid_run_is_reported_without_a_traceback(tmp_path, monkeypatch):
    """A worker that dies (the kernel's out-of-memory killer, say) ends the run with WorkerLost;
    the rows saved stay and the run resumes."""
    f = _experiment(tmp_path)
    plan = make_plan(load_experiment(f))
    monkeypatch.setattr(runner, "_task", _die)
    with pytest.raises(WorkerLost) as info:
        run(plan, tmp_path / "out", workers=2, quiet=True)
    assert "killed by SIGKILL" in str(info.value)
    monkeypatch.undo()
    run(plan, tmp_path / "out", workers=1, quiet=True)
    rows = list(csv.DictReader(io.StringIO((tmp_path / "out/trials.csv").read_text())))
    assert len(rows) == 8


def _die(parts, seeds, steps):
    os.kill(os.getpid(), signal.SIGKILL)
