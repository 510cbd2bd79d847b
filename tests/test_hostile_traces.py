"""Hostile run folders, recordings, run files and trigger windows.

Every case starts from one real run (`pushpull mission run missions/mark.yaml --steps 30 --out
DIR --record FILE.mcap`, made once for the module), damages one thing a file claims (a size, a
type, an index, a number, a string) and runs the command that reads it. Each must be refused
with exit status 2 and one located error (`FILE:LINE:COL: error: ...`, the line the CSV row or
0 in a binary file), no traceback, and before anything of the claimed size is allocated: the
cases run in this process are traced (tracemalloc, which numpy reports to) and must stay under
`PEAK`; the cases that claim terabytes run in a child process whose address space is limited
to `ADDRESS_LIMIT` (RLIMIT_AS), where an allocation of that size cannot succeed.
"""

from __future__ import annotations

import copy
import csv
import importlib
import io
import json
import os
import re
import shutil
import subprocess
import sys
import tracemalloc
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib.figure  # noqa: F401  (imported before any case is traced)
import mcap.reader
import mcap.writer
import numpy as np
import pytest
import zstandard
from hostile_names import HOSTILE_NAMES, REFUSED_NAMES

from pushpull.cli.main import main
from pushpull.outputs.scene import ROBOTS, VECTORS
from pushpull.spec import admission

ROOT = Path(__file__).resolve().parent.parent
MARK = ROOT / "missions/mark.yaml"
#: The most memory (bytes, as tracemalloc counts it) a refused case may have allocated.
PEAK = 48 * 2**20
#: The address space of the child that runs the cases claiming terabytes.
ADDRESS_LIMIT = 2 * 2**30
TERA = 10**12
#: The modules the commands import on their way (imported before the cases are traced).
TRACED = (
    "pushpull.cli.tracecompare",
    "pushpull.outputs.mcap",
    "pushpull.outputs.trace",
    "pushpull.views.animate",
    "pushpull.views.traceplot",
    "pushpull.views.replay",
    "pushpull.spec.compile",
    "mcap.stream_reader",
)
LOCATED = re.compile(r"^(?P<file>.+?):(?P<line>\d+):(?P<col>\d+): error: (?P<message>.*)$")


# --- the real run, and ways to damage it ---------------------------------------------------------


