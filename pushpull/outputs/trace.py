"""A run's trace: the arena, every robot's position and FSA state at each step of one trial.

A trace is read from the folder `pushpull mission run --out DIR` writes (trace.csv, with
summary.json beside it describing the world), from an MCAP recording, or taken straight from a
run in memory. Every view (figures, animations, the replay page, comparisons) draws from it.

The files read may come from anyone, so nothing they claim is taken on trust. The `world`
block is checked whole by one schema (`check_world`): every key and type, every string by
`pushpull.escaping.text_problem`, every number for being finite and within `COORD_LIMIT`, the
roles as consecutive ranges of robots, and every index (a node, an edge, a transition) within
what it indexes. A size is checked against what the file holds before anything of that size
is allocated: the robots the world claims against the rows trace.csv has, each row's step
against the steps those rows can hold, and the whole against the memory this machine has free
(`pushpull.spec.admission.estimate_trace`). Anything else is one located `SpecError`.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, StrictFloat, StrictInt, StrictStr, ValidationError

from pushpull.errors import Problem, SpecError, clip
from pushpull.escaping import csv_cell, printable
from pushpull.outputs.vectors import FILE as VECTORS_FILE
from pushpull.outputs.vectors import Vectors, check_vectors
from pushpull.spec.admission import (
    COORD_LIMIT,
    REWRITE,
    Count,
    check_values,
    check_world,
    n_agents,
    refused,
    schema_error,
)
from pushpull.spec.reading import DATA_LIMIT, display_path, load_json, read_text

if TYPE_CHECKING:
    from pushpull.views.style import Style

HEADER = ["step", "agent", "role", "x", "y", "state"]


@dataclass
class Trace:
    """One trial, step by step: `pos[t, i]` and `state[t, i]` (an index into the role's states).

    `world` is the `world` block of summary.json: bounds, regions, obstacles, roles (as
    [start, stop] agent ranges) and each role's state names. `vectors`, when the run recorded
    them, holds each behaviour's weighted vector for some robots (see pushpull/outputs/vectors.py).
    """

    world: dict[str, Any]
    pos: np.ndarray  # [T, N, 2]
    state: np.ndarray  # [T, N] int
    title: str = ""
    vectors: Vectors | None = None
    fired: np.ndarray | None = None  # [T, N] the role's transition taken at t, -1 none

    @property
    def n_steps(self) -> int:
        return int(self.pos.shape[0])

    @property
    def n_agents(self) -> int:
        return int(self.pos.shape[1])

    @property
    def agent_roles(self) -> list[str]:
        """The role of each agent, by agent index."""
        from pushpull.spec.admission import agent_roles

        return agent_roles(self.world)

    def state_name(self, t: int, agent: int) -> str:
        return self.world["states"][self.agent_roles[agent]][int(self.state[t, agent])]

    def role_states(self) -> dict[str, list[str]]:
        """Each role (that has robots) and its states, in the order of the mission files."""
        from pushpull.outputs.scene import role_states

        return role_states(self.world)

    def stretches(self) -> int:
        """How many stretches of one robot in one state the trace holds (the paths a figure
        draws, one line each)."""
        if not self.n_steps:
            return 0
        return self.n_agents + int(np.count_nonzero(np.diff(self.state, axis=0)))

    def colors(self, style: Style) -> np.ndarray:
        """[T, N] '#rrggbb' strings: each robot's colour at each step."""
        palette = style.palette(self.role_states())
        out = np.empty(self.state.shape, dtype=object)
        for role, names in palette.items():
            a, b = self.world["roles"][role]
            table = np.array([names[s] for s in self.world["states"][role]], dtype=object)
            out[:, a:b] = table[self.state[:, a:b]]
        return out

    @classmethod
    def from_run(cls, team, result, trial: int = 0) -> Trace:
        """The trace of one trial of a run recorded with `record=True`."""
        from pushpull.targets.simulate import world_info

        if result.trace_pos is None or result.trace_state is None:
            raise ValueError("the run was not recorded (run it with record=True)")
        offset = np.zeros(team.world.n_agents, dtype=np.int64)
        for role in team.roles:
            offset[role.agents] = role.first_state
        spec = team.scenario.spec
        return cls(
            world=world_info(team),
            pos=np.asarray(result.trace_pos[:, trial], dtype=float),
            state=np.asarray(result.trace_state[:, trial], dtype=np.int64) - offset,
            title=f"{spec.name}: seed {result.seed}, trial {result.trials[trial]}",
            vectors=Vectors.from_run(team, result, trial),
            fired=None
            if result.trace_fired is None
            else np.asarray(result.trace_fired[:, trial], dtype=np.int64),
        )

    @classmethod
    def load(cls, path: str | Path) -> Trace:
        """Read a run folder, its trace.csv, or a recording FILE.mcap; every problem is a
        located `SpecError`."""
        return read_run(path)[0]


def read_run(path: str | Path) -> tuple[Trace, dict[str, Any]]:
    """The trace of a run folder, its trace.csv or a recording FILE.mcap, and the fields of
    its summary.json that readers use (checked; empty for a recording)."""
    path = Path(path)
    # Only existence is checked here: the reading layer names a FIFO, a device or a loop.
    if path.suffix.lower() == ".mcap" and not path.is_dir() and os.path.lexists(path):
        from pushpull.outputs.mcap import read_recording

        return Trace(**read_recording(path)), {}
    csv_path = path / "trace.csv" if path.is_dir() else path
    summary_path = csv_path.parent / "summary.json"
    hint = "give a folder written by 'pushpull mission run --out DIR', or its trace.csv"
    if not path.exists():
        raise SpecError([Problem(str(path), 0, 0, f"no such file or folder; {hint}")])
    if not os.path.lexists(csv_path):
        raise SpecError([Problem(str(csv_path), 0, 0, f"no trace.csv here; {hint}")])
    if not os.path.lexists(summary_path):
        raise SpecError(
            [
                Problem(
                    str(summary_path),
                    0,
                    0,
                    "no summary.json beside the trace (it describes the arena and the "
                    f"roles); {hint}",
                )
            ]
        )
    summary = _read_summary(summary_path)
    world = summary["world"]
    pos, state = _read_csv(csv_path, world, str(summary_path))
    _check_summary_sizes(summary, world, pos.shape[0], str(summary_path))
    title = summary.get("scenario") or ""
    if summary.get("seed") is not None:
        title += f": seed {summary['seed']}, trial {summary.get('trial') or 0}"
    vectors_path = csv_path.parent / VECTORS_FILE
    vectors = None
    if vectors_path.is_file():
        vectors = Vectors.load(vectors_path, pos.shape[0], pos.shape[1])
        check_vectors(vectors, world, str(vectors_path))
    return Trace(world=world, pos=pos, state=state, title=title, vectors=vectors), summary


# --- summary.json --------------------------------------------------------------------------------


class _Library(BaseModel):
    model_config = ConfigDict(extra="allow", allow_inf_nan=False)
    version: StrictStr | StrictFloat | None = None
    generation: StrictStr | StrictFloat | None = None


class _Robotarium(BaseModel):
    model_config = ConfigDict(extra="allow", allow_inf_nan=False)
    library_report: list[StrictStr] | None = None
    library: _Library | None = None


class _Summary(BaseModel):
    """The fields of summary.json that readers use (the rest is for people)."""

    model_config = ConfigDict(extra="allow", allow_inf_nan=False)
    scenario: StrictStr | None = None
    seed: StrictInt | None = None
    trial: Count | None = None
    steps: Count | None = None
    team: dict[StrictStr, Count] | None = None
    measure_role: StrictStr | None = None
    measure_region: StrictStr | None = None
    robotarium: _Robotarium | None = None


def _read_summary(path: Path) -> dict[str, Any]:
    name = str(path)
    summary = load_json(path, what="summary.json")
    if not isinstance(summary, dict):
        raise refused(name, "summary.json must be a JSON object with a 'world' block; " + REWRITE)
    world = check_world(summary.get("world"), name)
    used = {k: summary[k] for k in _Summary.model_fields if k in summary}
    check_values(used, name)
    try:
        _Summary.model_validate(used)
    except ValidationError as exc:
        raise refused(name, f"{schema_error(exc, ())}; {REWRITE}") from None
    used["world"] = world
    return used


def _check_summary_sizes(summary: dict[str, Any], world: dict, steps: int, name: str) -> None:
    """What summary.json says of the run's size and measure holds in its trace and world."""
    ran = summary.get("steps")
    if ran is not None and ran > steps - 1:
        raise refused(
            name, f"steps is {ran:,}, but trace.csv holds steps 0 to {steps - 1:,}; {REWRITE}"
        )
    team = summary.get("team")
    spans = {r: b - a for r, (a, b) in world["roles"].items()}
    if team is not None and team != spans:
        raise refused(name, f"team {team} is not the robots of world.roles {spans}; {REWRITE}")
    role, region = summary.get("measure_role"), summary.get("measure_region")
    if role is not None and role not in world["roles"]:
        raise refused(name, f"measure_role '{printable(role)}' is not a role of its world")
    if region is not None and region not in world["regions"]:
        raise refused(name, f"measure_region '{printable(region)}' is not a region of its world")


# --- trace.csv -----------------------------------------------------------------------------------

_WHOLE = re.compile(r"-?[0-9]{1,18}")


def _whole(cell: str, what: str) -> int:
    if not _WHOLE.fullmatch(cell):
        raise ValueError(f"{what} {clip(printable(cell), 40)!r} is not a whole number")
    return int(cell)


def _coordinate(cell: str, what: str) -> float:
    v = float(cell)  # its ValueError says "could not convert string to float: ..."
    if not (math.isfinite(v) and abs(v) <= COORD_LIMIT):
        raise ValueError(
            f"{what} is {clip(printable(cell), 40)}: a coordinate is a finite number of metres "
            f"(at most {COORD_LIMIT:g} from the origin)"
        )
    return v


def _names(names: list[str]) -> dict[str, int]:
    """Each name's index under the cell pushpull writes for it (`escaping.csv_cell`, one cell
    per name), and under the name itself for a file written before names were escaped; a
    written cell wins over another name that reads the same."""
    out = {s: k for k, s in enumerate(names)}
    out.update({str(csv_cell(s)): k for k, s in enumerate(names)})
    return out


def _read_csv(path: Path, world: dict[str, Any], summary: str) -> tuple[np.ndarray, np.ndarray]:
    from pushpull.spec.admission import admit, agent_roles, estimate_trace

    name = str(path)
    text = read_text(path, DATA_LIMIT, what="trace.csv")
    end = text.find("\n")
    if text[: end if end >= 0 else len(text)].strip() != ",".join(HEADER):
        # Not quoted: a file that is not a trace may hold anything.
        raise SpecError(
            [Problem(name, 1, 1, f"the header must be {','.join(HEADER)}: this is not a trace.csv")]
        )
    n = n_agents(world)
    # A row takes at least one line: the file holds at most this many rows after its header.
    most = text.count("\n")
    if n > most:
        raise refused(
            summary,
            f"world.roles claims {n:,} robots, but trace.csv has at most {most:,} rows "
            f"(one per robot per step); {REWRITE}",
        )
    steps_most = most // n
    admit(
        estimate_trace(steps_most * n, text_bytes=len(text)),
        Problem(name, 0, 0, ""),
        f"reading {display_path(path)} ({most:,} rows of {n:,} robots)",
        "Read it where more memory is free, or write a shorter run.",
    )
    role_of = agent_roles(world)
    role_cells = {r: {r, str(csv_cell(r))} for r in world["roles"]}
    index = {r: _names(world["states"][r]) for r in world["roles"]}
    pos = np.zeros((steps_most, n, 2))
    state = np.zeros((steps_most, n), dtype=np.int64)
    line_of = np.zeros((steps_most, n), dtype=np.int64)  # 0: no row yet
    last = -1
    rows = _csv_rows(text, name)
    next(rows)
    for line, row in rows:
        try:
            if len(row) != 6:
                raise ValueError(f"expected 6 columns, got {len(row)}")
            t, i = _whole(row[0], "step"), _whole(row[1], "agent")
            if t < 0:
                raise ValueError(f"step {t} is negative")
            if t >= steps_most:
                raise ValueError(
                    f"step {t:,} is beyond what the file holds: {most:,} rows of {n:,} robots "
                    f"are at most {steps_most:,} steps"
                )
            if not 0 <= i < n:
                raise ValueError(f"agent {i} is not in the team (agents 0 to {n - 1})")
            role = role_of[i]
            if row[2] not in role_cells[role]:
                raise ValueError(f"agent {i} is a {role}, not a {clip(printable(row[2]), 60)}")
            k = index[role].get(row[5])
            if k is None:
                known = ", ".join(world["states"][role])
                raise ValueError(
                    f"'{clip(printable(row[5]), 60)}' is not a state of {role} (states: {known})"
                )
            x, y = _coordinate(row[3], "x"), _coordinate(row[4], "y")
            if line_of[t, i]:
                raise ValueError(
                    f"a second row for agent {i} at step {t} (the first is at line {line_of[t, i]})"
                )
        except ValueError as exc:
            raise SpecError([Problem(name, line, 1, printable(str(exc)))]) from None
        line_of[t, i] = line
        pos[t, i] = (x, y)
        state[t, i] = k
        last = max(last, t)
    if last < 0:
        raise SpecError([Problem(name, 1, 1, "the trace has no rows")])
    n_steps = last + 1
    missing = line_of[:n_steps] == 0
    if missing.any():
        t, i = np.argwhere(missing)[0]
        raise SpecError(
            [
                Problem(
                    name,
                    0,
                    0,
                    f"no row for agent {i} at step {t}; every step needs one row per agent",
                )
            ]
        )
    if n_steps == steps_most:
        return pos, state
    return pos[:n_steps].copy(), state[:n_steps].copy()


def _csv_rows(text: str, name: str):
    """(line, row) of a CSV text, `line` where the row begins; a located SpecError for a line
    the csv module cannot split."""
    reader = csv.reader(io.StringIO(text), strict=True)  # a quote where none can be is refused
    while True:
        start = reader.line_num + 1
        try:
            row = next(reader)
        except StopIteration:
            return
        except csv.Error as exc:
            raise SpecError([Problem(name, reader.line_num, 1, f"not a CSV row: {exc}")]) from None
        yield start, row


def frame_steps(n_steps: int, every: int = 1) -> list[int]:
    """The steps shown: 0, every, 2*every, ... and always the last step recorded."""
    if every < 1:
        raise ValueError("every must be at least 1")
    steps = list(range(0, n_steps, every))
    if steps and steps[-1] != n_steps - 1:
        steps.append(n_steps - 1)
    return steps
