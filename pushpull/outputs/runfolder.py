"""A run's folder: summary.json, trace.csv, trajectories.png and vectors.npz, each written whole."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pushpull.errors import Problem, SpecError
from pushpull.escaping import csv_cell
from pushpull.outputs.files import write_atomic

if TYPE_CHECKING:
    from pushpull.runtime.engine import RunResult
    from pushpull.spec.compile import Team


def trace_csv(team: Team, result: RunResult, trial: int = 0) -> bytes:
    """One row per agent per step: step, agent, role, x, y, state.

    The role and state names (text from the mission and scenario files) are written through
    `pushpull.escaping.csv_cell`, so that a spreadsheet shows a name beginning with `=`, `+`,
    `-` or `@` as text, with a leading `'`; the numbers are written as they are. A reader
    compares a name's cell with `csv_cell` of the name summary.json gives, never strips it.
    """
    assert result.trace_pos is not None and result.trace_state is not None
    roles = [csv_cell(r.name) for r in team.roles for _ in range(r.agents.stop - r.agents.start)]
    names: list[object] = [""] * len(
        team.state_names
    )  # by global state id (a role's own, not "role.state")
    for r in team.roles:
        for k, state in enumerate(r.state_names):
            names[r.first_state + k] = csv_cell(state)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["step", "agent", "role", "x", "y", "state"])
    pos, st = result.trace_pos[:, trial], result.trace_state[:, trial]
    for t in range(pos.shape[0]):
        for i, role in enumerate(roles):
            w.writerow([t, i, role, f"{pos[t, i, 0]:.4f}", f"{pos[t, i, 1]:.4f}", names[st[t, i]]])
    return buf.getvalue().encode()


def trajectories_png(team: Team, result: RunResult, trial: int = 0) -> bytes:
    """A plot of every agent's path over the arena, with regions and obstacles, in the colours
    of every other view (pushpull.views.style).

    Names (the title's scenario, the legend's roles and states) are drawn as text
    (`views.style.plain_text`)."""
    from pushpull.views.style import plain_text

    return plain_text(_trajectories_png)(team, result, trial)


def _trajectories_png(team: Team, result: RunResult, trial: int) -> bytes:
    from matplotlib.figure import Figure

    from pushpull.outputs.trace import Trace
    from pushpull.views.style import default_style
    from pushpull.views.traceplot import draw_arena, draw_paths, figure_aspect, legend_handles

    trace = Trace.from_run(team, result, trial)
    style = default_style()
    fig = Figure(figsize=(10, 10 * figure_aspect(team.world.bounds) + 1.2), dpi=150)
    ax = fig.subplots()
    draw_arena(ax, trace.world)
    draw_paths(ax, trace, style)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(trace.title)
    handles = legend_handles(trace, style)
    ax.legend(handles=handles, loc="lower right", fontsize=8, ncol=min(len(handles), 4))
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    return buf.getvalue()


#: The files a run folder holds (vectors.npz only when the run recorded vectors).
RUN_FILES = ("summary.json", "trace.csv", "trajectories.png", "vectors.npz")


def check_run_folder(out: Path, force: bool = False) -> None:
    """Refuse an `out` that holds an earlier run's files unless `force`: nothing is replaced
    silently. A SpecError names the files found."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SpecError([Problem(str(out), 0, 0, "is a file, not a folder; give another --out")])
    found = [n for n in RUN_FILES if (out / n).exists()] if out.is_dir() else []
    if found and not force:
        raise SpecError(
            [
                Problem(
                    str(out),
                    0,
                    0,
                    f"holds an earlier run ({', '.join(found)}); give another --out, or add "
                    "--force to replace it",
                )
            ]
        )


def write_run(out: Path, summary: dict[str, Any], team: Team, result: RunResult) -> list[Path]:
    """Write summary.json, trace.csv and trajectories.png into `out`, and vectors.npz when the
    run recorded its behaviours' vectors."""
    from pushpull.outputs.vectors import FILE, Vectors

    files = {
        "summary.json": (json.dumps(summary, indent=2) + "\n").encode(),
        "trace.csv": trace_csv(team, result),
        "trajectories.png": trajectories_png(team, result),
    }
    vectors = Vectors.from_run(team, result)
    if vectors is not None:
        files[FILE] = vectors.to_bytes()
    else:  # a vectors.npz left from an earlier run in this folder would not match the trace
        (out / FILE).unlink(missing_ok=True)
    written: list[Path] = []
    for name, data in files.items():
        try:
            write_atomic(out / name, data)
        except SpecError as exc:
            saved = ", ".join(p.name for p in written) or "none of the run's files"
            [p] = exc.problems
            raise SpecError(
                [Problem(p.file, 0, 0, f"{p.message}; written before it: {saved}")]
            ) from None
        written.append(out / name)
    return written


__all__ = ["RUN_FILES", "check_run_folder", "trace_csv", "trajectories_png", "write_run"]
