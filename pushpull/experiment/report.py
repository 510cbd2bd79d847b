"""`pushpull experiment report`: report.md and figures from one or more results folders.

The first folder is the run the tables describe. Further folders (the same experiment run with
other seeds) are checked against the same findings and targets, in one table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from pushpull.experiment import stats
from pushpull.experiment.analysis import (
    MEAN_TOLERANCE,
    Analysis,
    CellRow,
    Check,
    Run,
    analyse,
    fmt_p,
    read_run,
)
from pushpull.experiment.figures import (
    _save,
    conditions_figure,
    proportion_figure,
    steps_figure,
)
from pushpull.experiment.published import Published, published
from pushpull.output import write_atomic


@dataclass
class ReportOutcome:
    """What was written, and how the main run fared."""

    report: Path
    figures: list[Path]
    checks: list[Check]


def _f(x: float, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return f"{x:.{digits}f}"


def _summary(s: stats.Summary | None) -> str:
    if s is None or s.n == 0:
        return "–"
    return f"{_f(s.mean)}/{_f(s.median)} ({_f(s.sd)})"


def _paper(cell: list[float | None] | None) -> str:
    if cell is None:
        return "–"
    mean, median, sd = cell
    return f"{mean:g}/{median:g}" + (f" ({sd:g})" if sd is not None else " (sd not given)")


def _status(c: Check) -> str:
    if c.met is None:
        return "not checked"
    return "met" if c.met else "**missed**"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return [*out, ""]


def _env(pub: Published, obstacle: str) -> str:
    return pub.obstacles.get(obstacle, obstacle)


def _checks_section(a: Analysis) -> list[str]:
    rows = [
        [str(i), c.kind, c.what, c.paper, c.here, _status(c), c.gap or ""]
        for i, c in enumerate(a.checks, 1)
    ]
    return _table(["#", "kind", "check", "paper", "this run", "status", "gap"], rows)


def _chance_section(a: Analysis) -> list[str]:
    c = a.chance
    if c is None:
        return []
    ranked = sorted(zip(c.per_cell, a.chance_cells, strict=True), key=lambda x: -x[0])
    prone = ", ".join(
        f"{m} marks, obstacle {o}, {t} ({100 * share:.0f}%)" for share, (m, o, t) in ranked[:3]
    )
    return [
        f"How often chance alone misses the means target: resampling each of the "
        f"{len(c.per_cell)} cells' trials of this run into two sets (as many trials as here, "
        f"and as the paper's), as though the paper's runs had come from exactly this model "
        f"({c.draws:,} draws), {c.expected:.1f} of the {len(c.per_cell)} means differ by more "
        f"than {MEAN_TOLERANCE:.2f} on average, and all are within in {100 * c.all_within:.0f}% "
        f"of draws. The cells most prone to it: {prone}.",
        "",
    ]


def _seeds_section(main: Analysis, others: list[Analysis]) -> list[str]:
    runs = [main, *others]
    header = ["check", *(f"seed {r.run.manifest['seed']}" for r in runs)]
    rows = []
    for i, c in enumerate(main.checks):
        row = [c.key]
        for r in runs:
            other = r.checks[i] if i < len(r.checks) else None
            row.append(_status(other) if other else "–")
        rows.append(row)
    return _table(header, rows)


def _proportion_section(a: Analysis, pub: Published, marks: int) -> list[str]:
    rows: list[list[str]] = []
    cell: CellRow
    for cell in a.tables.get(marks, []):
        d = cell.difference
        flag = "" if d is None or abs(d) <= MEAN_TOLERANCE + 1e-12 else " ✗"
        rows.append(
            [
                _env(pub, cell.obstacle),
                cell.team,
                str(cell.here.n) if cell.here else "0",
                _summary(cell.here),
                _paper(cell.paper),
                (f"{d:+.3f}" if d is not None else "–") + flag,
            ]
        )
    return _table(
        [
            "environment",
            "team",
            "n",
            "this run: mean/median (sd)",
            "paper: mean/median (sd)",
            "difference of means",
        ],
        rows,
    )


def _steps_section(a: Analysis, pub: Published) -> list[str]:
    out = []
    for s in a.steps:
        title = _env(pub, s.obstacle)
        note = (
            "" if s.paper else " (not among the paper's tables; it found no significant difference)"
        )
        out += [f"**{title}**{note}", ""]
        rows = []
        for team, here, paper in (
            ("1P1S", s.one, s.paper.one if s.paper else None),
            ("1P2S", s.two, s.paper.two if s.paper else None),
        ):
            diff = "–"
            if paper is not None and here.n:
                diff = f"{here.median - paper.median:+.1f} ({100 * (here.median / paper.median - 1):+.1f}%)"
            rows.append(
                [
                    team,
                    str(here.n),
                    _f(here.median, 1),
                    _f(here.sd, 1),
                    f"{paper.median:g} ({paper.sd:g}, n = {paper.n})" if paper else "–",
                    diff,
                ]
            )
        out += _table(
            ["team", "n", "median steps", "sd", "paper: median (sd, n)", "difference of medians"],
            rows,
        )
        paper_test = f"U = {s.paper.U:g}, p = {fmt_p(s.paper.p)}" if s.paper else "–"
        out += [
            f"Mann-Whitney U (two-sided): this run U = {_f(s.test.statistic, 1)}, "
            f"p = {fmt_p(s.test.p)}{' (' + s.test.note + ')' if s.test.note else ''}; "
            f"paper {paper_test}.",
            "",
        ]
    return out


def _kruskal_section(a: Analysis, pub: Published) -> list[str]:
    rows = []
    for s in a.kruskal:
        rows.append(
            [
                str(s.marks),
                _env(pub, s.obstacle),
                ", ".join(s.groups),
                _f(s.test.statistic, 2),
                fmt_p(s.test.p) + (f" ({s.test.note})" if s.test.note else ""),
                "yes" if s.push_pull_better() else "no",
            ]
        )
    out = _table(
        ["marks", "environment", "groups", "H", "p", "push + pull beats every pull-only team"],
        rows,
    )
    out += [
        "Post hoc: every pair of the groups by two-sided Mann-Whitney U, the p-values of each "
        "(environment, marks) family adjusted by Holm's method (family-wise error rate .05).",
        "",
    ]
    pairs = []
    for s in a.kruskal:
        mean = {k: sum(v) / len(v) for k, v in s.groups.items()}
        for p in s.pairs:
            pairs.append(
                [
                    str(s.marks),
                    _env(pub, s.obstacle),
                    f"{p.a} vs {p.b}",
                    f"{_f(mean[p.a])} vs {_f(mean[p.b])}",
                    _f(p.test.statistic, 1),
                    fmt_p(p.test.p),
                    fmt_p(p.p_adjusted),
                ]
            )
    out += _table(["marks", "environment", "pair", "means", "U", "p", "Holm p"], pairs)
    return out


def _marks_section(a: Analysis, pub: Published) -> list[str]:
    rows = [
        [
            _env(pub, m.obstacle),
            m.team,
            _summary(m.four),
            _summary(m.twelve),
            _f(m.test.statistic, 1),
            fmt_p(m.test.p),
        ]
        for m in a.marks
    ]
    return _table(["environment", "team", "4 marks: mean/median (sd)", "12 marks", "U", "p"], rows)


def _conditions_section(a: Analysis) -> list[str]:
    run = a.run
    factors = run.factors
    by: dict[int, list] = {}
    for t in run.trials:
        by.setdefault(t.condition, []).append(t)
    rows = []
    for c in run.manifest["conditions"]:
        ts = by.get(c["index"], [])
        s = stats.describe([t.proportion for t in ts])
        steps = stats.describe([t.steps_all for t in ts if t.steps_all is not None])
        rows.append(
            [
                str(c["index"]),
                *(c["labels"].get(f, "") for f in factors),
                str(len(ts)),
                _f(s.mean),
                _f(s.median),
                _f(s.sd),
                str(steps.n),
                _f(steps.median, 1),
            ]
        )
    return _table(
        [
            "condition",
            *factors,
            "trials",
            "mean proportion",
            "median",
            "sd",
            "all in",
            "median steps (all in)",
        ],
        rows,
    )


def render(a: Analysis, pub: Published, others: list[Analysis], figures: list[Path]) -> str:
    """The text of report.md."""
    m = a.run.manifest
    done = len(a.run.trials)
    lines = [
        f"# Replication report: {m.get('name', 'experiment')}",
        "",
        f"Results in `{a.run.folder}`: {done} of {a.run.expected} trials"
        + ("" if a.run.complete else " (**incomplete**: finish the run first)")
        + f"; {len(m['conditions'])} conditions, {m['trials']} trials each, seed {m['seed']}, "
        f"step limit {m['steps'] if m['steps'] is not None else 'from the scenario'}; "
        f"pushpull {m.get('pushpull', '?')}. Experiment file `{m['experiment']}`.",
        "",
        f"Published values: {pub.source}",
        "",
        "Differences are this run minus the paper. Statistics: scipy.stats (Mann-Whitney U "
        "two-sided, U the smaller of U1 and U2; Kruskal-Wallis H with tie correction; sample "
        "standard deviations, ddof = 1).",
        "",
    ]
    if a.unmatched:
        lines += [
            "The paper's tables and checks are left out: " + a.unmatched + ".",
            "",
        ]
    else:
        lines += ["## Targets and findings", "", *_checks_section(a), *_chance_section(a)]
        if others:
            lines += ["### The same checks for other seeds", "", *_seeds_section(a, others)]
            keys = [c["key"] for c in m["conditions"]]
            for o in others:
                om = o.run.manifest
                if om.get("name") != m.get("name") or [c["key"] for c in om["conditions"]] != keys:
                    lines += [
                        f"Note: `{o.run.folder}` holds another experiment "
                        f"({om.get('name')}, {len(om['conditions'])} conditions).",
                        "",
                    ]
                elif not o.run.complete:
                    lines += [f"Note: `{o.run.folder}` is incomplete.", ""]
        lines += ["## Table 1: proportion of 4 marks moved to the goal", ""]
        lines += _proportion_section(a, pub, 4)
        lines += ["## Table 2: proportion of 12 marks moved to the goal", ""]
        lines += _proportion_section(a, pub, 12)
        lines += ["## Tables 3 and 4: steps to move all 4 marks to the goal", ""]
        lines += [
            "Trials where every mark arrived; 1 pusher with 1 shill against 1 pusher with 2.",
            "",
        ]
        lines += _steps_section(a, pub)
        lines += [
            "## Kruskal-Wallis per (environment, marks), conditions with shills",
            "",
        ]
        lines += _kruskal_section(a, pub)
        lines += ["## 4 marks against 12 (Mann-Whitney U, two-sided)", ""]
        lines += _marks_section(a, pub)
    lines += ["## Every condition", "", *_conditions_section(a)]
    lines += ["## Figures", ""]
    for f in figures:
        if f.suffix == ".png":
            lines += [f"![{f.stem}]({f.name})", ""]
    return "\n".join(lines).rstrip() + "\n"


def _number(label: str) -> float | None:
    try:
        return float(label)
    except ValueError:
        return None


def sweep_figures(run: Run, folder: Path) -> list[Path]:
    """For each factor whose labels are all numbers: outcome against its values (sweep_NAME).

    Left, the mean proportion in the goal (± sd); right, the mean steps to all in the goal over
    the trials where all arrived (± sd). One line per combination of the other factors' levels.
    """
    from matplotlib.figure import Figure

    out: list[Path] = []
    for factor, labels in run.manifest.get("factors", {}).items():
        values = [_number(lb) for lb in labels]
        if len(labels) < 2 or any(v is None for v in values):
            continue
        lines: dict[str, dict[float, list]] = {}
        for t in run.trials:
            rest = ", ".join(f"{k} {v}" for k, v in t.labels.items() if k != factor)
            lines.setdefault(rest, {}).setdefault(float(t.labels[factor]), []).append(t)
        fig = Figure(figsize=(9, 3.6), layout="constrained")
        left, right = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
        for name, by in sorted(lines.items()):
            xs = sorted(by)
            for ax, pick in (
                (left, lambda ts: [t.proportion for t in ts]),
                (right, lambda ts: [t.steps_all for t in ts if t.steps_all is not None]),
            ):
                ss = [stats.describe(pick(by[x])) for x in xs]
                sd = [0.0 if math.isnan(s.sd) else s.sd for s in ss]
                ax.errorbar(xs, [s.mean for s in ss], yerr=sd, marker="o", capsize=3, label=name)
        left.set_ylim(0, 1.05)
        left.set_ylabel("proportion in the goal (mean ± sd)")
        right.set_ylabel("steps to all in the goal (mean ± sd)")
        for ax in (left, right):
            ax.set_xlabel(factor)
        if len(lines) > 1:
            left.legend(fontsize=7)
        fig.suptitle(f"Outcome against {factor}")
        out += _save(fig, folder, f"sweep_{factor}")
    return out


def write_report(folders: list[Path], out: Path) -> ReportOutcome:
    """Write report.md and the figures for the run in folders[0] (others: other seeds)."""
    pub = published()
    main = analyse(read_run(folders[0]), pub)
    others = [analyse(read_run(f), pub) for f in folders[1:]]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figures: list[Path] = []
    if not main.unmatched:
        for marks in (4, 12):
            figures += proportion_figure(main, pub, marks, out)
        for obstacle in ("none", "small"):
            figures += steps_figure(main, obstacle, out)
    else:
        figures += sweep_figures(main.run, out)
    figures += conditions_figure(main.run, out)
    path = out / "report.md"
    write_atomic(path, render(main, pub, others, figures).encode("utf-8"))
    return ReportOutcome(path, figures, main.checks)