@pytest.fixture(scope="module")
def made(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("hostile-traces")
    argv = ["mission", "run", str(MARK), "--steps", "30", "--out", str(base / "run"),
            "--record", str(base / "run.mcap"), "--quiet"]  # fmt: skip
    assert main(argv) == 0
    for module in TRACED:  # imported before any case is traced: an import is not the case
        importlib.import_module(module)
    return base


@pytest.fixture
def run(made, tmp_path) -> Path:
    """A fresh copy of the run folder (summary.json, trace.csv, vectors.npz)."""
    folder = tmp_path / "run"
    shutil.copytree(made / "run", folder)
    (folder / "trajectories.png").unlink()
    return folder


def _summary(folder: Path) -> dict[str, Any]:
    return json.loads((folder / "summary.json").read_text())


def _write_summary(folder: Path, summary: dict[str, Any]) -> None:
    # ensure_ascii: control characters and lone surrogates are written as JSON escapes.
    (folder / "summary.json").write_text(json.dumps(summary, allow_nan=True))


def _edit_world(folder: Path, change: Callable[[dict], None]) -> None:
    s = _summary(folder)
    change(s["world"])
    _write_summary(folder, s)


def _rows(folder: Path) -> list[list[str]]:
    return list(csv.reader(io.StringIO((folder / "trace.csv").read_text())))


def _write_rows(folder: Path, rows: list[list[str]]) -> None:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    (folder / "trace.csv").write_text(buf.getvalue())


def _cell(row: int, col: int, value: str) -> Callable[[Path], None]:
    """Set a cell of data row `row` (0: the first after the header, at line 2)."""

    def change(folder: Path) -> None:
        rows = _rows(folder)
        rows[row + 1][col] = value
        _write_rows(folder, rows)

    return change


def _refused(capsys, argv: list[str], file: str | Path, line: int | None, needle: str):
    """Run `pushpull ARGV` traced; it must exit 2 with one located error in `file` at `line`
    (None: any line) that says `needle`, no traceback, and little memory allocated."""
    tracemalloc.start()
    try:
        code = main(argv)
    finally:
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    _, err = capsys.readouterr()
    _located(code, err, file, line, needle)
    assert peak < PEAK, f"{peak / 2**20:.0f} MiB allocated before the refusal"
    return err


def _located(code: int, err: str, file: str | Path, line: int | None, needle: str) -> None:
    assert "Traceback" not in err, err
    assert code == 2, (code, err)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    m = LOCATED.match(lines[0])
    assert m, err
    assert m["file"].endswith(str(file)) or str(file) in m["file"], (file, err)
    if line is not None:
        assert int(m["line"]) == line, (line, err)
    assert needle in m["message"], (needle, err)


def _plot(capsys, folder: Path, file: str, line: int | None, needle: str):
    out = folder.parent / "fig.png"
    err = _refused(
        capsys, ["trace", "plot", str(folder), "-o", str(out)], folder / file, line, needle
    )
    assert not out.exists()
    return err


# --- summary.json: the world block and the fields read ------------------------------------------


def _roles(**spans):
    def change(w: dict) -> None:
        w["roles"].update({k: v for k, v in spans.items()})

    return change


def _set(*path, value):
    def change(w: dict) -> None:
        target = w
        for p in path[:-1]:
            target = target[p]
        target[path[-1]] = value

    return change


WORLD_CASES = {
    "roles claim a terabot": (_roles(pusher=[5, TERA]), "claims 1,000,000,000,000 robots"),
    "a role's start is negative": (_roles(mark=[-1, 4]), "world.roles.mark[0]"),
    "a role's stop is a float": (_roles(mark=[0, 4.0]), "valid integer"),
    "a role's stop is a string": (_roles(mark=[0, "4"]), "valid integer"),
    "a role's stop is a bool": (_roles(mark=[0, True]), "valid integer"),
    "roles overlap": (_roles(shill=[3, 5]), "from where the role before it stops"),
    "roles leave a gap": (_roles(shill=[4, 5], pusher=[6, 7]), "from where the role before"),
    "a role runs backwards": (_roles(shill=[4, 3]), "world.roles.shill"),
    "a role of three numbers": (_roles(shill=[4, 5, 6]), "world.roles.shill"),
    "no robots at all": (_roles(mark=[0, 0], shill=[0, 0], pusher=[0, 0]), "has no robots"),
    "a role with no states": (_set("states", "pusher", value=[]), "world.states.pusher"),
    "a state named twice": (_set("states", "pusher", value=["Pause", "Pause"]), "twice"),
    "states of other roles": (_set("states", value={"mark": ["A"]}), "states must name"),
    "a state name is a number": (_set("states", "mark", 0, value=7), "valid string"),
    "bounds hold NaN": (_set("bounds", 2, value=float("nan")), "not a finite number"),
    "bounds hold Infinity": (_set("bounds", 3, value=float("inf")), "not a finite number"),
    "bounds are far beyond": (_set("bounds", 2, value=1e300), "less than or equal to"),
    "bounds are inverted": (_set("bounds", value=[240.0, 0.0, 0.0, 60.0]), "x0 < x1"),
    "bounds of three numbers": (_set("bounds", value=[0, 0, 240]), "world.bounds"),
    "bounds of text": (_set("bounds", value="0 0 240 60"), "world.bounds"),
    "a region's radius is text": (_set("regions", "goal", "radius", value="10"), "valid number"),
    "a region's radius is negative": (_set("regions", "goal", "radius", value=-1), "greater"),
    "a region's centre of three": (_set("regions", "goal", "center", value=[1, 2, 3]), "center"),
    "obstacles are a mapping": (_set("obstacles", value={"a": 1}), "world.obstacles"),
    "an obstacle at NaN": (
        _set("obstacles", value=[{"center": [float("nan"), 1.0], "radius": 1.0}]),
        "not a finite number",
    ),
    "a world key unknown": (_set("script", value="<script>"), "Extra inputs"),
    "a step is a year": (_set("step_seconds", value=3.2e7), "step_seconds"),
    "a transition between unknown states": (
        _set("transitions", "mark", 0, "from", value="Nowhere"),
        "not between states of mark",
    ),
    "a diagram edge to no node": (
        _set("fsa", "pusher", "edges", 0, "target", value="Nowhere"),
        "joins a node that is not one",
    ),
    "a diagram's initial node missing": (
        _set("fsa", "mark", "graph", "initial", value="Elsewhere"),
        "graph.initial",
    ),
    "a diagram node urges 'yes'": (_set("fsa", "mark", "nodes", 0, "urges", value="yes"), "bool"),
    "a diagram edge without priorities": (
        _set("fsa", "mark", "edges", 0, "priorities", value=[]),
        "as many transitions and priorities",
    ),
    "a diagram of a role not in the team": (
        lambda w: w["fsa"].update(ghost=w["fsa"]["mark"]),
        "a role not in 'roles'",
    ),
}


@pytest.mark.parametrize("case", WORLD_CASES)
def test_a_world_block_claiming_what_it_cannot_hold_is_refused(run, capsys, case):
    change, needle = WORLD_CASES[case]
    _edit_world(run, change)
    _plot(capsys, run, "summary.json", 1, needle)


def _summary_field(key: str, value: Any):
    def change(folder: Path) -> None:
        s = _summary(folder)
        s[key] = value
        _write_summary(folder, s)

    return change


SUMMARY_CASES = {
    "no world block": (lambda f: (f / "summary.json").write_text("{}"), "no 'world' block"),
    "a list, not an object": (lambda f: (f / "summary.json").write_text("[]"), "JSON object"),
    "the world is a list": (_summary_field("world", []), "no 'world' block"),
    "the seed is text": (_summary_field("seed", "1"), "seed: Input should be a valid integer"),
    "the trial is negative": (_summary_field("trial", -3), "trial"),
    "a terastep run": (_summary_field("steps", TERA), "trace.csv holds steps 0 to 30"),
    "a team of other sizes": (_summary_field("team", {"mark": 40}), "is not the robots of"),
    "the measure is nowhere": (_summary_field("measure_region", "nowhere"), "measure_region"),
    "the title clears the screen": (_summary_field("scenario", "\x1b[2J"), "control character"),
    "the library report is a number": (
        _summary_field("robotarium", {"library_report": 3}),
        "robotarium.library_report",
    ),
    "JSON nested to exhaustion": (
        lambda f: (f / "summary.json").write_text("[" * 100_000 + "]" * 100_000),
        "nests too deeply",
    ),
}


@pytest.mark.parametrize("case", SUMMARY_CASES)
def test_a_summary_with_wrong_types_or_sizes_is_refused(run, capsys, case):
    change, needle = SUMMARY_CASES[case]
    change(run)
    _plot(capsys, run, "summary.json", None, needle)


def _rename_state(name: str, in_rows: bool = True):
    """The shill's first state renamed to `name` in summary.json (and in every row)."""

    def change(folder: Path) -> None:
        s = _summary(folder)
        w = s["world"]
        w["states"]["shill"][0] = name
        del w["fsa"], w["transitions"]
        _write_summary(folder, s)
        (folder / "vectors.npz").unlink()
        if not in_rows:
            return  # a file no row could be written to (a lone surrogate is not UTF-8)
        rows = _rows(folder)
        for r in rows[1:]:
            if r[2] == "shill" and r[5] == "AnchoredWander":
                r[5] = name
        _write_rows(folder, rows)

    return change


@pytest.mark.parametrize("name", REFUSED_NAMES, ids=repr)
def test_a_name_no_file_may_hold_is_refused_in_summary_json(run, capsys, name):
    _rename_state(name, in_rows=False)(run)
    _plot(capsys, run, "summary.json", 1, "world.states.shill[0] holds")


@pytest.mark.parametrize("name", REFUSED_NAMES, ids=repr)
def test_a_name_no_file_may_hold_is_refused_as_a_region_key(run, capsys, name):
    _edit_world(run, lambda w: w["regions"].update({name: w["regions"].pop("start")}))
    _plot(capsys, run, "summary.json", 1, "a key of world.regions holds")


@pytest.mark.parametrize("name", HOSTILE_NAMES, ids=repr)
def test_valid_hostile_names_read_back_as_data(run, name):
    """Text every file may hold loads as it is: the checks refuse by class, not by look."""
    from pushpull.outputs.trace import Trace

    _rename_state(name)(run)
    trace = Trace.load(run)
    assert trace.world["states"]["shill"][0] == name
    assert trace.state_name(0, 4) == name


def test_a_run_of_hostile_names_is_drawn(run, tmp_path, capsys):
    """Every state and region named by a hostile name at once, drawn as a figure."""
    names = iter(n for n in HOSTILE_NAMES if n.strip() and len(n) < 60)
    s = _summary(run)
    w = s["world"]
    renamed = {(r, old): next(names) for r, states in w["states"].items() for old in states}
    w["states"] = {r: [renamed[r, old] for old in states] for r, states in w["states"].items()}
    w["regions"] = {k if k == "goal" else next(names): v for k, v in w["regions"].items()}
    del w["fsa"], w["transitions"]
    _write_summary(run, s)
    rows = _rows(run)
    for r in rows[1:]:
        r[5] = renamed[r[2], r[5]]
    _write_rows(run, rows)
    (run / "vectors.npz").unlink()
    assert main(["trace", "plot", str(run), "-o", str(tmp_path / "f.png")]) == 0
    capsys.readouterr()


# --- trace.csv --------------------------------------------------------------------------------


def _drop_column(folder: Path) -> None:
    _write_rows(folder, [r[:5] for r in _rows(folder)])


def _add_column(folder: Path) -> None:
    _write_rows(folder, [[*r, "x"] for r in _rows(folder)])


def _text(old: str, new: str):
    def change(folder: Path) -> None:
        p = folder / "trace.csv"
        p.write_text(p.read_text().replace(old, new, 1))

    return change


def _huge_cell(folder: Path) -> None:
    rows = _rows(folder)
    rows[3][5] = "S" * 200_000
    _write_rows(folder, rows)


CSV_CASES = {
    "a terastep row": (_cell(3, 0, str(TERA)), 5, "step 1,000,000,000,000 is beyond"),
    "a step past the rows": (_cell(3, 0, "31"), 5, "is beyond what the file holds"),
    "a negative step": (_cell(3, 0, "-5"), 5, "step -5 is negative"),
    "a step of 1.5": (_cell(3, 0, "1.5"), 5, "is not a whole number"),
    "a step of text": (_cell(3, 0, "three"), 5, "is not a whole number"),
    "a step in other digits": (_cell(3, 0, "\u0663"), 5, "is not a whole number"),
    "a step with a separator": (_cell(3, 0, "1_0"), 5, "is not a whole number"),
    "a teraagent": (_cell(3, 1, str(TERA)), 5, "is not in the team"),
    "an agent of 1e3": (_cell(3, 1, "1e3"), 5, "is not a whole number"),
    "x is NaN": (_cell(3, 3, "nan"), 5, "a coordinate is a finite number"),
    "y is infinite": (_cell(3, 4, "-inf"), 5, "a coordinate is a finite number"),
    "x is beyond": (_cell(3, 3, "1e300"), 5, "a coordinate is a finite number"),
    "x is empty": (_cell(3, 3, ""), 5, "could not convert"),
    "a role not the agent's": (_cell(3, 2, "pusher"), 5, "agent 3 is a mark, not a pusher"),
    "a state of no role": (_cell(3, 5, "\x1b[2J"), 5, "is not a state of mark"),
    "the header of another file": (_text("step,agent", "stp,agent"), 1, "the header must be"),
    "a column missing": (_drop_column, 1, "the header must be"),
    "a column more": (_add_column, 1, "the header must be"),
    "a second row for one agent": (_cell(3, 1, "2"), 5, "a second row for agent 2"),
    "an unclosed quote": (_text("\n0,3,mark", '\n"0,3,mark'), None, "not a CSV row"),
    "a quote inside a cell": (_text("\n0,3,mark", '\n0,3,m"ark'), 5, "agent 3 is a mark, not"),
    "a cell past the CSV limit": (_huge_cell, None, "not a CSV row"),
}


@pytest.mark.parametrize("case", CSV_CASES)
def test_a_trace_csv_row_claiming_what_it_cannot_be_is_refused_at_its_line(run, capsys, case):
    change, line, needle = CSV_CASES[case]
    change(run)
    _plot(capsys, run, "trace.csv", line, needle)


def test_a_missing_row_is_refused(run, capsys):
    rows = _rows(run)
    _write_rows(run, rows[:10] + rows[11:])
    _plot(capsys, run, "trace.csv", 0, "no row for agent 3 at step 1")


def test_robots_the_rows_cannot_hold_are_refused_before_a_list_of_them(run, capsys):
    _edit_world(run, _roles(pusher=[5, 10**8]))
    _plot(capsys, run, "summary.json", 1, "claims 100,000,000 robots")


def test_a_trace_too_big_for_free_memory_is_refused_with_the_estimate(run, capsys, monkeypatch):
    monkeypatch.setattr(admission, "free_memory", lambda: 10_000)
    _plot(capsys, run, "trace.csv", 0, "needs about")


# --- vectors.npz ----------------------------------------------------------------------------------


def _npz_arrays(folder: Path) -> dict[str, np.ndarray]:
    with np.load(folder / "vectors.npz", allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _npy(array: np.ndarray | None = None, header: dict | None = None, data: bytes = b"") -> bytes:
    """An .npy file: `array` as numpy writes it, or a `header` of our own over `data`."""
    buf = io.BytesIO()
    if header is None:
        np.lib.format.write_array(buf, np.asanyarray(array), allow_pickle=True)
    else:
        np.lib.format.write_array_header_1_0(buf, header)
        buf.write(data)
    return buf.getvalue()


def _write_npz(folder: Path, members: dict[str, bytes]) -> None:
    with zipfile.ZipFile(folder / "vectors.npz", "w", zipfile.ZIP_DEFLATED) as z:
        for k, data in members.items():
            z.writestr(f"{k}.npy", data)


def _vectors(**change: Any):
    """vectors.npz with some arrays replaced (an ndarray, or the bytes of an .npy file)."""

    def apply(folder: Path) -> None:
        arrays = _npz_arrays(folder)
        members = {k: _npy(v) for k, v in arrays.items()}
        for k, v in change.items():
            if v is None:
                members.pop(k)
            else:
                members[k] = v if isinstance(v, bytes) else _npy(v)
        _write_npz(folder, members)

    return apply


def _meta(change: Callable[[dict], None]):
    def apply(folder: Path) -> None:
        meta = json.loads(str(_npz_arrays(folder)["meta"]))
        change(meta)
        _vectors(meta=np.array(json.dumps(meta, allow_nan=True)))(folder)

    return apply


def _claim(key: str, descr: str, shape: tuple):
    """An array whose header claims `shape` of `descr` over a few bytes of data."""
    header = {"descr": descr, "fortran_order": False, "shape": shape}
    return _vectors(**{key: _npy(header=header, data=b"\0" * 64)})


def _many_members(folder: Path) -> None:
    members = {k: _npy(v) for k, v in _npz_arrays(folder).items()}
    members.update({f"extra{k}": b"" for k in range(40)})
    _write_npz(folder, members)


def _with_values(fn: Callable[[np.ndarray], np.ndarray]):
    def apply(folder: Path) -> None:
        _vectors(values=fn(_npz_arrays(folder)["values"]))(folder)

    return apply


def _nan(v: np.ndarray) -> np.ndarray:
    v = v.copy()
    v[3, 1, 2, 0] = np.nan
    return v


VECTOR_CASES = {
    "values claim a terastep": (_claim("values", "<f4", (TERA, 6, 18, 2)), "values has shape"),
    "total claims a terastep": (_claim("total", "<f4", (TERA, 6, 2)), "total has shape"),
    "agents claim a terabot": (_claim("agents", "<i8", (TERA,)), "agents lists"),
    "meta claims a gigatext": (_claim("meta", "<U500000000", ()), "a text of 500,000,000"),
    "meta claims a text numpy cannot make": (_claim("meta", "<U1000000000", ()), "valid dtype"),
    "agents are pickled objects": (
        _vectors(agents=np.array([object()] * 6, dtype=object)),
        "holds object",
    ),
    "agents are floats": (_vectors(agents=np.arange(6, dtype=float)), "agents holds float64"),
    "agents out of the team": (_vectors(agents=np.array([0, 1, 2, 3, 4, 99])), "distinct robot"),
    "agents twice": (_vectors(agents=np.array([0, 1, 2, 3, 4, 4])), "distinct robot numbers"),
    "values are complex": (_with_values(lambda v: v.astype(np.complex64)), "holds complex64"),
    "values are structured": (
        _with_values(lambda v: np.zeros(v.shape, dtype=[("a", "<f4")])),
        "values holds",
    ),
    "values hold NaN": (_with_values(_nan), "must be finite numbers"),
    "values of another run": (_with_values(lambda v: v[:20]), "values has shape"),
    "no total": (_vectors(total=None), "no total array"),
    "meta of another format": (_meta(lambda m: m.update(format=2)), "format 2"),
    "meta not JSON": (_vectors(meta=np.array("{not json")), "not JSON"),
    "meta nested to exhaustion": (
        _vectors(meta=np.array("[" * 100_000 + "]" * 100_000)),
        "nests too deeply",
    ),
    "a gain of text": (_meta(lambda m: m["terms"][0].update(gain="1")), "gain"),
    "a gain of NaN": (_meta(lambda m: m["terms"][0].update(gain=float("nan"))), "finite"),
    "a term of no role": (_meta(lambda m: m["terms"][0].update(role="ghost")), "term ghost."),
    "a label with a lone surrogate": (
        _meta(lambda m: m["terms"][0].update(label="\ud800")),
        "lone surrogate",
    ),
    "assemblages of other states": (
        _meta(lambda m: m["assemblages"]["mark"].pop("FollowShill")),
        "other states for role mark",
    ),
    "a directory of many entries": (_many_members, "directory lists more"),
    "not a zip archive": (lambda f: (f / "vectors.npz").write_bytes(b"PK\x03\x04" * 8), "zip"),
}


@pytest.mark.parametrize("case", VECTOR_CASES)
def test_a_vectors_file_claiming_what_it_does_not_hold_is_refused(run, capsys, case):
    change, needle = VECTOR_CASES[case]
    change(run)
    _plot(capsys, run, "vectors.npz", 0, needle)


# --- MCAP recordings -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def recording(made) -> tuple[dict[str, str], list[dict], list[dict]]:
    """The real recording's metadata and its /robots and /vectors messages, as JSON data."""
    with open(made / "run.mcap", "rb") as fh:
        reader = mcap.reader.make_reader(fh)
        meta = next(m.metadata for m in reader.iter_metadata() if m.name == "pushpull")
        msgs: dict[str, list] = {ROBOTS.topic: [], VECTORS.topic: []}
        for _, channel, message in reader.iter_messages(topics=list(msgs)):
            msgs[channel.topic].append(json.loads(message.data))
    return dict(meta), msgs[ROBOTS.topic], msgs[VECTORS.topic]


def _write_mcap(path: Path, meta: dict[str, str], robots: list, vectors: list = ()) -> Path:
    with open(path, "wb") as fh:
        w = mcap.writer.Writer(fh)
        w.start()
        channels = {}
        for topic in (ROBOTS, VECTORS):
            sid = w.register_schema(topic.schema_name, "jsonschema", topic.schema_bytes)
            channels[topic.topic] = w.register_channel(topic.topic, "json", sid)
        w.add_metadata("pushpull", meta)
        for topic, msgs in ((ROBOTS.topic, robots), (VECTORS.topic, vectors)):
            for k, m in enumerate(msgs):
                data = json.dumps(m, allow_nan=True).encode()
                w.add_message(channels[topic], log_time=k, data=data, publish_time=k, sequence=k)
        w.finish()
    return path


def _meta_world(change: Callable[[dict], None]):
    def apply(meta, robots, vectors):
        world = json.loads(meta["world"])
        change(world)
        meta["world"] = json.dumps(world, allow_nan=True)

    return apply


def _robot(step: int, index: int, **change):
    def apply(meta, robots, vectors):
        robots[step]["robots"][index].update(change)

    return apply


def _raw_chunk(path: Path, meta: dict[str, str], claimed: int, data: bytes, kind: str) -> None:
    """A recording whose one chunk says it holds `claimed` bytes and holds `data`."""
    from mcap.data_stream import RecordBuilder
    from mcap.records import Chunk, DataEnd, Footer, Header, Metadata

    b = RecordBuilder()
    b.write(mcap.writer.MCAP0_MAGIC)
    Header(profile="", library="hostile").write(b)
    Metadata(name="pushpull", metadata=meta).write(b)
    Chunk(
        compression=kind,
        data=data,
        message_start_time=0,
        message_end_time=0,
        uncompressed_crc=0,
        uncompressed_size=claimed,
    ).write(b)
    DataEnd(data_section_crc=0).write(b)
    Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(b)
    b.write(mcap.writer.MCAP0_MAGIC)
    path.write_bytes(b.end())


MCAP_CASES = {
    "the world claims a terabot": (_meta_world(_roles(pusher=[5, TERA])), "needs about"),
    "the world claims one robot more": (_meta_world(_roles(pusher=[5, 7])), "holds 6 robots"),
    "the world is not JSON": (lambda m, r, v: m.update(world="{"), "not JSON"),
    "the world nests to exhaustion": (
        lambda m, r, v: m.update(world="[" * 100_000 + "]" * 100_000),
        "nests too deeply",
    ),
    "the world's bounds are NaN": (_meta_world(_set("bounds", 0, value=float("nan"))), "finite"),
    "no format": (lambda m, r, v: m.pop("format"), "not of format 1"),
    "a title that sets the window's": (lambda m, r, v: m.update(title="\x1b]0;x\x07"), "control"),
    "a terastep message": (lambda m, r, v: r[3].update(step=TERA), "is step 1,000,000,000,000"),
    "two messages of one step": (lambda m, r, v: r[3].update(step=2), "is step 2"),
    "a negative step": (lambda m, r, v: r[3].update(step=-1), "step"),
    "a robot at NaN": (_robot(3, 1, x=float("nan")), "finite number"),
    "a robot beyond": (_robot(3, 1, y=1e300), "less than or equal to"),
    "a robot's x of text": (_robot(3, 1, x="1.0"), "valid number"),
    "a state index out of its role": (_robot(3, 5, state_index=9), "is not a state of pusher"),
    "a state index of 1.0": (_robot(3, 5, state_index=1.0), "valid integer"),
    "a transition out of its role": (
        _robot(3, 5, transition={"index": 7}),
        "is not a transition of pusher",
    ),
    "a robot missing": (lambda m, r, v: r[3]["robots"].pop(), "holds 5 robots"),
    "vectors of a robot out of the team": (
        lambda m, r, v: m.update(vectors=json.dumps({**json.loads(m["vectors"]), "agents": [99]})),
        "distinct robot numbers below 6",
    ),
    "vectors of an unknown term": (
        lambda m, r, v: v[2]["robots"][0]["terms"][0].update(name="mark.X.y"),
        "has no term",
    ),
    "vectors of a terastep": (lambda m, r, v: v[2].update(step=TERA), "is not one of the 31"),
    "vectors metadata of wrong types": (
        lambda m, r, v: m.update(vectors=json.dumps({"agents": "all"})),
        "vectors.agents",
    ),
}


@pytest.mark.parametrize("case", MCAP_CASES)
def test_a_recording_claiming_what_it_does_not_hold_is_refused(
    recording, tmp_path, capsys, monkeypatch, case
):
    monkeypatch.setattr(admission, "free_memory", lambda: 2**30)
    meta, robots, vectors = copy.deepcopy(recording)
    change, needle = MCAP_CASES[case]
    change(meta, robots, vectors)
    path = _write_mcap(tmp_path / "run.mcap", meta, robots, vectors)
    out = tmp_path / "f.png"
    _refused(capsys, ["trace", "plot", str(path), "-o", str(out)], path, 0, needle)
    assert not out.exists()


def test_the_rewritten_recording_itself_reads_back(recording, tmp_path, capsys):
    """The cases' files differ from a good one only by their damage."""
    path = _write_mcap(tmp_path / "run.mcap", *copy.deepcopy(recording))
    assert main(["trace", "plot", str(path), "-o", str(tmp_path / "f.png")]) == 0
    capsys.readouterr()


@pytest.mark.parametrize(
    ("claimed", "kind", "needle"),
    [
        (TERA, "zstd", "a chunk says it holds 1,000,000,000,000 bytes"),
        (100, "zstd", "a chunk says it holds 100 bytes and holds 101 or more"),
        (100, "lz4", "a chunk says it holds 100 bytes and holds 101 or more"),
        (100, "brotli", "a chunk compressed with 'brotli'"),
        (100, "zstd-but-not", "compressed with"),
    ],
)
def test_a_chunk_is_decompressed_to_no_more_than_it_says(
    recording, tmp_path, capsys, claimed, kind, needle
):
    meta = recording[0]
    if kind == "lz4":
        import lz4.frame

        data = lz4.frame.compress(b"\0" * 2**20)
    else:
        data = zstandard.ZstdCompressor().compress(b"\0" * 2**20)
    path = tmp_path / "bomb.mcap"
    _raw_chunk(path, meta, claimed, data, kind)
    _refused(capsys, ["trace", "plot", str(path), "-o", str(tmp_path / "f.png")], path, 0, needle)


# --- pushpull_run.json (an exported script's record) -----------------------------------------------


@pytest.fixture(scope="module")
def run_file(made) -> dict[str, Any]:
    """The run as an exported Robotarium script writes it."""
    from pushpull.outputs.trace import Trace

    trace = Trace.load(made / "run")
    poses = np.concatenate([trace.pos, np.zeros((*trace.pos.shape[:2], 1))], axis=2)
    return {
        "format": "pushpull-robotarium-run",
        "version": 1,
        "world": _summary(made / "run")["world"],
        "measure": {"role": "mark", "region": "goal"},
        "library": {"version": "2.1.0", "generation": "2.x"},
        "poses": poses.tolist(),
        "states": trace.state.tolist(),
        "library_report": ["No errors in your simulation!"],
        "startup_iterations": 0,
    }


def _first_pose(value):
    def change(d):
        d["poses"][0][0][0] = value

    return change


RUN_FILE_CASES = {
    "the world claims a terabot": (
        lambda d: d["world"]["roles"].update(pusher=[5, TERA]),
        "'poses' must be a T x 1000000000000 x 3 array",
    ),
    "a pose of a bool": (_first_pose(True), "'poses' must be a T x 6 x 3"),
    "a pose of text numpy reads": (_first_pose("1.5"), "'poses' must be a T x 6 x 3"),
    "a pose of NaN": (_first_pose(float("nan")), "not a finite number"),
    "a pose beyond": (_first_pose(1e300), "not a finite number"),
    "ragged poses": (lambda d: d["poses"][3].pop(), "'poses' must be a T x 6 x 3"),
    "a state of 1.5": (lambda d: d["states"][2].__setitem__(1, 1.5), "whole numbers"),
    "a state out of its role": (lambda d: d["states"][2].__setitem__(5, 3), "states[2][5]"),
    "a negative state": (lambda d: d["states"][2].__setitem__(0, -1), "states[2][0]"),
    "states of other steps": (lambda d: d["states"].pop(), "'states' must be a 31 x 6"),
    "a measure of a lone surrogate": (
        lambda d: d["measure"].update(role="\ud800"),
        "measure.role holds a lone surrogate",
    ),
    "a measure of a number": (lambda d: d["measure"].update(role=3), "name a role and a region"),
    "a report that clears the screen": (
        lambda d: d["library_report"].append("\x1b[2J"),
        "library_report[1] holds a control character",
    ),
    "a library of text": (lambda d: d.update(library="2.1.0"), "'library' must be dict"),
    "a library version of a list": (
        lambda d: d["library"].update(version=[1]),
        "'library' must hold its version",
    ),
    "start-up iterations of text": (
        lambda d: d.update(startup_iterations="many"),
        "'startup_iterations' must be int",
    ),
    "a newer version": (lambda d: d.update(version=2), "newer pushpull"),
    "a world of NaN bounds": (
        lambda d: d["world"]["bounds"].__setitem__(0, float("nan")),
        "not a finite number",
    ),
    "a world of overlapping roles": (
        lambda d: d["world"]["roles"].update(shill=[3, 5]),
        "from where the role before it stops",
    ),
}


@pytest.mark.parametrize("case", RUN_FILE_CASES)
def test_a_robotarium_run_file_claiming_what_it_does_not_hold_is_refused(
    made, run_file, tmp_path, capsys, case
):
    data = copy.deepcopy(run_file)
    change, needle = RUN_FILE_CASES[case]
    change(data)
    path = tmp_path / "pushpull_run.json"
    path.write_text(json.dumps(data, allow_nan=True))
    out = tmp_path / "c.png"
    argv = ["trace", "compare", str(made / "run"), str(path), "-o", str(out)]
    _refused(capsys, argv, "pushpull_run.json", 1, needle)
    assert not out.exists()


def test_the_run_file_itself_compares(made, run_file, tmp_path, capsys):
    path = tmp_path / "pushpull_run.json"
    path.write_text(json.dumps(run_file))
    out = tmp_path / "c.png"
    assert main(["trace", "compare", str(made / "run"), str(path), "-o", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["max_error"] == 0.0


def test_a_run_folder_measuring_nowhere_is_refused_by_compare(run, tmp_path, capsys):
    s = _summary(run)
    s["measure_role"] = "ghost"
    _write_summary(run, s)
    argv = ["trace", "compare", str(run), str(run), "-o", str(tmp_path / "c.png")]
    _refused(capsys, argv, "summary.json", 1, "measure_role 'ghost' is not a role")


# --- trigger and behaviour windows -------------------------------------------------------------------


@pytest.fixture
def project(tmp_path: Path) -> Path:
    for d in ("missions", "assemblages", "scenarios"):
        shutil.copytree(ROOT / d, tmp_path / d)
    return tmp_path


def _window(project: Path, when: str) -> tuple[Path, int]:
    """The pusher's first transition made `when`; the mission's path and that line."""
    path = project / "missions/pusher.yaml"
    text = path.read_text()
    old = "    when: {after: {steps: 50}}"
    assert old in text
    path.write_text(text.replace(old, f"    when: {when}"))
    line = text[: text.index(old)].count("\n") + 1
    return path, line


@pytest.mark.parametrize(
    ("when", "needle"),
    [
        ("{moved_less: {distance: 0.1, steps: 1000000000}}", "less than or equal to 1000000"),
        (
            "{all_of: [{moved_less: {distance: 0.1, steps: 1000000000}}, {after: {steps: 5}}]}",
            "steps: Input should be less than or equal to 1000000",
        ),
        ("{not: {moved_less: {distance: 0.1, steps: 9223372036854775807}}}", "too large"),
        ("{moved_less: {distance: 0.1, steps: 1.0e6}}", "steps"),
        ("{moved_less: {distance: 0.1, steps: '1000'}}", "steps"),
        ("{moved_less: {distance: 0.1, steps: -1}}", "greater than or equal to 1"),
    ],
)
def test_a_window_of_a_billion_steps_is_refused_at_its_line(project, capsys, when, needle):
    path, line = _window(project, when)
    argv = ["mission", "run", str(project / "missions/mark.yaml"), "--steps", "5"]
    _refused(capsys, argv, path, line, needle)


def test_a_window_too_big_for_memory_is_refused_with_the_estimate_at_its_line(
    project, capsys, monkeypatch
):
    path, line = _window(project, "{moved_less: {distance: 0.1, steps: 1000000}}")
    monkeypatch.setattr(admission, "free_memory", lambda: 20_000_000)  # 20 MB: the window is 24
    argv = ["mission", "run", str(project / "missions/mark.yaml"), "--steps", "5"]
    err = _refused(capsys, argv, path, line, "moved_less.steps history 24.0 MB")
    assert "A shorter window (moved_less.steps) keeps less" in err


def test_the_estimate_counts_every_robot_and_trial_of_a_window(project):
    from pushpull.spec.models import load_scenario

    _window(project, "{moved_less: {distance: 0.1, steps: 1000}}")
    sc = load_scenario(project / "scenarios/default.yaml")
    one = admission.estimate_run(sc, batch=1, steps=10).parts["moved_less.steps history"]
    ten = admission.estimate_run(sc, batch=10, steps=10).parts["moved_less.steps history"]
    assert one == 1000 * (16 * 1 + 8)  # one pusher: a position and a slot per step
    assert ten == 1000 * (16 * 10 + 8)


# --- the cases that claim terabytes, in an address space that cannot hold them -------------------

HUGE: dict[str, Callable[[Path, Path, dict], list[str]]] = {}


def _huge(name: str):
    def register(fn):
        HUGE[name] = fn
        return fn

    return register


@_huge("summary.json claims a terabot")
def _(folder: Path, made: Path, files: dict) -> list[str]:
    _edit_world(folder, _roles(pusher=[5, TERA]))
    return ["trace", "plot", str(folder), "-o", str(folder / "f.png")]


@_huge("trace.csv has a terastep row")
def _(folder, made, files):
    _cell(3, 0, str(TERA))(folder)
    return ["trace", "animate", str(folder), "-o", str(folder / "a.gif"), "--quiet"]


@_huge("vectors.npz claims a terastep")
def _(folder, made, files):
    _claim("values", "<f8", (TERA, 6, 18, 2))(folder)
    return ["trace", "plot", str(folder), "-o", str(folder / "f.png")]


@_huge("vectors.npz claims a gigatext")
def _(folder, made, files):
    _claim("meta", "<U500000000", ())(folder)
    return ["trace", "plot", str(folder), "-o", str(folder / "f.png")]


@_huge("an MCAP world claims a terabot")
def _(folder, made, files):
    meta, robots, vectors = copy.deepcopy(files["recording"])
    _meta_world(_roles(pusher=[5, TERA]))(meta, robots, vectors)
    path = _write_mcap(folder / "run.mcap", meta, robots, vectors)
    return ["trace", "plot", str(path), "-o", str(folder / "f.png")]


@_huge("an MCAP chunk is a bomb of 4 GiB")
def _(folder, made, files):
    out = io.BytesIO()
    with zstandard.ZstdCompressor().stream_writer(out, closefd=False) as w:
        for _ in range(4096):
            w.write(b"\0" * 2**20)
    _raw_chunk(folder / "bomb.mcap", files["recording"][0], 1000, out.getvalue(), "zstd")
    return ["trace", "plot", str(folder / "bomb.mcap"), "-o", str(folder / "f.png")]


@_huge("pushpull_run.json claims a terabot")
def _(folder, made, files):
    data = copy.deepcopy(files["run_file"])
    data["world"]["roles"]["pusher"] = [5, TERA]
    (folder / "pushpull_run.json").write_text(json.dumps(data))
    return ["trace", "compare", str(made / "run"), str(folder / "pushpull_run.json"),
            "-o", str(folder / "c.png")]  # fmt: skip


@_huge("a moved_less window of a billion steps")
def _(folder, made, files):
    for d in ("missions", "assemblages", "scenarios"):
        shutil.copytree(ROOT / d, folder / d)
    _window(folder, "{moved_less: {distance: 0.1, steps: 1000000000}}")
    return ["mission", "run", str(folder / "missions/mark.yaml"), "--steps", "5"]


@_huge("a moved_less window of a million steps of 6000 robots")
def _(folder, made, files):
    for d in ("missions", "assemblages", "scenarios"):
        shutil.copytree(ROOT / d, folder / d)
    _window(folder, "{moved_less: {distance: 0.1, steps: 1000000}}")
    sc = folder / "scenarios/default.yaml"
    sc.write_text(sc.read_text().replace("count: 1\n", "count: 3000\n"))
    return ["mission", "run", str(folder / "missions/mark.yaml"), "--steps", "5"]


CHILD = """
import contextlib, io, json, resource, sys
resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
from pushpull.cli.main import main
out = {{}}
for name, argv in json.loads(sys.argv[1]).items():
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except BaseException as exc:  # what the case must not do: reported, not hidden
            import traceback
            code = "Traceback " + type(exc).__name__ + ": " + "".join(traceback.format_exc())
    out[name] = [code, err.getvalue()]
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def huge_results(made, recording, run_file, tmp_path_factory) -> dict[str, tuple[Any, str]]:
    """Every HUGE case run in one child process under RLIMIT_AS."""
    base = tmp_path_factory.mktemp("huge")
    files = {"recording": recording, "run_file": run_file}
    cases = {}
    for k, (name, make) in enumerate(HUGE.items()):
        folder = base / f"case{k}"
        shutil.copytree(made / "run", folder)
        cases[name] = make(folder, made, files)
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(p for p in sys.path if p),
        "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
        "NUMBA_NUM_THREADS": "1",
    }
    done = subprocess.run(
        [sys.executable, "-c", CHILD.format(limit=ADDRESS_LIMIT), json.dumps(cases)],
        capture_output=True,
        text=True,
        env=env,
        cwd=base,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.splitlines()[-1])


HUGE_NEEDLES = {
    "summary.json claims a terabot": ("summary.json", 1, "claims 1,000,000,000,000 robots"),
    "trace.csv has a terastep row": ("trace.csv", 5, "is beyond what the file holds"),
    "vectors.npz claims a terastep": ("vectors.npz", 0, "values has shape"),
    "vectors.npz claims a gigatext": ("vectors.npz", 0, "a text of 500,000,000 characters"),
    "an MCAP world claims a terabot": ("run.mcap", 0, "needs about"),
    "an MCAP chunk is a bomb of 4 GiB": ("bomb.mcap", 0, "says it holds 1,000 bytes"),
    "pushpull_run.json claims a terabot": ("pushpull_run.json", 1, "T x 1000000000000 x 3"),
    "a moved_less window of a billion steps": ("pusher.yaml", 17, "less than or equal to"),
    "a moved_less window of a million steps of 6000 robots": (
        "pusher.yaml",
        17,
        "moved_less.steps history 48.0 GB",
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", HUGE)
def test_a_claim_of_terabytes_is_refused_in_an_address_space_of_two_gib(huge_results, case):
    code, err = huge_results[case]
    file, line, needle = HUGE_NEEDLES[case]
    _located(code, err, file, line, needle)
