"""A paper figure of why one robot moved: its behaviours' weighted vectors at a few steps.

`pushpull trace plot RUN --vectors ROBOT -o FIG` draws, for one recorded robot, the magnitude
of each term of its assemblage over the run (the state it was in shaded behind), and at a few
chosen steps its neighbourhood with one arrow per term and their sum, and a bar per term with
its share: the same picture as the replay page's panels, in the colours of every other view.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from pushpull.errors import Problem, SpecError
from pushpull.outputs.files import write_atomic
from pushpull.outputs.trace import Trace
from pushpull.outputs.vectors import SUM_COLOR, term_colors
from pushpull.views.style import Style, default_style, plain_text
from pushpull.views.traceplot import check_figure_path, state_runs

VIEW_M = 12.0  # half the side of a snapshot's square, in metres
MAX_STEPS = 6


def _fail(path: str, message: str) -> SpecError:
    return SpecError([Problem(path, 0, 0, message)])


def check_request(trace: Trace, robot: int, steps: list[int] | None, where: str) -> None:
    """SpecError (naming `where`, the run) when the robot or a step cannot be drawn."""
    v = trace.vectors
    if v is None:
        raise _fail(
            where,
            "this run has no vectors.npz: write it again with 'pushpull mission run --out DIR' "
            "(it records every robot's vectors unless --vectors says otherwise)",
        )
    if not 0 <= robot < trace.n_agents:
        raise _fail(where, f"--vectors {robot}: robots are numbered 0 to {trace.n_agents - 1}")
    if robot not in v.agents.tolist():
        recorded = ", ".join(str(a) for a in v.agents.tolist())
        raise _fail(
            where,
            f"--vectors {robot}: robot {robot}'s vectors were not recorded (recorded: "
            f"{recorded}); run again with --vectors all or --vectors {robot}",
        )
    last = trace.n_steps - 2  # the last step has no motion
    for t in steps or []:
        if not 0 <= t <= last:
            raise _fail(where, f"--steps: step {t} is not a step with motion (0 to {last})")
    if steps is not None and not 1 <= len(steps) <= MAX_STEPS:
        raise _fail(where, f"--steps: give 1 to {MAX_STEPS} steps (got {len(steps)})")


def choose_steps(trace: Trace, robot: int, k: int = 4) -> list[int]:
    """The middle of each visit the robot makes to a state, then more from its longest visit."""
    last = trace.n_steps - 2
    if last < 0:
        return []
    visits = [
        (a, min(b - 1 if b < trace.n_steps - 1 else b, last))
        for a, b in state_runs(trace.state[: last + 1, robot])
    ]
    visits = [(a, b) for a, b in visits if b >= a]
    chosen = sorted({(a + b) // 2 for a, b in sorted(visits, key=lambda v: v[0] - v[1])[:k]})
    a, b = max(visits, key=lambda v: v[1] - v[0])
    extra = k - len(chosen)
    for j in range(1, 2 * k + 1):
        if extra <= 0:
            break
        t = a + (b - a) * j // (2 * k + 1)
        if t not in chosen:
            chosen.append(t)
            extra -= 1
    return sorted(chosen)[:k]


@plain_text
def plot_vectors(
    trace: Trace, robot: int, steps: list[int] | None = None, style: Style | None = None
):
    """The figure (a matplotlib Figure of its own); see the module's docstring."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    style = style or default_style()
    check_request(trace, robot, steps, "trace")
    v = trace.vectors
    assert v is not None  # check_request refuses a run without vectors
    r = v.row(robot)
    steps = steps or choose_steps(trace, robot)
    role = trace.agent_roles[robot]
    states = trace.world["states"][role]
    palette = style.palette(trace.role_states())
    colors = trace.colors(style)
    mine = [k for k, t in enumerate(v.terms) if t.role == role]
    labels = list(dict.fromkeys(v.terms[k].label for k in mine))
    key = term_colors(v.terms)
    k = len(steps)
    fig = Figure(figsize=(max(7.0, 2.6 * k), 7.2), layout="constrained")
    grid = fig.add_gridspec(3, k, height_ratios=[1.15, 1.7, 0.9])
    # Magnitudes over the run: one line per label (a label is one behaviour of the role).
    line = fig.add_subplot(grid[0, :])
    t_axis = np.arange(trace.n_steps - 1)
    for a, b in state_runs(trace.state[:, robot]):
        name = states[int(trace.state[a, robot])]
        line.axvspan(a, b, color=palette[role][name], alpha=0.18, lw=0)
    for label in labels:
        cols = [c for c in mine if v.terms[c].label == label]
        mag = np.hypot(v.values[:-1, r, cols, 0], v.values[:-1, r, cols, 1]).sum(axis=1)
        line.plot(t_axis, mag, color=key[label], lw=1.0, label=label)
    total = np.hypot(v.total[:-1, r, 0], v.total[:-1, r, 1])
    line.plot(t_axis, total, color=SUM_COLOR, lw=1.2, label="sum")
    raised = False  # labels of steps close together alternate in height
    for j, t in enumerate(steps):
        line.axvline(t, color="0.3", ls="--", lw=0.8)
        raised = j > 0 and t - steps[j - 1] < 0.04 * trace.n_steps and not raised
        line.annotate(
            f"({chr(97 + j)})",
            (t, 1.09 if raised else 1.0),
            xycoords=("data", "axes fraction"),
            ha="center",
            va="bottom",
            fontsize=9,
        )
    line.set_xlim(0, max(trace.n_steps - 2, 1))
    line.set_ylim(0, max(float(np.percentile(total, 99)) * 1.6, 0.1) if len(total) else 1)
    line.set_xlabel("step")
    line.set_ylabel("|gain × vector|")
    line.spines[["top", "right"]].set_visible(False)
    line.set_title(
        f"{trace.title}: robot {robot} ({role}), its behaviours' vectors", fontsize=10, pad=24
    )
    # One scale for every snapshot: the robot's typical largest vector reaches 70% of the way.
    mags = np.hypot(v.values[:-1, r, mine, 0], v.values[:-1, r, mine, 1]).ravel()
    typical = float(np.percentile(mags[mags > 0], 95)) if (mags > 0).any() else 1.0
    per = 0.7 * VIEW_M / max(typical, 0.05)  # metres of arrow per unit of vector
    for j, t in enumerate(steps):
        ax = fig.add_subplot(grid[1, j])
        bars = fig.add_subplot(grid[2, j])
        _snapshot(ax, trace, robot, t, per, colors, style)
        name = states[int(trace.state[t, robot])]
        cols = v.columns(role, name)
        vecs = v.values[t, r, cols]
        for c, vec in zip(cols, vecs, strict=True):
            _arrow(ax, trace.pos[t, robot], vec * per, key[v.terms[c].label], 1.6)
        _arrow(ax, trace.pos[t, robot], v.total[t, r] * per, SUM_COLOR, 2.2)
        ax.set_title(f"({chr(97 + j)}) step {t}: {name}", fontsize=9)
        m = np.hypot(vecs[:, 0], vecs[:, 1])
        share = m / m.sum() if m.sum() > 0 else np.zeros_like(m)
        names = [v.terms[c].label for c in cols]
        y = np.arange(len(cols) + 1)[::-1]
        bars.barh(y[:-1], m, color=[key[s] for s in names], height=0.7)
        bars.barh(y[-1:], [np.hypot(*v.total[t, r])], color=SUM_COLOR, height=0.7)
        bars.set_yticks(y, [*names, "sum"], fontsize=7)
        top = max(float(m.max(initial=0)), float(np.hypot(*v.total[t, r])), 1e-9)
        for yy, mm, sh in zip(y[:-1], m, share, strict=True):
            bars.text(mm + 0.02 * top, yy, f"{mm:.2f} ({100 * sh:.0f}%)", va="center", fontsize=7)
        bars.set_xlim(0, top * 1.6)
        bars.tick_params(axis="x", labelsize=7)
        bars.spines[["top", "right"]].set_visible(False)
        if j == 0:
            bars.set_xlabel("|gain × vector| (share)", fontsize=7)
    handles = [Line2D([], [], color=key[s], lw=2.5, label=s) for s in labels]
    handles.append(Line2D([], [], color=SUM_COLOR, lw=2.5, label="sum"))
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncol=min(len(handles), 6),
        fontsize=8,
        frameon=False,
    )
    return fig


