"""Runs as MCAP files, the log container Foxglove (and rosbag2) open, and back.

`write_mcap` writes one trial with the `mcap` library: the topics of pushpull/outputs/scene.py, one
message per topic per step, log and publish time t * step_seconds, and the run's `world`
block and title as the metadata record `pushpull` (so that `read_recording` can rebuild the trace
for `pushpull trace plot|animate run.mcap`). The file is written whole or not at all.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pushpull.errors import Problem, SpecError
from pushpull.outputs.scene import ROBOTS, VECTORS, Scene

if TYPE_CHECKING:
    from pushpull.outputs.trace import Trace
    from pushpull.views.style import Style

METADATA = "pushpull"
FORMAT = "1"


def _library() -> str:
    from importlib import metadata

    from pushpull import DISTRIBUTION

    try:
        return f"pushpull {metadata.version(DISTRIBUTION)}"
    except metadata.PackageNotFoundError:
        return "pushpull"


def mcap_bytes(trace: Trace, style: Style) -> tuple[bytes, int]:
    """The MCAP file of `trace` and its number of messages."""
    from mcap.writer import Writer

    scene = Scene(trace.world, style.palette(trace.role_states()), trace.vectors)
    buf = io.BytesIO()
    writer = Writer(buf)
    writer.start(profile="", library=_library())
    channels = {}
    for topic in scene.topics:
        schema_id = writer.register_schema(topic.schema_name, "jsonschema", topic.schema_bytes)
        channels[topic.topic] = writer.register_channel(topic.topic, "json", schema_id)
    meta: dict[str, str] = {
        "format": FORMAT,
        "world": json.dumps(trace.world),
        "title": trace.title,
    }
    if trace.vectors is not None:
        meta["vectors"] = json.dumps(_vectors_meta(trace.vectors))
    writer.add_metadata(METADATA, meta)
    count = 0
    v = trace.vectors
    for t in range(trace.n_steps):
        fired = None if trace.fired is None else trace.fired[t]
        step_vectors = None if v is None else (v.values[t], v.total[t])
        ns, messages = scene.messages(t, trace.pos[t], trace.state[t], fired, step_vectors)
        for name, msg in messages.items():
            data = json.dumps(msg, separators=(",", ":")).encode()
            writer.add_message(channels[name], log_time=ns, data=data, publish_time=ns, sequence=t)
            count += 1
    writer.finish()
    return buf.getvalue(), count


def write_mcap(trace: Trace, path: str | Path, style: Style) -> int:
    """Write `trace` to `path` (replacing it only once complete); the number of messages."""
    from pushpull.outputs.files import write_atomic

    data, count = mcap_bytes(trace, style)
    write_atomic(Path(path), data)
    return count


def check_mcap_path(path: str | Path, what: str = "--record") -> None:
    """Refuse, before a run, a recording path that is not FILE.mcap in an existing folder."""
    p = Path(path)
    if p.suffix.lower() != ".mcap":
        raise SpecError([Problem(str(p), 0, 0, f"{what} writes MCAP: name the file FILE.mcap")])
    if not p.parent.is_dir():
        raise SpecError([Problem(str(p), 0, 0, f"{what}: no folder {p.parent} to write it in")])
    if p.is_dir():
        raise SpecError([Problem(str(p), 0, 0, f"{what}: {p} is a folder, not a file")])


def _vectors_meta(v) -> dict[str, Any]:
    return {
        "agents": [int(a) for a in v.agents],
        "terms": [
            {
                "role": t.role,
                "assemblage": t.assemblage,
                "label": t.label,
                "behavior": t.behavior,
                "gain": t.gain,
            }
            for t in v.terms
        ],
        "assemblages": v.assemblages,
    }


def read_recording(path: str | Path) -> dict[str, Any]:
    """The trace in an MCAP file written by pushpull, as `Trace`'s fields (`Trace.load` reads
    a recording through this); problems are a located `SpecError`."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    from pushpull.outputs.vectors import Term, Vectors
    from pushpull.spec.reading import DATA_LIMIT, read_bytes

    name = str(path)

    def bad(message: str) -> SpecError:
        return SpecError([Problem(name, 0, 0, message)])

    raw = read_bytes(path, DATA_LIMIT, "the MCAP file")
    try:
        reader = make_reader(io.BytesIO(raw))
        meta = next((m.metadata for m in reader.iter_metadata() if m.name == METADATA), None)
        if meta is None:
            raise bad(
                "no 'pushpull' metadata: this MCAP file was not written by "
                "'pushpull mission run --record FILE.mcap'"
            )
        world = json.loads(meta["world"])
        rows: list[dict[str, Any]] = []
        vec_rows: list[dict[str, Any]] = []
        for _, channel, message in reader.iter_messages(topics=[ROBOTS.topic, VECTORS.topic]):
            (rows if channel.topic == ROBOTS.topic else vec_rows).append(json.loads(message.data))
    except SpecError:
        raise
    except (McapError, ValueError, KeyError, TypeError, EOFError, OSError) as exc:
        raise bad(
            f"not a readable MCAP file written by pushpull ({type(exc).__name__}: {exc})"
        ) from None
    if not rows:
        raise bad(f"no {ROBOTS.topic} messages: nothing to read a trace from")
    rows.sort(key=lambda m: m["step"])
    try:
        n = len(rows[0]["robots"])
        pos = np.array([[(r["x"], r["y"]) for r in m["robots"]] for m in rows], dtype=float)
        state = np.array([[r["state_index"] for r in m["robots"]] for m in rows], dtype=np.int64)
        fired = np.array(
            [
                [-1 if r["transition"] is None else r["transition"]["index"] for r in m["robots"]]
                for m in rows
            ],
            dtype=np.int64,
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise bad(f"a {ROBOTS.topic} message is not as pushpull writes it ({exc})") from None
    if pos.shape != (len(rows), n, 2):
        raise bad(f"the {ROBOTS.topic} messages do not all hold the same robots")
    vectors = None
    if "vectors" in meta and vec_rows:
        vm = json.loads(meta["vectors"])
        terms = [Term(**t) for t in vm["terms"]]
        agents = np.asarray(vm["agents"], dtype=np.int64)
        values = np.zeros((len(rows), len(agents), len(terms), 2), dtype=np.float32)
        total = np.zeros((len(rows), len(agents), 2), dtype=np.float32)
        column = {t.name: k for k, t in enumerate(terms)}
        for m in sorted(vec_rows, key=lambda m: m["step"]):
            for r, robot in enumerate(m["robots"]):
                total[m["step"], r] = (robot["total"]["x"], robot["total"]["y"])
                for term in robot["terms"]:
                    values[m["step"], r, column[term["name"]]] = (term["x"], term["y"])
        vectors = Vectors(agents, terms, values, total, vm["assemblages"])
    return {
        "world": world,
        "pos": pos,
        "state": state,
        "title": meta.get("title", ""),
        "vectors": vectors,
        "fired": fired,
    }
