"""Runs as MCAP files, the log container Foxglove (and rosbag2) open, and back.

`write_mcap` writes one trial with the `mcap` library: the topics of pushpull/outputs/scene.py, one
message per topic per step, log and publish time t * step_seconds, and the run's `world`
block and title as the metadata record `pushpull` (so that `read_recording` can rebuild the trace
for `pushpull trace plot|animate run.mcap`). The file is written whole or not at all.
"""

from __future__ import annotations

import io
import json
import struct
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictFloat,
    StrictInt,
    StrictStr,
    ValidationError,
)

from pushpull.errors import Problem, SpecError
from pushpull.escaping import printable
from pushpull.outputs.scene import ROBOTS, VECTORS, Scene
from pushpull.spec.admission import COORD_LIMIT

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
    a recording through this); problems are a located `SpecError`.

    Nothing the file claims is taken on trust: every chunk is decompressed to at most the size
    it states and the file's data at most to `DATA_LIMIT` in all; the `world` metadata is checked
    whole (`pushpull.spec.admission.check_world`); each message's step, positions, state and
    transition indices are checked against that world and the messages the file holds; and the
    arrays are admitted against free memory before they are made.
    """
    from pushpull.spec.admission import (
        admit,
        agent_roles,
        check_values,
        check_world,
        estimate_trace,
        n_agents,
        parse_json,
    )
    from pushpull.spec.reading import DATA_LIMIT, read_bytes

    name = str(path)

    def bad(message: str) -> SpecError:
        return SpecError([Problem(name, 0, 0, message)])

    raw = read_bytes(path, DATA_LIMIT, "the MCAP file")
    meta, robots, vec_msgs = _scan(raw, name, DATA_LIMIT)
    if meta is None:
        raise bad(
            "no 'pushpull' metadata: this MCAP file was not written by "
            "'pushpull mission run --record FILE.mcap'"
        )
    check_values(meta, name, ("metadata",), line=0)
    if meta.get("format") != FORMAT or "world" not in meta:
        raise bad(
            f"its 'pushpull' metadata is not of format {FORMAT} with a world: record the run "
            "again with this version of 'pushpull mission run --record FILE.mcap'"
        )
    world = check_world(parse_json(meta["world"], name, "the world metadata"), name, line=0)
    title = meta.get("title", "")
    if not robots:
        raise bad(f"no {ROBOTS.topic} messages: nothing to read a trace from")
    n, t_count = n_agents(world), len(robots)
    admit(
        estimate_trace(t_count * n, text_bytes=len(raw)),
        Problem(name, 0, 0, ""),
        f"reading {name} ({t_count:,} steps of {n:,} robots)",
        "Read it where more memory is free, or record a shorter run.",
    )
    role_of = agent_roles(world)
    n_states = np.array([len(world["states"][r]) for r in role_of], dtype=np.int64)
    transitions = world.get("transitions")
    n_fired = (
        None
        if transitions is None
        else np.array([len(transitions.get(r, [])) for r in role_of], dtype=np.int64)
    )
    pos = np.zeros((t_count, n, 2))
    state = np.zeros((t_count, n), dtype=np.int64)
    fired = np.full((t_count, n), -1, dtype=np.int64)
    seen = np.zeros(t_count, dtype=bool)
    for k, data in enumerate(robots):
        where = f"{ROBOTS.topic} message {k}"
        m = _message(_RobotsMessage, data, name, where)
        if m.step >= t_count or seen[m.step]:
            raise bad(
                f"{where} is step {m.step:,}: the file's {t_count:,} {ROBOTS.topic} messages are "
                f"steps 0 to {t_count - 1:,}, one each"
            )
        if len(m.robots) != n:
            raise bad(f"{where} holds {len(m.robots):,} robots; its world has {n:,}")
        seen[m.step] = True
        t = m.step
        pos[t] = [(r.x, r.y) for r in m.robots]
        state[t] = [r.state_index for r in m.robots]
        fired[t] = [-1 if r.transition is None else r.transition.index for r in m.robots]
        wrong = np.flatnonzero(state[t] >= n_states)
        if len(wrong):
            i = int(wrong[0])
            raise bad(
                f"{where}: robot {i}'s state_index {state[t, i]} is not a state of {role_of[i]}"
            )
        if n_fired is not None:
            wrong = np.flatnonzero(fired[t] >= n_fired)
            if len(wrong):
                i = int(wrong[0])
                raise bad(
                    f"{where}: robot {i}'s transition {fired[t, i]} is not a transition of "
                    f"{role_of[i]}"
                )
    vectors = None
    if "vectors" in meta and vec_msgs:
        vectors = _read_vectors(meta["vectors"], vec_msgs, world, t_count, name)
    return {
        "world": world,
        "pos": pos,
        "state": state,
        "title": title,
        "vectors": vectors,
        "fired": fired,
    }


def _scan(raw: bytes, name: str, budget: int) -> tuple[dict[str, str] | None, list, list]:
    """The 'pushpull' metadata and the payloads of the /robots and /vectors messages, read
    record by record; each chunk is decompressed to at most the size it states, and all of
    them to at most `budget` bytes."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Chunk, Message, Metadata
    from mcap.stream_reader import StreamReader, breakup_chunk

    meta: dict[str, str] | None = None
    topics: dict[int, str] = {}
    kept: dict[str, list[bytes]] = {ROBOTS.topic: [], VECTORS.topic: []}
    left = budget

    def bad(message: str) -> SpecError:
        return SpecError([Problem(name, 0, 0, message)])

    try:
        reader = StreamReader(io.BytesIO(raw), emit_chunks=True, record_size_limit=len(raw))
        for record in reader.records:
            inner: list = [record]
            if isinstance(record, Chunk):
                if record.uncompressed_size > left:
                    raise bad(
                        f"a chunk says it holds {record.uncompressed_size:,} bytes: more than "
                        f"the {budget:,} bytes a recording may hold in all"
                    )
                data = _decompress(record, name)
                left -= len(data)
                inner = breakup_chunk(replace(record, compression="", data=data))
            for r in inner:
                if isinstance(r, Channel):
                    topics[r.id] = r.topic
                elif isinstance(r, Metadata) and r.name == METADATA and meta is None:
                    meta = dict(r.metadata)
                elif isinstance(r, Message):
                    # A channel comes before its messages: only the topics read are kept.
                    topic = topics.get(r.channel_id)
                    if topic in kept:
                        kept[topic].append(r.data)
    except SpecError:
        raise
    except (McapError, ValueError, KeyError, TypeError, EOFError, OSError, struct.error) as exc:
        raise bad(
            f"not a readable MCAP file written by pushpull ({type(exc).__name__}: {exc})"
        ) from None
    return meta, kept[ROBOTS.topic], kept[VECTORS.topic]


