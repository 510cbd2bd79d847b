"""Running an experiment: every missing trial, batches spread over worker processes.

The trials of a condition run as one batch through the runtime, together with those of the
conditions that differ from it only in their obstacles (pushpull.experiment.batching says which
and how many). Each trial draws from its own random streams, keyed by its condition's seed and
its index within the condition, and sees its own condition's obstacles, so a trial's row does
not depend on the batch it ran in, on the number of workers, or on whether the run was
interrupted and continued.

Interruptions (Ctrl-C, SIGTERM): the run's own process decides what they do, and no process it
starts prints anything. The fork server is started with SIGINT blocked, a mask that it and every
worker it forks inherit, so a Ctrl-C (which a terminal sends to the whole process group) reaches
only this process; workers end by the SIGTERM this process sends them (`_stop`), or by one sent
to the whole group, either way without a traceback. The steps that must not be cut in two run
with SIGINT and SIGTERM held (`held`): starting the workers (a worker forked but not yet known to
the pool would outlive the run, and fail with a traceback once the semaphores it inherits are
removed), stopping them, opening the results folder and appending rows. A signal that comes
during such a step is acted on as soon as it ends, so an interrupted run leaves complete rows only
and running it again finishes it with the same trials.csv as an uninterrupted run.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any, TextIO

from pushpull import DISTRIBUTION
from pushpull.errors import PushpullError
from pushpull.experiment.batching import Batch, batch_key, plan_batches
from pushpull.experiment.overrides import fingerprint
from pushpull.experiment.spec import (
    Experiment,
    check_experiment,
    load_experiment,
)
from pushpull.experiment.store import FORMAT, TrialStore
from pushpull.experiment.trials import (
    Plan,
    result_columns,
    run_batch,
)
from pushpull.outputs.progress import Progress
from pushpull.spec import admission
from pushpull.spec.admission import HEADROOM, ROW, Estimate, admit, estimate_run
from pushpull.spec.compile import compile_team


@dataclass
class Outcome:
    """What a call to `run` did."""

    total: int  # trials in the plan
    before: int  # trials already in the folder when it started
    ran: int  # trials run now
    conditions: int  # conditions (or parts of them) run now
    wall_s: float
    cpu_s: float  # processor time of the workers' simulations and of this process
    workers: int
    folder: Path
    per_condition_cpu: dict[int, float] = field(default_factory=dict)


def make_plan(
    exp: Experiment, seed: int | None = None, trials: int | None = None, steps: int | None = None
) -> Plan:
    """Check every condition and describe the run; raise SpecError if any condition is invalid."""
    checked = check_experiment(exp)
    seed = exp.spec.seed if seed is None else seed
    trials = exp.spec.trials if trials is None else trials
    steps = exp.spec.steps if steps is None else steps
    columns = result_columns(exp, checked[0][0].spec)
    seeds = [exp.seed_of(c, seed) for c in exp.conditions]
    agents = [sum(rs.count for rs in sc.spec.team.values()) for sc, _ in checked]
    trial_bytes = [
        estimate_run(sc, 1, steps if steps is not None else sc.spec.steps).total
        for sc, _ in checked
    ]
    keys = [
        batch_key(c, compile_team(sc)) for c, (sc, _) in zip(exp.conditions, checked, strict=True)
    ]
    files = [str(exp.file)] + [f for _, hook in checked for f in hook.files]
    try:
        version = metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        version = "unknown"
    manifest = {
        "format": FORMAT,
        "experiment": str(exp.file.resolve()),
        "name": exp.spec.experiment,
        "seed": seed,
        "trials": trials,
        "steps": steps,
        "columns": columns,
        "conditions": [
            {"index": c.index, "key": c.key, "labels": c.labels, "seed": s}
            for c, s in zip(exp.conditions, seeds, strict=True)
        ],
        "inputs": fingerprint(files, exp.file.parent),
        "factors": {f.name: [str(lv.label) for lv in f.levels] for f in exp.spec.factors},
        "pushpull": version,
    }
    return Plan(exp, seed, trials, steps, columns, seeds, agents, manifest, trial_bytes, keys)


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class WorkerLost(PushpullError):
    """A worker process ended in the middle of the run, not by an interruption (killed, say)."""

    exit_code = 1


# --- interruptions ----------------------------------------------------------------------------
#: The signals that end a run (the CLI makes SIGTERM raise KeyboardInterrupt, as Ctrl-C does).
STOPS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def held() -> Iterator[None]:
    """Within it SIGINT and SIGTERM wait: the first that came is acted on when the block ends.

    Acted on as its handler says (the CLI's raise KeyboardInterrupt; SIG_DFL: SIGINT raises
    KeyboardInterrupt, SIGTERM ends the process; SIG_IGN: nothing), after the handlers are put
    back, and also when the block ends with an exception. Blocks nest. Outside the main thread
    (where Python runs signal handlers) it holds nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []

    def hold(signum, frame) -> None:
        caught.append(signum)

    previous: dict[int, Any] = {}
    try:
        for sig in STOPS:
            previous[sig] = signal.signal(sig, hold)
        yield
    finally:
        with _blocked(STOPS):  # all put back before another signal is acted on
            for number, handler in previous.items():
                # None: a handler not set from Python, which cannot be put back; the default
                # is the nearest there is.
                signal.signal(number, signal.SIG_DFL if handler is None else handler)
        if caught:
            _act_on(caught[0], previous.get(caught[0]))


