"""Running an experiment's trials on an existing Dask distributed cluster.

What travels to a worker is plain data: the text of every input file of the experiment (the
experiment file, its scenario, missions and assemblages, by path relative to their common
folder), a condition's index, some trial indices, the condition's seed and the step limit. The
worker writes the files into a temporary folder once, loads the experiment from there with its
own pushpull, and runs the trials as one batch. A worker thus needs only `pip install pushpull-robotics`
(with the `cluster` extra for Dask), not the experiment's files.

A trial's row depends only on its condition's seed and its index (see pushpull/runtime/seeding.py), so
a condition may be split into chunks of trials. Rows are written by the client, through the
runner's store, only when a task's result arrives: a task lost with its worker is run again by
Dask (`retries`), and nothing is written twice.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pushpull.errors import PushpullError, clip
from pushpull.experiment.spec import Experiment, load_experiment
from pushpull.experiment.trials import ConditionFailed, Plan, run_condition
from pushpull.spec.reading import read_text

#: Environment variable naming the scheduler when --scheduler is not given.
ENV = "PUSHPULL_SCHEDULER"
#: Times a task is tried again after its worker was lost or it failed.
RETRIES = 3

Bundle = tuple[str, tuple[tuple[str, str], ...]]  # (experiment path, ((path, text), ...))


class ClusterError(PushpullError):
    """The cluster cannot be used (no Dask installed, no scheduler at the address)."""

    exit_code = 2


def bundle(plan: Plan) -> Bundle:
    """The experiment's input files as (relative path, text), and the experiment's path among them."""
    exp = plan.experiment
    base = exp.file.resolve().parent
    files = [(base / rel).resolve() for rel in plan.manifest["inputs"]]
    root = Path(os.path.commonpath([str(f.parent) for f in files]))
    texts = tuple((f.relative_to(root).as_posix(), read_text(f)) for f in sorted(files))
    return exp.file.resolve().relative_to(root).as_posix(), texts


_LOADED: dict[str, Experiment] = {}


def _experiment(data: Bundle) -> Experiment:
    """The experiment of a bundle, written out and loaded once per worker process."""
    key = hashlib.sha256(repr(data).encode("utf-8")).hexdigest()
    if key not in _LOADED:
        folder = Path(tempfile.mkdtemp(prefix="pushpull-"))
        main, texts = data
        for rel, text in texts:
            path = folder / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
        _LOADED[key] = load_experiment(folder / main)
    return _LOADED[key]


def cluster_task(
    data: Bundle, index: int, trials: list[int], seed: int, steps: int | None
) -> tuple[int, list[dict[str, Any]], float]:
    """Run on a worker: some trials of one condition; the condition, its rows, CPU seconds."""
    rows, seconds = run_condition(_experiment(data), index, trials, seed, steps)
    return index, rows, seconds


def connect(address: str, timeout: float = 7.5):
    """A dask.distributed Client of the scheduler at `address`; ClusterError if there is none."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise ClusterError(
            "running on a cluster needs Dask: pip install 'pushpull-robotics[cluster]'"
        ) from None
    # Dask's own timeout covers the connection, not a scheduler that accepts it and then never
    # answers: the client is made in a thread of its own, given `timeout` seconds in all.
    result: dict[str, Any] = {}

    def make() -> None:
        try:
            result["client"] = Client(address, timeout=timeout)
        except BaseException as exc:  # reported below, in the caller's thread
            result["error"] = exc

    maker = threading.Thread(target=make, daemon=True, name="pushpull-connect")
    maker.start()
    waited = timeout + 1.0  # Dask's own errors come a little after its timeout
    maker.join(waited)
    if maker.is_alive():
        raise ClusterError(
            f"the scheduler at {clip(address, 100)} did not answer within {waited:g} s (something "
            "accepts connections there, but it does not speak Dask's protocol, or is stuck)"
        )
    exc = result.get("error")
    if exc is not None:
        if isinstance(exc, OSError | TimeoutError | ValueError | TypeError):
            raise ClusterError(
                f"no Dask scheduler answers at {clip(address, 100)} ({clip(str(exc), 300)})"
            ) from None
        raise exc
    return result["client"]


def threads(client) -> int:
    """The worker threads of the cluster (at least 1)."""
    info = client.scheduler_info()
    return max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))


def chunks(
    tasks: list[tuple[int, list[int]]], slots: int, size: int | None = None
) -> list[tuple[int, list[int]]]:
    """Split conditions' trials into parts of `size` trials (default: about 2 parts per slot)."""
    if size is None:
        total = sum(len(m) for _, m in tasks)
        size = max(1, -(-total // max(1, 2 * slots)))
    return [(i, m[k : k + size]) for i, m in tasks for k in range(0, len(m), size)]


def run_tasks(
    client,
    plan: Plan,
    tasks: list[tuple[int, list[int]]],
    save: Callable[[list[dict[str, Any]], int, float], None],
    size: int | None = None,
) -> int:
    """Submit the tasks to the cluster and save each one's rows as it arrives; tasks submitted."""
    from dask.distributed import as_completed

    [data] = client.scatter([bundle(plan)], broadcast=True)
    parts = chunks(tasks, threads(client), size)
    futures = [
        client.submit(
            cluster_task,
            data,
            index,
            trials,
            plan.seeds[index],
            plan.steps,
            retries=RETRIES,
            pure=False,
        )
        for index, trials in parts
    ]
    which = {fut.key: index for fut, (index, _) in zip(futures, parts, strict=True)}
    try:
        for fut in as_completed(futures):
            try:
                index, rows, seconds = fut.result()
            except ConditionFailed:
                raise
            except Exception as exc:  # lost workers (retried RETRIES times), a cancelled task
                raise ClusterError(
                    f"the cluster lost condition {which.get(fut.key, '?')}'s trials "
                    f"({type(exc).__name__}: {clip(str(exc), 200) or 'no detail'}) after "
                    f"{RETRIES} retries: are its workers still running? The trials that "
                    "finished are saved; run the same command again to run the rest"
                ) from None
            save(rows, index, seconds)
    except BaseException:
        client.cancel(futures)
        raise
    return len(parts)
