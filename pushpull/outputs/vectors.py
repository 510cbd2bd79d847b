"""Why a robot moved: each behaviour's weighted vector and their sum, step by step.

A run records them when asked (`Runtime.run(..., vectors=[agents])`); `mission run --out DIR`
writes them to `DIR/vectors.npz` beside trace.csv. The layout (see docs/watching.md):

- `terms`: one column per (role, assemblage, term) of the team, in mission and file order;
  a term is named `role.assemblage.label`, the label being the assemblage file's `label` (or
  the behaviour's name), made unique within its assemblage with a `#2`, `#3`, ... suffix.
- `values[t, r, k]`: term k's vector times its gain, for recorded robot `agents[r]`, computed
  at step t (from the positions at t, in the state the robot acts in at t); zero where the
  term's assemblage is not the one the robot runs. Shape [steps, robots, terms, 2].
- `total[t, r]`: the sum of the robot's terms at t, the vector that the motion settings turn
  into that step's displacement. Shape [steps, robots, 2]. The last step has no motion: zeros.
- `assemblages[role][state]`: the assemblage each state runs, so that a reader can tell a
  term that pulled with zero force (it counts) from a term of another state (it does not).
"""

from __future__ import annotations

import io
import json
import struct
import zipfile
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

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

from pushpull.errors import Problem, SpecError, clip
from pushpull.spec.reading import DATA_LIMIT, read_bytes

FILE = "vectors.npz"
FORMAT = 1
# `mission run` records every robot's vectors by default up to this many robots (beyond it,
# every robot's every term at every step grows to hundreds of MB; choose robots instead).
DEFAULT_ROBOTS = 50
# Arrow colours by term label (the same in the replay page and `trace plot --vectors`): apart
# from the role colours of pushpull.views.style, and told apart by colour-blind readers first.
TERM_COLORS = (
    "#e69f00",
    "#56b4e9",
    "#cc79a7",
    "#7f7f7f",
    "#d55e00",
    "#0072b2",
    "#009e73",
    "#9467bd",
    "#bcbd22",
    "#17becf",
    "#e377c2",
    "#8c564b",
)
SUM_COLOR = "#111111"


@dataclass(frozen=True)
class Term:
    """One weighted behaviour of an assemblage, as a column of the recorded vectors."""

    role: str
    assemblage: str
    label: str  # unique within the assemblage
    behavior: str
    gain: float

    @property
    def name(self) -> str:
        return f"{self.role}.{self.assemblage}.{self.label}"


def team_terms(team) -> list[Term]:
    """Every term of every role's assemblages: the term axis of the recorded vectors."""
    out: list[Term] = []
    for role in team.roles:
        for asm in role.assemblages:
            seen: dict[str, int] = {}
            for label, gain, beh in zip(asm.labels, asm.gains, asm.behaviors, strict=True):
                seen[label] = seen.get(label, 0) + 1
                unique = label if seen[label] == 1 else f"{label}#{seen[label]}"
                out.append(Term(role.name, asm.name, unique, beh.name, float(gain)))
    return out


def term_colors(terms: Sequence[Term]) -> dict[str, str]:
    """A colour for each term label, in order of first use (one label, one colour everywhere)."""
    out: dict[str, str] = {}
    for t in terms:
        if t.label not in out:
            k = len(out)
            out[t.label] = TERM_COLORS[k % len(TERM_COLORS)]
    return out


def team_assemblages(team) -> dict[str, dict[str, str]]:
    """Role -> state -> the assemblage the state runs."""
    return {
        role.name: {
            s: role.assemblages[int(role.assemblage_of_state[i])].name
            for i, s in enumerate(role.state_names)
        }
        for role in team.roles
    }


