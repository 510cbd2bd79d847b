"""A run's trace: the arena, every robot's position and FSA state at each step of one trial.

A trace is read from the folder `pushpull mission run --out DIR` writes (trace.csv, with
summary.json beside it describing the world), from an MCAP recording, or taken straight from a
run in memory. Every view (figures, animations, the replay page, comparisons) draws from it.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pushpull.errors import Problem, SpecError
from pushpull.outputs.vectors import FILE as VECTORS_FILE
from pushpull.outputs.vectors import Vectors
from pushpull.spec.reading import DATA_LIMIT, load_json, read_text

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
        roles = [""] * self.n_agents
        for role, (a, b) in self.world["roles"].items():
            for i in range(a, b):
                roles[i] = role
        return roles

    def state_name(self, t: int, agent: int) -> str:
        return self.world["states"][self.agent_roles[agent]][int(self.state[t, agent])]

    def role_states(self) -> dict[str, list[str]]:
        """Each role (that has robots) and its states, in the order of the mission files."""
        from pushpull.outputs.scene import role_states

        return role_states(self.world)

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
        path = Path(path)
        # Only existence is checked here: the reading layer names a FIFO, a device or a loop.
        if path.suffix.lower() == ".mcap" and not path.is_dir() and os.path.lexists(path):
            from pushpull.outputs.mcap import read_recording

            return cls(**read_recording(path))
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
        pos, state = _read_csv(csv_path, world)
        title = summary.get("scenario", "")
        if "seed" in summary:
            title += f": seed {summary['seed']}, trial {summary.get('trial', 0)}"
        vectors_path = csv_path.parent / VECTORS_FILE
        vectors = None
        if vectors_path.is_file():
            vectors = Vectors.load(vectors_path, pos.shape[0], pos.shape[1])
            _check_vectors(vectors, world, vectors_path)
        return cls(world=world, pos=pos, state=state, title=title, vectors=vectors)


def _check_vectors(v: Vectors, world: dict[str, Any], path: Path) -> None:
    """The vectors must describe the trace's team: its roles and every state of each."""
    for role, names in world["states"].items():
        a, b = world["roles"][role]
        if b > a and set(v.assemblages.get(role, {})) != set(names):
            raise SpecError(
                [
                    Problem(
                        str(path),
                        0,
                        0,
                        f"the vectors describe other states for role {role} than the trace; "
                        "write the run again with 'pushpull mission run --out DIR'",
                    )
                ]
            )


def _read_summary(path: Path) -> dict[str, Any]:
    summary = load_json(path, what="summary.json")
    world = summary.get("world") if isinstance(summary, dict) else None
    need = ("bounds", "regions", "obstacles", "roles", "states")
    if not isinstance(world, dict) or any(k not in world for k in need):
        raise SpecError(
            [
                Problem(
                    str(path),
                    1,
                    1,
                    "no 'world' block with " + ", ".join(need) + "; write the run again with "
                    "this version of 'pushpull mission run --out DIR'",
                )
            ]
        )
    b = world["bounds"]
    if not (
        isinstance(b, list)
        and len(b) == 4
        and all(isinstance(v, int | float) and math.isfinite(v) for v in b)
        and b[0] < b[2]
        and b[1] < b[3]
    ):
        raise SpecError(
            [Problem(str(path), 1, 1, "world.bounds must be four finite numbers x0, y0, x1, y1")]
        )
    return summary


def _read_csv(path: Path, world: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    name = str(path)
    text = read_text(path, DATA_LIMIT, what="trace.csv")
    if text.split("\n", 1)[0].strip() != ",".join(HEADER):
        # Not quoted: a file that is not a trace may hold anything.
        raise SpecError(
            [Problem(name, 1, 1, f"the header must be {','.join(HEADER)}: this is not a trace.csv")]
        )
    rows = _csv_rows(text, name)
    next(rows)
    roles = world["roles"]
    n = max((b for _, b in roles.values()), default=0)
    role_of = [""] * n
    for role, (a, b) in roles.items():
        for i in range(a, b):
            role_of[i] = role
    index = {r: {s: k for k, s in enumerate(world["states"][r])} for r in roles}
    steps: list[int] = []
    agents: list[int] = []
    xy: list[tuple[float, float]] = []
    states: list[int] = []
    first_line: dict[tuple[int, int], int] = {}
    for line, row in enumerate(rows, start=2):
        try:
            if len(row) != 6:
                raise ValueError(f"expected 6 columns, got {len(row)}")
            t, i = int(row[0]), int(row[1])
            if t < 0:
                raise ValueError(f"step {t} is negative")
            if not 0 <= i < n:
                raise ValueError(f"agent {i} is not in the team (agents 0 to {n - 1})")
            if row[2] != role_of[i]:
                raise ValueError(f"agent {i} is a {role_of[i]}, not a {row[2]}")
            if row[5] not in index[row[2]]:
                known = ", ".join(index[row[2]])
                raise ValueError(f"'{row[5]}' is not a state of {row[2]} (states: {known})")
            x, y = float(row[3]), float(row[4])
            if (t, i) in first_line:
                raise ValueError(
                    f"a second row for agent {i} at step {t} (the first is at line "
                    f"{first_line[t, i]})"
                )
        except ValueError as exc:
            raise SpecError([Problem(name, line, 1, str(exc))]) from None
        first_line[t, i] = line
        steps.append(t)
        agents.append(i)
        xy.append((x, y))
        states.append(index[row[2]][row[5]])
    if not steps:
        raise SpecError([Problem(name, 1, 1, "the trace has no rows")])
    t_arr, i_arr = np.asarray(steps), np.asarray(agents)
    n_steps = int(t_arr.max()) + 1
    seen = np.zeros((n_steps, n), dtype=bool)
    seen[t_arr, i_arr] = True
    if not seen.all():
        t, i = np.argwhere(~seen)[0]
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
    pos = np.zeros((n_steps, n, 2))
    state = np.zeros((n_steps, n), dtype=np.int64)
    pos[t_arr, i_arr] = np.asarray(xy)
    state[t_arr, i_arr] = np.asarray(states)
    return pos, state


def _csv_rows(text: str, name: str):
    """The rows of a CSV text; a located SpecError for a line the csv module cannot split."""
    reader = csv.reader(io.StringIO(text))
    while True:
        try:
            row = next(reader)
        except StopIteration:
            return
        except csv.Error as exc:
            raise SpecError([Problem(name, reader.line_num, 1, f"not a CSV row: {exc}")]) from None
        yield row


def frame_steps(n_steps: int, every: int = 1) -> list[int]:
    """The steps shown: 0, every, 2*every, ... and always the last step recorded."""
    if every < 1:
        raise ValueError("every must be at least 1")
    steps = list(range(0, n_steps, every))
    if steps and steps[-1] != n_steps - 1:
        steps.append(n_steps - 1)
    return steps