def _decompress(chunk, name: str) -> bytes:
    """A chunk's records, decompressed to no more than the size the chunk states (a chunk
    that says 1 kB and holds a bomb of zeros stops at 1 kB and is refused)."""
    size = chunk.uncompressed_size
    if chunk.compression == "":
        data = chunk.data
    elif chunk.compression in ("zstd", "lz4"):
        data = _bounded(chunk.compression, chunk.data, size + 1, name)
    else:
        raise ValueError(f"a chunk compressed with {printable(chunk.compression)!r}")
    if len(data) != size:
        raise ValueError(f"a chunk says it holds {size:,} bytes and holds {len(data):,} or more")
    return data


def _bounded(kind: str, data: bytes, most: int, name: str) -> bytes:
    """At most `most` bytes of `data` decompressed (zstd or lz4)."""
    try:
        if kind == "zstd":
            import zstandard

            errors: tuple[type[Exception], ...] = (zstandard.ZstdError,)
        else:
            import lz4.frame  # type: ignore[import-untyped]

            errors = (RuntimeError,)
    except ImportError as exc:
        raise SpecError(
            [Problem(name, 0, 0, f"cannot read a {kind} chunk: {exc.name} is not installed")]
        ) from None
    try:
        if kind == "lz4":
            return bytes(lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=most))
        out = io.BytesIO()
        with zstandard.ZstdDecompressor().stream_reader(
            io.BytesIO(data), read_across_frames=True
        ) as fh:
            while out.tell() < most:
                part = fh.read(min(1 << 20, most - out.tell()))
                if not part:
                    break
                out.write(part)
        return out.getvalue()
    except errors as exc:
        raise ValueError(f"a {kind} chunk does not decompress ({exc})") from None


