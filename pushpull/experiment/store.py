"""An experiment's results folder: run.json (what was run) and trials.csv (one row per trial).

Rows are appended whole (one write per batch of rows, then fsync), so a run stopped at any
moment leaves complete rows plus at most one incomplete last line, which the next opening
drops. When every trial is in, the file is rewritten sorted by condition and trial, in one
atomic replacement, so that it does not depend on the order the workers finished in.

The folder is kept as a database would keep it. A run holds an exclusive lock on it (the file
`.lock`, naming the holder), so a second run into the same folder is refused. Every row is
checked against run.json whenever the folder is opened: its fields, a condition and trial of
the plan, the condition's seed and labels, numbers that can be outcomes, and no second row
for a trial. A run sets bad rows aside in trials.rejected.csv (with the reason) and runs
their trials again, saying so; a report refuses a folder with bad rows, naming their lines.

Text cells are safe to open in a spreadsheet: every value is written through
`pushpull.escaping.csv_cell`, so a label beginning with `=`, `+`, `-` or `@` (a formula to a
spreadsheet) is written with a leading `'`. Numbers are written as they are, and the header's
column names go through the same rule. Reading back gives the original values exactly: the only
columns holding text from a user's file are the factors', and a factor's cell is checked
against `csv_cell` of its condition's label in run.json and read as that label (whatever it
begins with, `'` included), never by stripping. Every other column holds numbers, or (the
obstacle, when no factor sets it) text pushpull makes, which never begins so.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import socket
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pushpull.errors import PushpullError, SpecError, clip
from pushpull.escaping import csv_cell, text_problem
from pushpull.outputs.files import write_atomic
from pushpull.spec.reading import DATA_LIMIT, DOCUMENT_LIMIT, load_json, read_bytes

MANIFEST = "run.json"
TRIALS = "trials.csv"
REJECTED = "trials.rejected.csv"
LOCK = ".lock"
FORMAT = 1
#: Manifest fields that must agree for a run to be continued in the same folder.
IDENTITY = ("format", "experiment", "seed", "trials", "steps", "columns", "conditions", "inputs")


class StoreError(PushpullError):
    """A results folder that cannot be used for this run; the message says why and what to do."""

    exit_code = 2


def _differences(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    out = []
    for k in IDENTITY:
        a, b = old.get(k), new.get(k)
        if k == "conditions":  # their seeds follow from the seed, reported on its own
            a = [(c.get("index"), c.get("key")) for c in a or []]
            b = [(c.get("index"), c.get("key")) for c in b or []]
        if a == b:
            continue
        if k == "inputs":
            a, b = a or {}, b or {}
            changed = sorted(f for f in set(a) | set(b) if a.get(f) != b.get(f))
            out.append("input files changed since: " + ", ".join(changed))
        elif k in ("seed", "trials", "steps", "experiment"):
            out.append(f"{k} {a} there, {b} now")
        else:
            out.append(f"the {k} differ")
    return out


@dataclass(frozen=True)
class BadRow:
    """A line of trials.csv that is not a row of the run, and why."""

    line: int
    reason: str
    text: bytes


def _parse_int(text: str) -> int | None:
    return int(text) if text.isascii() and text.lstrip("-").isdigit() and len(text) < 20 else None


def check_rows(raw: bytes, manifest: dict[str, Any]) -> tuple[list[dict[str, str]], list[BadRow]]:
    """The rows of a trials.csv's bytes (after the header) that belong to the run, and the rest.

    An incomplete last line (an interrupted append) is neither: it is left out.
    """
    columns = list(manifest["columns"])
    conditions = {int(c["index"]): c for c in manifest["conditions"]}
    trials = int(manifest["trials"])
    factors = list(manifest.get("factors", {}))
    lines = raw.split(b"\n")[1:-1]  # the header, and what follows the last newline
    good: list[dict[str, str]] = []
    bad: list[BadRow] = []
    first: dict[tuple[int, int], int] = {}
    for number, line in enumerate(lines, start=2):
        reason, row = _check_row(line, columns, conditions, trials, factors)
        if row is not None:
            key = (int(row["condition"]), int(row["trial"]))
            if key in first:
                reason = (
                    f"a second row for condition {key[0]} trial {key[1]} (the first is at "
                    f"line {first[key]})"
                )
            else:
                first[key] = number
                good.append(row)
                continue
        bad.append(BadRow(number, reason, line))
    return good, bad


def _check_row(line, columns, conditions, trials, factors) -> tuple[str, dict[str, str] | None]:
    try:
        [fields] = list(csv.reader([line.decode("utf-8")], strict=True))
    except (UnicodeDecodeError, csv.Error, ValueError):
        return "not a line of CSV text", None
    if len(fields) != len(columns):
        return f"{len(fields)} fields, not {len(columns)} (a torn or foreign line)", None
    row = dict(zip(columns, fields, strict=True))
    c, t = _parse_int(row["condition"]), _parse_int(row["trial"])
    if c is None or c not in conditions:
        return "no such condition in run.json", None
    if t is None or not 0 <= t < trials:
        return f"no such trial (trials are 0 to {trials - 1})", None
    cond = conditions[c]
    if row["seed"] != str(cond.get("seed")):
        return f"seed {clip(row['seed'], 30)} is not condition {c}'s seed {cond.get('seed')}", None
    labels = cond.get("labels", {})
    for f in factors:
        if f in labels:
            # Written through csv_cell: compared as written, read as the label itself.
            if row.get(f) != csv_cell(str(labels[f])):
                return f"{f} is not condition {c}'s level {clip(labels[f], 40)}", None
            row[f] = str(labels[f])
    for name in ("steps_run", "in_goal", "measured"):
        v = _parse_int(row[name])
        if v is None or v < 0:
            return f"{name} is not a count", None
    if row["steps_to_all_in_goal"] != "":
        v = _parse_int(row["steps_to_all_in_goal"])
        if v is None or v < 0:
            return "steps_to_all_in_goal is not a step", None
    if row["proportion_in_goal"] != "":
        try:
            p = float(row["proportion_in_goal"])
        except ValueError:
            p = math.nan
        if not 0.0 <= p <= 1.0:
            return "proportion_in_goal is not a proportion", None
    return "", row


def _bad_lines(path: Path, bad: list[BadRow], most: int = 5) -> str:
    shown = "; ".join(f"{path}:{b.line}: {b.reason}" for b in bad[:most])
    more = f"; and {len(bad) - most} more" if len(bad) > most else ""
    return shown + more


def _holder() -> str:
    return f"pid {os.getpid()} on {socket.gethostname()} since {time.strftime('%Y-%m-%d %H:%M:%S')}"


class TrialStore:
    """The results of one run in a folder; re-opened, it knows which trials are already done.

    Opening takes the folder's lock; `close` (or leaving a `with` block) gives it back.
    """

    def __init__(self, folder: Path, manifest: dict[str, Any]):
        self.folder = Path(folder)
        self.manifest = manifest
        self.columns: list[str] = list(manifest["columns"])
        self.csv = self.folder / TRIALS
        self._done: set[tuple[int, int]] = set()
        self._lock: int | None = None
        #: What opening repaired, in words (None: nothing): bad rows set aside.
        self.repaired: str | None = None

    @classmethod
    def open(cls, folder: Path, manifest: dict[str, Any]) -> TrialStore:
        """Start a run in `folder`, or continue the one there if it was started identically."""
        folder = Path(folder)
        if folder.exists() and not folder.is_dir():
            raise StoreError(f"{folder} is a file, not a folder; give another --out")
        made = not folder.exists()
        folder.mkdir(parents=True, exist_ok=True)
        store = cls(folder, manifest)
        try:
            store._take_lock()
            store._check_manifest()
            store._load()
        except BaseException:
            store.close()
            if made and not any(p.name != LOCK for p in folder.iterdir()):
                (folder / LOCK).unlink(missing_ok=True)
                folder.rmdir()
            raise
        return store

    def _take_lock(self) -> None:
        import fcntl

        path = self.folder / LOCK
        fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.read(fd, 500).decode("utf-8", "replace").strip() or "another process"
            os.close(fd)
            raise StoreError(
                f"another run is writing to {self.folder} ({clip(holder, 200)}); wait for it "
                "to end, or give another --out"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, (_holder() + "\n").encode())
        self._lock = fd

    def close(self) -> None:
        """Give back the folder's lock."""
        if self._lock is not None:
            os.close(self._lock)  # closing the descriptor releases the lock
            self._lock = None

    def __enter__(self) -> TrialStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _check_manifest(self) -> None:
        mpath = self.folder / MANIFEST
        if mpath.is_file():
            diff = _differences(read_manifest(self.folder), self.manifest)
            if diff:
                raise StoreError(
                    f"{self.folder} holds a run that was started differently ("
                    + "; ".join(diff)
                    + "). Re-run with the same arguments to finish it, or give another --out, "
                    f"or delete {self.folder} to start over"
                )
            return
        if any(p.name != LOCK for p in self.folder.iterdir()):
            raise StoreError(
                f"{self.folder} is not empty and holds no experiment run; give an empty or "
                "new folder"
            )
        write_atomic(mpath, (json.dumps(self.manifest, indent=2) + "\n").encode())

    def _load(self) -> None:
        header = _line(self.columns)
        if not self.csv.is_file():
            write_atomic(self.csv, header)
            return
        raw = _read(self.csv)
        if not raw.endswith(b"\n"):
            # An interrupted append: keep the complete lines only.
            cut = raw.rfind(b"\n") + 1
            with open(self.csv, "r+b") as fh:
                fh.truncate(cut)
                fh.flush()
                os.fsync(fh.fileno())
            raw = raw[:cut]
        if not raw:
            write_atomic(self.csv, header)
            return
        if not raw.startswith(header):
            raise StoreError(
                f"{self.csv} does not start with the expected header; delete {self.folder} "
                "to start over"
            )
        good, bad = check_rows(raw, self.manifest)
        if bad:
            self._set_aside(header, good, bad)
        self._done = {(int(r["condition"]), int(r["trial"])) for r in good}

    def _set_aside(self, header: bytes, good: list[dict[str, str]], bad: list[BadRow]) -> None:
        """Move bad rows to trials.rejected.csv (line, reason, text) and keep the good ones."""
        rejected = self.folder / REJECTED
        old = _read(rejected) if rejected.is_file() else _line(["line", "reason", "text"])
        add = b"".join(
            _line([b.line, b.reason, b.text.decode("utf-8", "replace")[:1000]]) for b in bad
        )
        write_atomic(rejected, old + add)
        data = header + b"".join(_line([r[c] for c in self.columns]) for r in good)
        write_atomic(self.csv, data)
        self.repaired = (
            f"{self.csv}: set aside {len(bad)} row{'s' if len(bad) > 1 else ''} that "
            f"{'are' if len(bad) > 1 else 'is'} not rows of this run, in {rejected} "
            f"({_bad_lines(self.csv, bad, 3)}); their trials run again"
        )

    def done(self) -> set[tuple[int, int]]:
        """(condition, trial) pairs whose rows are in the file."""
        return set(self._done)

    def append(self, rows: list[dict[str, Any]]) -> None:
        """Add rows (each a mapping from column to value) in one write, then fsync."""
        fresh = [r for r in rows if (int(r["condition"]), int(r["trial"])) not in self._done]
        if not fresh:
            return
        data = b"".join(_line([r[c] for c in self.columns]) for r in fresh)
        fd = os.open(self.csv, os.O_WRONLY | os.O_APPEND)
        try:
            view = memoryview(data)
            while view:
                n = os.write(fd, view)
                view = view[n:]
            os.fsync(fd)
        except OSError as exc:
            raise StoreError(
                f"cannot write to {self.csv}: {exc.strerror or exc}; {len(self._done)} trials "
                "are saved there (run the same command again once there is room)"
            ) from None
        finally:
            os.close(fd)
        self._done.update((int(r["condition"]), int(r["trial"])) for r in fresh)

    def finish(self) -> None:
        """Rewrite trials.csv sorted by condition and trial (atomically)."""
        rows = read_rows(self.folder)
        rows.sort(key=lambda r: (int(r["condition"]), int(r["trial"])))
        data = _line(self.columns) + b"".join(_line([r[c] for c in self.columns]) for r in rows)
        try:
            write_atomic(self.csv, data)
        except SpecError as exc:
            raise StoreError(
                f"cannot sort {self.csv}: {exc.problems[0].message}; all {len(rows)} trials are "
                "saved there, unsorted"
            ) from None