@dataclass
class Vectors:
    """The recorded vectors of some robots over one trial (layout in the module's docstring)."""

    agents: np.ndarray  # [R] agent indices
    terms: list[Term]  # [K]
    values: np.ndarray  # [T, R, K, 2]
    total: np.ndarray  # [T, R, 2]
    assemblages: dict[str, dict[str, str]]

    def row(self, agent: int) -> int:
        """The index of `agent` on the robots axis; KeyError when it was not recorded."""
        hits = np.flatnonzero(self.agents == agent)
        if not len(hits):
            raise KeyError(agent)
        return int(hits[0])

    def columns(self, role: str, state: str) -> list[int]:
        """The term columns a robot of `role` sums while in `state`."""
        asm = self.assemblages[role][state]
        return [k for k, t in enumerate(self.terms) if t.role == role and t.assemblage == asm]

    def to_bytes(self) -> bytes:
        """The .npz file's bytes (compressed; no pickled objects, so any numpy can read it)."""
        meta = {
            "format": FORMAT,
            "terms": [
                {
                    "name": t.name,
                    "role": t.role,
                    "assemblage": t.assemblage,
                    "label": t.label,
                    "behavior": t.behavior,
                    "gain": t.gain,
                }
                for t in self.terms
            ],
            "assemblages": self.assemblages,
        }
        buf = io.BytesIO()
        np.savez_compressed(
            buf,
            meta=np.array(json.dumps(meta)),
            agents=np.asarray(self.agents, dtype=np.int64),
            values=np.asarray(self.values, dtype=np.float32),
            total=np.asarray(self.total, dtype=np.float32),
        )
        return buf.getvalue()

    @classmethod
    def load(cls, path: str | Path, n_steps: int, n_agents: int) -> Vectors:
        """Read a vectors.npz written with a trace of `n_steps` steps and `n_agents` robots.

        Nothing is taken on trust: the archive's directory, each array's header (its dtype and
        shape, against the trace and the terms its description lists) and the memory the
        arrays need are checked before an array is read; no pickled object is ever loaded.
        """
        from pushpull.spec.admission import admit, estimate_trace

        name = str(path)

        def bad(message: str) -> SpecError:
            hint = "; write the run again with 'pushpull mission run --out DIR'"
            return SpecError([Problem(name, 0, 0, message + hint)])

        raw = read_bytes(path, DATA_LIMIT, "vectors.npz")
        try:
            members = _npz_members(raw, bad)
            meta_arr = members.read("meta", "U", (), META_LIMIT)
            meta = _meta(meta_arr.item(), name, bad)
            terms = [
                Term(t.role, t.assemblage, t.label, t.behavior, float(t.gain)) for t in meta.terms
            ]
            agents = members.read("agents", "iu", (None,), n_agents).astype(np.int64)
            r, k = len(agents), len(terms)
            shapes = {"values": (n_steps, r, k, 2), "total": (n_steps, r, 2)}
            for key, shape in shapes.items():
                members.expect(key, "f", shape)
            admit(
                estimate_trace(0, vector_entries=n_steps * r * (k + 1)),
                Problem(name, 0, 0, ""),
                f"reading {name} ({n_steps:,} steps of {r:,} robots, {k:,} terms)",
                "Read it where more memory is free, or record fewer robots (--vectors).",
            )
            values = members.read("values", "f", shapes["values"])
            total = members.read("total", "f", shapes["total"])
        except _Wrong as exc:
            raise bad(str(exc)) from None
        except _UNREADABLE as exc:
            raise bad(f"not a vectors file ({clip(str(exc), 200)})") from None
        if len(set(agents.tolist())) != r or (
            r and not 0 <= agents.min() <= agents.max() < n_agents
        ):
            raise bad(f"agents must be distinct robot numbers from 0 to {n_agents - 1}")
        if not (np.isfinite(values).all() and np.isfinite(total).all()):
            raise bad("values and total must be finite numbers")
        return cls(agents, terms, values.astype(float), total.astype(float), meta.assemblages)

    @classmethod
    def from_run(cls, team, result, trial: int = 0) -> Vectors | None:
        """The vectors of one trial of a run, or None when the run did not record them."""
        if result.trace_terms is None or result.trace_total is None:
            return None
        return cls(
            agents=np.asarray(result.vector_agents, dtype=np.int64),
            terms=team_terms(team),
            values=np.asarray(result.trace_terms[:, trial], dtype=float),
            total=np.asarray(result.trace_total[:, trial], dtype=float),
            assemblages=team_assemblages(team),
        )


#: The most characters of a vectors file's description (its `meta` array).
META_LIMIT = 4 * 2**20
#: The arrays of a vectors.npz, and the most entries its directory may list.
ARRAYS = ("meta", "agents", "values", "total")
MAX_MEMBERS = 16


