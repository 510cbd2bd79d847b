"""The figure of a run's trace (`pushpull.outputs.trace`): the robots' paths over the arena,
and a timeline of their FSA states."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from pushpull.outputs.files import format_from_suffix, write_atomic
from pushpull.outputs.trace import Trace
from pushpull.views.style import Style, default_style, plain_text

FIGURE_FORMATS = ("png", "svg", "pdf")
ARENA_COLOR = "#fbfbf8"
LABEL_EVERY_ROBOT = 40  # up to this many robots the timeline names each row
MAX_TIMELINE_IN = 6.0  # the timeline panel's height at most (inches)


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


@plain_text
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

    from pushpull.spec.admission import admit_figure

    out = Path(out)
    fmt = check_figure_path(out)
    admit_figure(trace, out)  # a line per stretch in one state: sized by the trace
    fig = plot_trace(trace, style)
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=150, bbox_inches="tight", pad_inches=0.08)
    write_atomic(out, buf.getvalue())
    return out


def check_figure_path(out: str | Path) -> str:
    """The figure format named by the file's suffix; SpecError for one we cannot write."""
    return format_from_suffix(out, FIGURE_FORMATS, "a figure")


__all__ = [
    "check_figure_path",
    "draw_arena",
    "draw_paths",
    "legend_handles",
    "plot_trace",
    "state_runs",
    "write_plot",
]