def _snapshot(ax, trace: Trace, robot: int, t: int, per: float, colors, style: Style) -> None:
    """The robot's neighbourhood at step t: regions, obstacles and the robots around it."""
    from matplotlib.patches import Circle

    x, y = trace.pos[t, robot]
    world = trace.world
    for reg in world["regions"].values():
        ax.add_patch(Circle(reg["center"], reg["radius"], fc="#e8e8e8", ec="0.55", lw=0.6))
    for ob in world["obstacles"]:
        ax.add_patch(Circle(ob["center"], ob["radius"], fc="0.35", ec="black", lw=0.6))
    roles = trace.agent_roles
    near = np.flatnonzero(np.abs(trace.pos[t] - (x, y)).max(axis=1) <= VIEW_M * 1.2)
    for i in near:
        ax.plot(
            *trace.pos[t, i],
            marker=style.marker(roles[i]),
            ms=8 if i == robot else 6,
            mfc=colors[t, i],
            mec="#d62728" if i == robot else "black",
            mew=1.6 if i == robot else 0.6,
            ls="",
            zorder=3,
        )
    ax.set_xlim(x - VIEW_M, x + VIEW_M)
    ax.set_ylim(y - VIEW_M, y + VIEW_M)
    ax.set_aspect("equal")
    ax.set_facecolor("#fbfbf8")
    ax.tick_params(labelsize=7)
    ax.set_xlabel("x (m)", fontsize=7)
    # The length of a vector of 1, for reading the arrows.
    ax.plot(
        [x - VIEW_M * 0.9, x - VIEW_M * 0.9 + min(per, VIEW_M * 1.7)],
        [y - VIEW_M * 0.88] * 2,
        color="0.2",
        lw=1.2,
    )
    ax.text(x - VIEW_M * 0.9, y - VIEW_M * 0.82, "1.0", fontsize=7, color="0.2")