def _line(values: list[Any]) -> bytes:
    """One CSV line of `values`, each through `csv_cell` (no text cell a formula), None empty."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(
        ["" if v is None else csv_cell(v) for v in values]
    )
    return buf.getvalue().encode("utf-8")


def _read(path: Path) -> bytes:
    try:
        return read_bytes(path, DATA_LIMIT, what=path.name)
    except SpecError as exc:
        raise StoreError(str(exc)) from None


_MANIFEST_KEYS = {"format": int, "trials": int, "columns": list, "conditions": list}


def read_manifest(folder: Path) -> dict[str, Any]:
    """The run.json of a results folder, checked to be one (StoreError if it is not)."""
    path = Path(folder) / MANIFEST
    if not path.is_file():
        raise StoreError(f"{folder} holds no experiment run (no {MANIFEST}); run one with --out")
    try:
        data = load_json(path, DOCUMENT_LIMIT, what=MANIFEST)
    except SpecError as exc:
        raise StoreError(f"{exc}; delete {folder} to start over") from None
    ok = isinstance(data, dict) and all(
        isinstance(data.get(k), t) and not isinstance(data.get(k), bool)
        for k, t in _MANIFEST_KEYS.items()
    )
    if ok:
        ok = (
            data["format"] == FORMAT
            and all(isinstance(c, str) for c in data["columns"])
            and all(
                isinstance(c, dict)
                and isinstance(c.get("index"), int)
                and isinstance(c.get("labels", {}), dict)
                for c in data["conditions"]
            )
        )
    if not ok:
        raise StoreError(
            f"{path} is not the description of an experiment run of this version (format "
            f"{FORMAT}); delete {folder} to start over"
        )
    why = _manifest_text(data)
    if why:
        raise StoreError(f"{path}: {why}; it was not written by 'pushpull experiment run'")
    return data


#: A factor's name, as an experiment file may give it (pushpull.experiment.spec.FactorSpec).
_FACTOR_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _manifest_text(data: dict[str, Any]) -> str:
    """Why the names of a run.json cannot be a run's (its factors', their labels, the
    experiment's name), or ''. An experiment file's names pass the same checks when it is
    read, so this refuses only a run.json written by hand: factor names become file names
    (sweep_FACTOR.png) and every name is written into the report."""
    factors = data.get("factors", {})
    if not isinstance(factors, dict) or not all(
        isinstance(labels, list) and all(isinstance(lb, str) for lb in labels)
        for labels in factors.values()
    ):
        return "'factors' is not a mapping of factor names to lists of labels"
    for name in factors:
        if not _FACTOR_NAME.fullmatch(name):
            return f"the factor name '{clip(name, 40)}' is not a name (letters, digits, _)"
    texts = [lb for labels in factors.values() for lb in labels]
    for c in data["conditions"]:
        texts += [str(k) for k in c.get("labels", {})]
        texts += [v for v in c.get("labels", {}).values() if isinstance(v, str)]
    texts += [*data["columns"], data.get("name", "")]
    if not isinstance(texts[-1], str):
        return "'name' is not a text"
    for text in texts:
        why = text_problem(text)
        if why:
            return f"a name {why}"
    return ""


def read_rows(folder: Path) -> list[dict[str, str]]:
    """The rows of trials.csv, each checked against run.json; StoreError naming bad lines.

    An incomplete last line (a run in progress, or stopped mid-write) is left out.
    """
    manifest = read_manifest(folder)
    path = Path(folder) / TRIALS
    if not path.is_file():
        raise StoreError(f"{folder} holds no {TRIALS}")
    raw = _read(path)
    raw = raw[: raw.rfind(b"\n") + 1]
    if not raw.startswith(_line(list(manifest["columns"]))):
        raise StoreError(f"{path}:1: the header is not the columns run.json names")
    good, bad = check_rows(raw, manifest)
    if bad:
        raise StoreError(
            f"{path} holds {len(bad)} line{'s' if len(bad) > 1 else ''} that "
            f"{'are' if len(bad) > 1 else 'is'} not rows of this run: {_bad_lines(path, bad)}. "
            "Run 'pushpull experiment run' again with the same arguments to set them aside "
            f"(in {REJECTED}) and run their trials again"
        )
    return good