class _Fired(BaseModel):
    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    index: Annotated[StrictInt, Field(ge=0)]


class _Robot(BaseModel):
    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    x: Annotated[StrictFloat, Field(ge=-COORD_LIMIT, le=COORD_LIMIT)]
    y: Annotated[StrictFloat, Field(ge=-COORD_LIMIT, le=COORD_LIMIT)]
    state_index: Annotated[StrictInt, Field(ge=0)]
    transition: _Fired | None


class _RobotsMessage(BaseModel):
    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    step: Annotated[StrictInt, Field(ge=0)]
    robots: list[_Robot]


class _Vector(BaseModel):
    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    x: StrictFloat
    y: StrictFloat


class _Term(_Vector):
    name: StrictStr


class _VectorRobot(BaseModel):
    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    agent: Annotated[StrictInt, Field(ge=0)]
    total: _Vector
    terms: list[_Term]


class _VectorsMessage(BaseModel):
    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)
    step: Annotated[StrictInt, Field(ge=0)]
    robots: list[_VectorRobot]


def _message(model, data: bytes, name: str, where: str):
    """A message's JSON, checked by `model`; one located error otherwise."""
    from pushpull.spec.admission import parse_json, refused, schema_error

    value = parse_json(data, name, where)
    try:
        return model.model_validate(value)
    except ValidationError as exc:
        raise refused(name, f"{where}: {schema_error(exc, ())}", 0, 0) from None


def _read_vectors(text: str, messages: list[bytes], world, t_count: int, name: str):
    """The recorded vectors of a recording, checked against its world and its messages."""
    from pushpull.outputs.vectors import Vectors, check_vectors, recorded_meta
    from pushpull.spec.admission import admit, estimate_trace, n_agents, parse_json

    def bad(message: str) -> SpecError:
        return SpecError([Problem(name, 0, 0, message)])

    agents, terms, assemblages = recorded_meta(parse_json(text, name, "the vectors metadata"), name)
    n = n_agents(world)
    if len(set(agents)) != len(agents) or any(a >= n for a in agents):
        raise bad(f"the vectors metadata's agents must be distinct robot numbers below {n}")
    r_count, k_count = len(agents), len(terms)
    admit(
        estimate_trace(0, vector_entries=t_count * r_count * (k_count + 1)),
        Problem(name, 0, 0, ""),
        f"reading the vectors of {name} ({t_count:,} steps of {r_count:,} robots, "
        f"{k_count:,} terms)",
        "Read it where more memory is free, or record fewer robots (--vectors).",
    )
    column = {t.name: k for k, t in enumerate(terms)}
    recorded = set(agents)
    role_of = {
        i: role for role, (a, b) in world["roles"].items() for i in range(a, b) if i in recorded
    }
    values = np.zeros((t_count, r_count, k_count, 2), dtype=np.float32)
    total = np.zeros((t_count, r_count, 2), dtype=np.float32)
    for k, data in enumerate(messages):
        where = f"{VECTORS.topic} message {k}"
        m = _message(_VectorsMessage, data, name, where)
        if m.step >= t_count or len(m.robots) != r_count:
            raise bad(f"{where} is not one of the {t_count:,} steps of {r_count:,} recorded robots")
        for r, robot in enumerate(m.robots):
            if robot.agent != agents[r]:
                raise bad(f"{where}: robots[{r}] is robot {robot.agent}, not {agents[r]}")
            total[m.step, r] = (robot.total.x, robot.total.y)
            for term in robot.terms:
                c = column.get(term.name)
                if c is None or terms[c].role != role_of[robot.agent]:
                    raise bad(f"{where}: robot {robot.agent} has no term '{printable(term.name)}'")
                values[m.step, r, c] = (term.x, term.y)
    v = Vectors(np.asarray(agents, dtype=np.int64), terms, values, total, assemblages)
    check_vectors(v, world, name)
    return v