def _arrow(ax, origin, delta, color: str, width: float) -> None:
    if float(np.hypot(*delta)) == 0:
        return
    limit = VIEW_M * 0.95
    length = float(np.hypot(*delta))
    if length > limit:  # cut at the snapshot's edge
        delta = np.asarray(delta) * (limit / length)
    ax.annotate(
        "",
        xy=(origin[0] + delta[0], origin[1] + delta[1]),
        xytext=(origin[0], origin[1]),
        arrowprops={
            "arrowstyle": "-|>",
            "color": color,
            "lw": width,
            "shrinkA": 0,
            "shrinkB": 0,
            "mutation_scale": 9,
        },
        zorder=4,
    )


def write_vector_plot(
    trace: Trace,
    robot: int,
    out: str | Path,
    steps: list[int] | None = None,
    style=None,
    where: str = "trace",
) -> Path:
    """Save the vectors figure of `robot` (format from the suffix: png, svg, pdf)."""
    out = Path(out)
    fmt = check_figure_path(out)
    check_request(trace, robot, steps, where)
    fig = plot_vectors(trace, robot, steps, style)
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=150, bbox_inches="tight", pad_inches=0.08)
    write_atomic(out, buf.getvalue())
    return out


__all__ = ["check_request", "choose_steps", "plot_vectors", "write_vector_plot"]