def _act_on(signum: int, handler) -> None:
    """Do what `handler` (as signal.signal returned it) would have done on `signum`."""
    if callable(handler):
        handler(signum, None)
    elif handler == signal.SIG_IGN:
        return
    elif signum == signal.SIGINT:
        raise KeyboardInterrupt
    else:  # the default action of SIGTERM: the handler is back, so the process ends
        os.kill(os.getpid(), signum)


@contextlib.contextmanager
def _blocked(signals) -> Iterator[None]:
    """Within it `signals` stay pending (each is delivered at the end); processes started here
    inherit the mask and never see them. Nothing where there are no signal masks."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, signals)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


# --- worker processes -------------------------------------------------------------------------
_WORKER: dict[str, Experiment] = {}


def _alive(pid: int) -> bool:
    """Whether process `pid` still runs (a killed process not yet reaped does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{pid}/stat") as fh:
            state = fh.read().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return True  # no /proc: the signal test above is all there is
    return state not in ("Z", "X")


def _watch(parent: int, ppid: int) -> None:
    """End this worker when the process that started the run is gone (killed, say)."""
    while True:
        time.sleep(0.25)
        if os.getppid() != ppid or not _alive(parent):
            os._exit(1)


def _init_worker(experiment_file: str, parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides what an interrupt does
    threading.Thread(target=_watch, args=(parent, os.getppid()), daemon=True).start()
    _WORKER["experiment"] = load_experiment(experiment_file)


def _task(parts: list[tuple[int, list[int]]], seeds: list[int], steps: int | None):
    return run_batch(_WORKER["experiment"], parts, seeds, steps)


def _processes(pool: ProcessPoolExecutor) -> list:
    """The pool's worker processes (multiprocessing.Process), as far as it has started them."""
    return list((getattr(pool, "_processes", None) or {}).values())


def _stop(pool: ProcessPoolExecutor, procs: list) -> None:
    """Cancel what has not started and end the workers now (their unfinished rows are lost).

    `procs`: every worker the pool started (it forgets those it found dead). Run it held: a
    second Ctrl-C must not leave a worker running.
    """
    procs = list({id(p): p for p in [*procs, *_processes(pool)]}.values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.exitcode is None:
            p.terminate()
    for p in procs:
        p.join(timeout=5)
        if p.exitcode is None:  # it did not end on SIGTERM
            p.kill()
            p.join(timeout=5)


def _context() -> mp.context.BaseContext:
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        # The fork server imports the package once; each worker is a fork of it.
        ctx.set_forkserver_preload(["pushpull.experiment.runner"])
        return ctx
    return mp.get_context("spawn")


def _start_fork_server() -> None:
    """Start the fork server (if it is not running) with SIGINT blocked, a mask it and every
    worker it forks keep: Ctrl-C reaches only this process, which stops the workers itself."""
    if "forkserver" in mp.get_all_start_methods():
        from multiprocessing import forkserver, resource_tracker

        _context()
        with held():  # a SIGTERM does not leave either half started
            # First: starting it unblocks SIGINT and SIGTERM (it blocks them while it starts).
            resource_tracker.ensure_running()
            with _blocked({signal.SIGINT}):
                forkserver.ensure_running()


def warm_up() -> None:
    """Start the fork server now, so that it imports while this process checks conditions."""
    _start_fork_server()


def run(
    plan: Plan,
    out: Path,
    workers: int | None = None,
    quiet: bool = False,
    stream: TextIO | None = None,
    scheduler: str | None = None,
) -> Outcome:
    """Run every trial of the plan not yet in `out`; rows are saved as each condition ends.

    Raises StoreError if `out` holds a run started with other arguments, ConditionFailed if a
    condition cannot be run, and KeyboardInterrupt (after stopping the workers) on Ctrl-C.
    With `scheduler` (a Dask scheduler's address) the trials run on that cluster instead
    (pushpull.experiment.cluster; ClusterError if it cannot be reached).
    """
    t0, c0 = time.perf_counter(), time.process_time()
    _admit_rows(plan)
    client = None
    if scheduler:  # before the folder is touched: a cluster that cannot be reached leaves none
        from pushpull.experiment import cluster

        client = cluster.connect(scheduler)
    try:
        with held():  # whole: a folder with its manifest and header, or none
            store = TrialStore.open(Path(out), plan.manifest)
    except BaseException:
        if client is not None:
            client.close()
        raise
    with store:
        return _run(plan, store, client, workers, quiet, stream, scheduler, t0, c0)


def _run(plan, store, client, workers, quiet, stream, scheduler, t0, c0) -> Outcome:
    if store.repaired:
        print(f"pushpull: repaired {store.repaired}", file=stream or sys.stderr)
    out = store.folder
    done = store.done()
    tasks = []
    for cond in plan.experiment.conditions:
        missing = [t for t in range(plan.trials) if (cond.index, t) not in done]
        if missing:
            tasks.append((cond.index, missing))
    tasks.sort(key=lambda t: -plan.agents[t[0]])  # the biggest teams first, for balance
    if client is None:
        tasks = _pieces(plan, tasks, workers or default_workers())
    total = len(plan.experiment.conditions) * plan.trials
    todo = sum(len(m) for _, m in tasks)
    if client is not None:
        from pushpull.experiment import cluster

        workers = cluster.threads(client)
    else:
        workers = max(1, workers or default_workers())
        keys = plan.keys or [None] * len(plan.experiment.conditions)
        room = _room(plan, workers, len(tasks))
        batches = plan_batches(tasks, keys, plan.agents, workers, room)
        workers = max(1, min(workers, len(batches)))
    cpu: dict[int, float] = {}
    label = f"{plan.experiment.spec.experiment}"
    detail = f"{len(tasks)} conditions, {workers} worker{'s' if workers > 1 else ''}"
    if client is not None:
        detail += f" on {scheduler}"
    elif len(batches) != len(tasks):
        detail = f"{len(tasks)} conditions in {len(batches)} batches, {detail.split(', ', 1)[1]}"
    with (
        Progress(
            todo, label=label, unit="trials", detail=detail, quiet=quiet, stream=stream
        ) as bar,
        client if client is not None else contextlib.nullcontext(),
    ):

        def save(rows: list[dict[str, Any]], index: int, seconds: float) -> None:
            with held():  # whole rows only
                store.append(rows)
            cpu[index] = cpu.get(index, 0.0) + seconds
            bar.update(len(rows))

        if client is not None:
            cluster.run_tasks(client, plan, tasks, save)
        elif workers == 1:
            for batch in batches:
                for index, rows, seconds in _one(plan, batch):
                    save(rows, index, seconds)
        else:
            _parallel(plan, batches, workers, save)
    store.finish()
    return Outcome(
        total=total,
        before=len(done),
        ran=todo,
        conditions=len(tasks),
        wall_s=time.perf_counter() - t0,
        cpu_s=sum(cpu.values()) + (time.process_time() - c0 if workers > 1 else 0.0),
        workers=workers,
        folder=Path(out),
        per_condition_cpu=cpu,
    )


def _admit_rows(plan: Plan) -> None:
    """Refuse an experiment whose rows could not be kept, sorted and reported in memory."""
    total = len(plan.experiment.conditions) * plan.trials
    doc = plan.experiment.doc
    admit(
        Estimate({"rows": ROW * total}),
        doc.problem(("trials",), ""),
        f"an experiment of {total:,} trials",
        "Give fewer trials or conditions, or split the experiment by --seed into several folders",
    )


def _room(plan: Plan, workers: int, tasks: int) -> list[int] | None:
    """Per condition: the most of its trials one batch may hold in the memory there is
    (None: no limit known)."""
    free = admission.free_memory()
    if free is None or not plan.trial_bytes:
        return None
    room = HEADROOM * free / max(1, min(workers, tasks))
    return [max(1, int(room // per)) if per else plan.trials for per in plan.trial_bytes]


def _pieces(plan: Plan, tasks: list[tuple[int, list[int]]], workers: int):
    """Split conditions whose trials would not fit in memory as one batch into pieces that do
    (a trial's row does not depend on the batch it runs in); refuse a single trial that does
    not fit."""
    free = admission.free_memory()
    if free is None:
        return tasks
    limits = _room(plan, workers, len(tasks))
    out = []
    for index, missing in tasks:
        per = plan.trial_bytes[index] if plan.trial_bytes else 0
        if per > HEADROOM * free:
            cond = plan.experiment.conditions[index]
            admit(
                Estimate({"one trial": per}),
                plan.experiment.doc.problem((), ""),
                f"condition {index} ({cond.title})",
                "Give fewer robots or steps in this condition",
                free=free,
            )
        size = limits[index] if limits else len(missing)
        out += [(index, missing[k : k + size]) for k in range(0, len(missing), size)]
    return out


def _one(plan: Plan, batch: Batch) -> list[tuple[int, list[dict[str, Any]], float]]:
    return run_batch(plan.experiment, batch.parts, plan.seeds, plan.steps)


def _parallel(plan: Plan, batches: list[Batch], workers: int, save) -> None:
    _start_fork_server()
    procs: list = []
    # Held: every worker is known to the pool (and in `procs`) before an interrupt can act.
    with held():
        pool = ProcessPoolExecutor(
            max_workers=workers,
            mp_context=_context(),
            initializer=_init_worker,
            initargs=(str(plan.experiment.file), os.getpid()),
        )
        try:
            pending = {pool.submit(_task, b.parts, plan.seeds, plan.steps) for b in batches}
        except BaseException:
            _stop(pool, _processes(pool))
            raise
        procs = _processes(pool)
    try:
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                for index, rows, seconds in fut.result():
                    save(rows, index, seconds)
        pool.shutdown(wait=True)
    except BrokenProcessPool:
        with held():
            _stop(pool, procs)
        raise _lost(procs) from None
    except BaseException:
        with held():
            _stop(pool, procs)
        raise


def _lost(procs: list) -> BaseException:
    """What workers' unexpected end means: KeyboardInterrupt if SIGINT or SIGTERM ended every
    one that failed (one sent to the whole process group, as systemd or a batch system does,
    reaches the workers before this process acts on it); WorkerLost otherwise (the pool ends
    the others with SIGTERM when one dies)."""
    codes = sorted({p.exitcode for p in procs if p.exitcode not in (None, 0)})
    if codes and all(-code in STOPS for code in codes):
        return KeyboardInterrupt()
    how = ", ".join(_exit_words(c) for c in codes) or "no exit status"
    return WorkerLost(
        f"a worker process ended in the middle of the run ({how}); the trials that finished "
        "are saved: run the same command again to run the rest (with fewer --workers if it ran "
        "out of memory)"
    )


def _exit_words(code: int) -> str:
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"killed by {name}" + (" (perhaps for lack of memory)" if name == "SIGKILL" else "")
    return f"exit status {code}"