class _TermMeta(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    name: StrictStr | None = None
    role: StrictStr
    assemblage: StrictStr
    label: StrictStr
    behavior: StrictStr
    gain: StrictFloat


class _Meta(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    format: StrictInt
    terms: list[_TermMeta]
    assemblages: dict[StrictStr, dict[StrictStr, StrictStr]]


class _RecordedMeta(BaseModel):
    """The vectors' description an MCAP recording holds (pushpull.outputs.mcap)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    agents: list[Annotated[StrictInt, Field(ge=0)]]
    terms: list[_TermMeta]
    assemblages: dict[StrictStr, dict[StrictStr, StrictStr]]


def _meta(text: str, name: str, bad) -> _Meta:
    """The description of a vectors file, checked: its strings, numbers and keys."""
    from pushpull.spec.admission import check_values, parse_json, schema_error

    data = parse_json(text, name, "its description (meta)")
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        got = data.get("format") if isinstance(data, dict) else None
        raise bad(f"format {clip(repr(got), 40)}, this version reads format {FORMAT}")
    check_values(data, name, ("meta",), line=0)
    try:
        return _Meta.model_validate(data)
    except ValidationError as exc:
        raise bad(f"its description is not readable: {schema_error(exc, ('meta',))}") from None


def recorded_meta(
    data: object, name: str
) -> tuple[list[int], list[Term], dict[str, dict[str, str]]]:
    """(agents, terms, assemblages) of the vectors' description in an MCAP recording."""
    from pushpull.spec.admission import check_values, refused, schema_error

    check_values(data, name, ("vectors",), line=0)
    try:
        m = _RecordedMeta.model_validate(data)
    except ValidationError as exc:
        raise refused(name, f"{schema_error(exc, ('vectors',))}", 0, 0) from None
    terms = [Term(t.role, t.assemblage, t.label, t.behavior, float(t.gain)) for t in m.terms]
    return m.agents, terms, m.assemblages


class _Wrong(Exception):
    """An array of the archive is not what the trace and the description say it is."""


#: What reading a damaged archive raises: a bad directory, compressed data that does not
#: decompress, a method or an encryption zipfile cannot read, a truncated member.
_UNREADABLE = (
    OSError,
    ValueError,
    EOFError,
    zipfile.BadZipFile,
    zlib.error,
    struct.error,
    NotImplementedError,
    RuntimeError,
)


class _Members:
    """The arrays of an .npz archive, each read only once its header says what it should."""

    def __init__(self, zf: zipfile.ZipFile):
        self.zf = zf
        self.infos = {i.filename: i for i in zf.infolist()}

    def _header(self, key: str) -> tuple[tuple[int, ...], np.dtype]:
        info = self.infos.get(f"{key}.npy")
        if info is None:
            raise _Wrong(f"no {key} array in the file")
        with self.zf.open(info) as fp:
            version = np.lib.format.read_magic(fp)
            if version == (1, 0):
                shape, _, dtype = np.lib.format.read_array_header_1_0(fp)
            elif version == (2, 0):
                shape, _, dtype = np.lib.format.read_array_header_2_0(fp)
            else:
                raise ValueError(f"{key}: an array of .npy format {version}")
        return shape, dtype

    def expect(self, key: str, kinds: str, shape: tuple, most: int | None = None) -> None:
        """Refuse (`_Wrong`) an array whose dtype kind is not one of `kinds` or whose shape
        is not `shape` (None: any length, at most `most`); `most` also bounds a text's
        length."""
        got, dtype = self._header(key)
        if dtype.kind not in kinds or dtype.hasobject or dtype.fields is not None:
            raise _Wrong(f"{key} holds {dtype}, not the numbers or text a run writes")
        if len(got) != len(shape) or any(
            w is not None and g != w for g, w in zip(got, shape, strict=True)
        ):
            want = tuple("N" if w is None else w for w in shape)
            raise _Wrong(f"{key} has shape {got}, expected {want}")
        if most is not None and any(g > most for g, w in zip(got, shape, strict=True) if w is None):
            raise _Wrong(f"{key} lists {max(got):,} entries, more than {most:,}")
        if dtype.kind == "U" and most is not None and dtype.itemsize // 4 > most:
            raise _Wrong(f"{key} is a text of {dtype.itemsize // 4:,} characters")
        if dtype.kind in "iuf" and dtype.itemsize > 8:
            raise _Wrong(f"{key} holds {dtype}, not the numbers a run writes")

    def read(self, key: str, kinds: str, shape: tuple, most: int | None = None) -> np.ndarray:
        self.expect(key, kinds, shape, most)
        with self.zf.open(self.infos[f"{key}.npy"]) as fp:
            return np.lib.format.read_array(fp, allow_pickle=False)


def _npz_members(raw: bytes, bad) -> _Members:
    """The archive of an .npz file, once its directory lists a few entries (a directory of
    millions would fill memory before one array is read)."""
    buf = io.BytesIO(raw)
    end = zipfile._EndRecData(buf)  # type: ignore[attr-defined]
    if not end:
        raise ValueError("not a zip archive")
    if end[zipfile._ECD_ENTRIES_TOTAL] > MAX_MEMBERS or end[zipfile._ECD_SIZE] > MAX_MEMBERS * 4096:  # type: ignore[attr-defined]
        raise bad(f"its directory lists more than the {len(ARRAYS)} arrays of a vectors file")
    return _Members(zipfile.ZipFile(buf))


def check_vectors(v: Vectors, world: dict, name: str) -> None:
    """The vectors must describe the trace's team: its roles, every state of each, and terms
    of those roles."""
    hint = "; write the run again with 'pushpull mission run --out DIR'"
    roles = world["roles"]
    for role, names in world["states"].items():
        a, b = roles[role]
        if b > a and set(v.assemblages.get(role, {})) != set(names):
            raise SpecError(
                [
                    Problem(
                        name,
                        0,
                        0,
                        f"the vectors describe other states for role {role} than the trace" + hint,
                    )
                ]
            )
    seen: set[str] = set()
    for t in v.terms:
        if t.role not in roles or t.name in seen:
            raise SpecError(
                [
                    Problem(
                        name,
                        0,
                        0,
                        f"term {clip(t.name, 80)} is not one term of a role of the trace" + hint,
                    )
                ]
            )
        seen.add(t.name)


def check_robots(robots: Sequence[int], n_agents: int, what: str = "--vectors") -> None:
    """ValueError naming the first robot number that is not in a team of `n_agents`."""
    wrong = [i for i in robots if not 0 <= i < n_agents]
    if wrong:
        raise ValueError(
            f"{what}: no robot {wrong[0]} in this team (robots are numbered 0 to {n_agents - 1})"
        )


__all__ = [
    "FILE",
    "Term",
    "Vectors",
    "check_robots",
    "check_vectors",
    "recorded_meta",
    "team_assemblages",
    "team_terms",
    "term_colors",
]
