"""Writing a run's files: summary.json, trace.csv and a trajectory plot, each written whole."""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pushpull.errors import Problem, SpecError

if TYPE_CHECKING:  # the commands that only check their outputs need neither
    from pushpull.runtime.engine import RunResult
    from pushpull.spec.compile import Team


def format_from_suffix(path: str | Path, formats, what: str) -> str:
    """The format named by `path`'s suffix; a SpecError naming `formats` when it is not one."""
    fmt = Path(path).suffix.lower().lstrip(".")
    if fmt not in formats or Path(path).is_dir():
        known = ", ".join(f".{f}" for f in formats)
        if Path(path).is_dir():
            why = "is a folder"
        elif not fmt:
            why = "has no suffix to say the format"
        else:
            why = f"cannot write {what} as '.{fmt}'"
        message = f"{why}; name a file ending in {known}"
        raise SpecError([Problem(str(path), 0, 0, message)])
    return fmt


def write_atomic(path: Path, data: bytes) -> None:
    """Write a file so that it is either absent, or complete: never half written.

    A failure to write (a full disk, no permission) is a SpecError naming the file, its size,
    and that the file was left as it was.
    """
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as exc:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise SpecError(
            [
                Problem(
                    str(path),
                    0,
                    0,
                    f"cannot write the file ({len(data):,} bytes): {exc.strerror or exc}; it is "
                    "left as it was",
                )
            ]
        ) from None
    except BaseException:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise


def check_new_files(paths: list[str | Path], force: bool, flag: str) -> None:
    """Refuse, before any work, to replace files that exist unless `force`: nothing is
    replaced silently. `flag` names the option that gave the paths, for the message."""
    found = [Path(p) for p in paths if os.path.lexists(p) and not Path(p).is_dir()]
    if found and not force:
        raise SpecError(
            [
                Problem(
                    str(p),
                    0,
                    0,
                    f"exists; give another {flag}, or add --force to replace it",
                )
                for p in found
            ]
        )


def trace_csv(team: Team, result: RunResult, trial: int = 0) -> bytes:
    """One row per agent per step: step, agent, role, x, y, state."""
    assert result.trace_pos is not None and result.trace_state is not None
    roles = [r for r in team.roles for _ in range(r.agents.stop - r.agents.start)]
    names = [n.split(".", 1)[1] for n in team.state_names]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["step", "agent", "role", "x", "y", "state"])
    pos, st = result.trace_pos[:, trial], result.trace_state[:, trial]
    for t in range(pos.shape[0]):
        for i, role in enumerate(roles):
            w.writerow(
                [t, i, role.name, f"{pos[t, i, 0]:.4f}", f"{pos[t, i, 1]:.4f}", names[st[t, i]]]
            )
    return buf.getvalue().encode()


def trajectories_png(team: Team, result: RunResult, trial: int = 0) -> bytes:
    """A plot of every agent's path over the arena, with regions and obstacles, in the colours
    of every other view (pushpull.views.style)."""
    from matplotlib.figure import Figure

    from pushpull.views.style import default_style
    from pushpull.views.traceplot import (
        Trace,
        draw_arena,
        draw_paths,
        figure_aspect,
        legend_handles,
    )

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


__all__ = [
    "RUN_FILES",
    "check_new_files",
    "check_run_folder",
    "format_from_suffix",
    "trace_csv",
    "trajectories_png",
    "write_atomic",
    "write_run",
]
