"""The report's figures, after the paper's Figures 5-8, each written as PNG and SVG."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure

from pushpull.experiment import stats
from pushpull.experiment.analysis import OBSTACLES, TEAMS_WITH_SHILLS, Analysis, Run
from pushpull.experiment.published import Published
from pushpull.outputs.files import write_atomic
from pushpull.views.style import plain_text

TEAMS = (*TEAMS_WITH_SHILLS, "1P")
FORMATS = ("png", "svg")
#: The paper's values: open diamonds, unlike anything drawn for the run (bars, lines, boxes).
PAPER_MARK: dict[str, Any] = {
    "marker": "D",
    "markersize": 7,
    "markerfacecolor": "white",
    "markeredgecolor": "black",
    "markeredgewidth": 1.5,
    "linestyle": "none",
    "zorder": 5,
}


def _save(fig: Figure, folder: Path, stem: str) -> list[Path]:
    out = []
    with mpl.rc_context({"svg.hashsalt": "pushpull", "svg.fonttype": "none"}):
        for ext in FORMATS:
            path = folder / f"{stem}.{ext}"
            meta = {"Date": None} if ext == "svg" else {}
            buf = io.BytesIO()
            fig.savefig(buf, format=ext, dpi=120, bbox_inches="tight", metadata=meta)
            write_atomic(path, buf.getvalue())
            out.append(path)
    return out


@plain_text
def proportion_figure(a: Analysis, pub: Published, marks: int, folder: Path) -> list[Path]:
    """Figures 5 (4 marks) and 6 (12 marks): mean proportion moved per condition."""
    fig = Figure(figsize=(8, 4.2))
    ax = fig.add_subplot()
    width = 0.8 / len(TEAMS)
    x = np.arange(len(OBSTACLES))
    for i, team in enumerate(TEAMS):
        mean: list[float] = []
        sd: list[float] = []
        paper: list[float] = []
        for obstacle in OBSTACLES:
            trials = a.cells.get((marks, obstacle, team), [])
            s = stats.describe([t.proportion for t in trials])
            mean.append(s.mean)
            sd.append(0.0 if np.isnan(s.sd) else s.sd)
            cell = pub.cell(marks, obstacle, team)
            value = cell[0] if cell else (0.0 if team == "1P" else np.nan)
            paper.append(np.nan if value is None else value)  # unprinted: no mark
        pos = x - 0.4 + width * (i + 0.5)
        ax.bar(pos, mean, width, label=team, color=f"C{i}", alpha=0.85)
        ax.errorbar(pos, mean, yerr=sd, fmt="none", ecolor="0.35", elinewidth=1, capsize=0)
        ax.plot(pos, paper, label="paper's mean" if i == 0 else None, **PAPER_MARK)
    ax.set_xticks(x, [pub.obstacles.get(o, o) for o in OBSTACLES])
    ax.set_ylim(0, 1.3)
    ax.set_ylabel("proportion of marks in the goal")
    ax.set_title(f"Mean proportion of {marks} marks moved (bars: this run, lines ± sd)")
    ax.legend(ncol=len(TEAMS) + 1, fontsize=8, loc="upper center")
    return _save(fig, folder, f"proportion_{marks}_marks")


@plain_text
def steps_figure(a: Analysis, obstacle: str, folder: Path) -> list[Path]:
    """Figures 7 (no object) and 8 (small object): steps to move all 4 marks, 1 vs 2 shills."""
    comp = next((s for s in a.steps if s.obstacle == obstacle), None)
    fig = Figure(figsize=(5, 4))
    ax = fig.add_subplot()
    data, labels, paper = [], [], []
    for team, label, field in (("1P1S", "1 shill", "one"), ("1P2S", "2 shills", "two")):
        trials = a.cells.get((4, obstacle, team), [])
        data.append([t.steps_all for t in trials if t.steps_all is not None])
        labels.append(f"{label}\n(n = {len(data[-1])})")
        cell = getattr(comp.paper, field) if comp and comp.paper else None
        paper.append(cell.median if cell else np.nan)
    if any(data):
        ax.boxplot([d if d else [np.nan] for d in data], tick_labels=labels)
    else:
        ax.set_xticks([1, 2], labels)
    ax.plot([1, 2], paper, label="paper's median", **PAPER_MARK)
    ax.set_ylabel("steps until every mark is in the goal")
    name = {"none": "no object", "small": "small object", "large": "big object"}[obstacle]
    ax.set_title(f"Steps to move all 4 marks ({name}, with the pusher)")
    ax.legend(fontsize=8)
    stem = {"none": "steps_no_obstacle", "small": "steps_small_obstacle"}.get(
        obstacle, f"steps_{obstacle}_obstacle"
    )
    return _save(fig, folder, stem)


@plain_text
def conditions_figure(run: Run, folder: Path) -> list[Path]:
    """Mean proportion moved in every condition of the run (any experiment)."""
    by: dict[int, list[float]] = {}
    titles: dict[int, str] = {}
    for t in run.trials:
        by.setdefault(t.condition, []).append(t.proportion)
        titles[t.condition] = ", ".join(f"{k} {v}" for k, v in t.labels.items()) or "base"
    conds = sorted(by)
    fig = Figure(figsize=(7, 0.25 * len(conds) + 1.2))
    ax = fig.add_subplot()
    summaries = [stats.describe(by[c]) for c in conds]
    y = np.arange(len(conds))
    ax.barh(
        y,
        [s.mean for s in summaries],
        xerr=[0.0 if np.isnan(s.sd) else s.sd for s in summaries],
        capsize=2,
        color="C0",
    )
    ax.set_yticks(y, [titles[c] for c in conds], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(0, 1.1)
    ax.set_xlabel("mean proportion of marks in the goal (± sd)")
    ax.set_title("Every condition")
    return _save(fig, folder, "conditions")
