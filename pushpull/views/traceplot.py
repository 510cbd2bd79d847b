"""A run's trace (the arena, every robot's position and FSA state at each step) and its figure.

A trace is read from the folder `pushpull mission run --out DIR` writes (trace.csv, with
summary.json beside it describing the world), or taken straight from a run in memory.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pushpull.errors import Problem, SpecError
from pushpull.outputs.files import format_from_suffix, write_atomic
from pushpull.outputs.vectors import FILE as VECTORS_FILE
from pushpull.outputs.vectors import Vectors
from pushpull.spec.reading import DATA_LIMIT, load_json, read_text
from pushpull.views.style import Style, default_style

HEADER = ["step", "agent", "role", "x", "y", "state"]
FIGURE_FORMATS = ("png", "svg", "pdf")
ARENA_COLOR = "#fbfbf8"
LABEL_EVERY_ROBOT = 40  # up to this many robots the timeline names each row
MAX_TIMELINE_IN = 6.0  # the timeline panel's height at most (inches)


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
            from pushpull.outputs.mcap import read_mcap

            return read_mcap(path)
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


def state_runs(states: np.ndarray) -> list[tuple[int, int]]:
    """The stretches of one agent's [T] state sequence spent in one state, as (first, end) steps.

    A stretch ends at the step its successor starts (or at the last step), so paths drawn
    stretch by stretch join up.
    """
    change = np.flatnonzero(np.diff(states)) + 1
    starts = [0, *change.tolist()]
    ends = [*change.tolist(), len(states) - 1]
    return list(zip(starts, ends, strict=True))


#: The tallest and flattest a figure's arena is drawn, height over width: a long thin arena
#: gets a figure of sane size (the arena keeps its shape inside it).
ASPECT_RANGE = (0.1, 4.0)


def figure_aspect(bounds) -> float:
    """The height over width of the figure area that shows an arena of these `bounds`."""
    xmin, ymin, xmax, ymax = bounds
    return min(max((ymax - ymin) / (xmax - xmin), ASPECT_RANGE[0]), ASPECT_RANGE[1])


def draw_arena(ax, world: dict[str, Any], fontsize: float = 8) -> None:
    """The arena, its labelled regions and its obstacles, on a matplotlib Axes."""
    from matplotlib.patches import Circle, Rectangle

    xmin, ymin, xmax, ymax = world["bounds"]
    ax.add_patch(
        Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fc=ARENA_COLOR, ec="0.6", lw=0.8)
    )
    for name, reg in world["regions"].items():
        ax.add_patch(Circle(reg["center"], reg["radius"], fc="#e8e8e8", ec="0.55", lw=0.8))
        cx, cy = reg["center"]
        ax.annotate(
            name,
            (cx, cy + reg["radius"]),
            ha="center",
            va="bottom",
            color="0.4",
            fontsize=fontsize,
        )
    for ob in world["obstacles"]:
        ax.add_patch(Circle(ob["center"], ob["radius"], fc="0.35", ec="black", lw=0.8))
    pad = 0.01 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")


def legend_handles(trace: Trace, style: Style) -> list:
    """One legend entry per (role, state), drawn with the role's marker and the state's colour."""
    from matplotlib.lines import Line2D

    palette = style.palette(trace.role_states())
    return [
        Line2D(
            [],
            [],
            ls="",
            marker=style.marker(role),
            ms=7,
            mfc=palette[role][s],
            mec="black",
            mew=0.6,
            label=f"{role} {s}",
        )
        for role, names in trace.role_states().items()
        for s in names
    ]


def path_order(trace: Trace) -> list[int]:
    """Robots in the order their paths are drawn: the most numerous role first (underneath),
    so that a lone pusher's or shill's path is not buried under the marks' that follow it."""
    blocks = sorted(
        ((b - a, a, b) for a, b in trace.world["roles"].values() if b > a), reverse=True
    )
    return [i for _, a, b in blocks for i in range(a, b)]


def draw_paths(ax, trace: Trace, style: Style, colors: np.ndarray | None = None) -> None:
    """Every robot's path, each stretch in its state's colour, start open and end filled."""
    colors = trace.colors(style) if colors is None else colors
    roles = trace.agent_roles
    for z, i in enumerate(path_order(trace)):
        p = trace.pos[:, i]
        for a, b in state_runs(trace.state[:, i]):
            ax.plot(
                p[a : b + 1, 0],
                p[a : b + 1, 1],
                color=colors[a, i],
                lw=1.3,
                alpha=0.9,
                solid_capstyle="round",
                zorder=2 + z / 1000,
            )
        ax.plot(
            *p[0], marker=style.marker(roles[i]), ms=5, mfc="white", mec="0.3", mew=0.7, zorder=3
        )
        ax.plot(
            *p[-1],
            marker=style.marker(roles[i]),
            ms=7,
            mfc=colors[-1, i],
            mec="black",
            mew=0.6,
            zorder=4,
        )


def plot_trace(trace: Trace, style: Style | None = None):
    """A figure: paths over the arena coloured by FSA state, and each robot's state over time."""
    from matplotlib.figure import Figure

    style = style or default_style()
    world = trace.world
    colors = trace.colors(style)
    roles = trace.agent_roles
    n = trace.n_agents
    width = 10.0
    arena_h = width * figure_aspect(world["bounds"])
    timeline_h = min(0.6 + 0.22 * n, MAX_TIMELINE_IN)
    # A Figure of its own (not pyplot's): no global state, nothing to close, any backend.
    fig = Figure(figsize=(width, arena_h + timeline_h + 1.6), layout="constrained")
    ax, tl = fig.subplots(2, 1, height_ratios=[arena_h, timeline_h])
    draw_arena(ax, world)
    draw_paths(ax, trace, style, colors)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(trace.title or "trace")
    # The state timeline: one row per robot, a bar for each stretch spent in one state.
    for i in range(n):
        runs = state_runs(trace.state[:, i])
        tl.broken_barh(
            [(a, max(b - a, 1)) for a, b in runs],
            (n - 1 - i - 0.4, 0.8) if n <= LABEL_EVERY_ROBOT else (n - 1 - i - 0.5, 1.0),
            facecolors=[colors[a, i] for a, _ in runs],
            edgecolor="none",
        )
    if n <= LABEL_EVERY_ROBOT:
        tl.set_yticks(range(n), [f"{roles[i]} {i}" for i in reversed(range(n))], fontsize=8)
    else:  # too many rows to name: label each role's block of rows
        blocks = [(r, a, b) for r, (a, b) in world["roles"].items() if b > a]
        tl.set_yticks(
            [n - (a + b) / 2 for _, a, b in blocks],
            [f"{r} {a}-{b - 1}" for r, a, b in blocks],
            fontsize=8,
        )
        for _, a, _ in blocks[1:]:
            tl.axhline(n - a - 0.5, color="white", lw=1.5)
    tl.set_xlim(0, max(trace.n_steps - 1, 1))
    tl.set_ylim(-0.6, n - 0.4)
    tl.set_xlabel("step")
    tl.set_title("FSA state over time", fontsize=10)
    tl.spines[["top", "right"]].set_visible(False)
    fig.legend(
        handles=legend_handles(trace, style),
        loc="outside lower center",
        ncol=min(len(legend_handles(trace, style)), 4),
        fontsize=8,
        frameon=False,
    )
    return fig


def write_plot(trace: Trace, out: str | Path, style: Style | None = None) -> Path:
    """Save the trace's figure; the format (png, svg, pdf) comes from the file's suffix."""

    out = Path(out)
    fmt = check_figure_path(out)
    fig = plot_trace(trace, style)
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=150, bbox_inches="tight", pad_inches=0.08)
    write_atomic(out, buf.getvalue())
    return out


def check_figure_path(out: str | Path) -> str:
    """The figure format named by the file's suffix; SpecError for one we cannot write."""
    return format_from_suffix(out, FIGURE_FORMATS, "a figure")


__all__ = [
    "Trace",
    "check_figure_path",
    "draw_arena",
    "draw_paths",
    "legend_handles",
    "plot_trace",
    "state_runs",
    "write_plot",
]
