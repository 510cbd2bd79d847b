"""`pushpull experiment report`: report.md and figures from one or more results folders.

The report opens with the verdict over every folder given (pooled; see verdict.py) in plain
words, then its evidence: each cell's z test and the findings at each seed. The paper's tables
that follow describe the first folder's run.

Every name in it (the experiment's, its factors' and their labels, the folders', the obstacles'
and every text of the checks that quotes them) comes from files a user may have been sent, and
is written through `pushpull.escaping.markdown_text`: no raw HTML, no `|` that adds a cell, no
emphasis, link or heading of its own. Table cells are escaped unless they are `Md`, the
Markdown the report writes itself (its numbers, keys and **emphasis**).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from pushpull.escaping import markdown_text
from pushpull.experiment import stats
from pushpull.experiment.analysis import (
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
from pushpull.experiment.verdict import CELLS, FINDINGS, MIN_TRIALS, Verdict, verdict
from pushpull.outputs.files import write_atomic


class Md(str):
    """Markdown the report makes itself (numbers, its own keys, emphasis), written as it is.
    Any other text placed in a table goes through `markdown_text`."""


def _md(text: str) -> str:
    """`text` for report.md: as it is if it is `Md`, else escaped (`markdown_text`)."""
    return text if isinstance(text, Md) else markdown_text(text)


@dataclass
class ReportOutcome:
    """What was written, and how the main run fared."""

    report: Path
    figures: list[Path]
    checks: list[Check]
    verdict: Verdict | None = None


def _f(x: float, digits: int = 3) -> Md:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return Md("–")
    return Md(f"{x:.{digits}f}")


def _p(p: float) -> Md:
    return Md(fmt_p(p))


def _summary(s: stats.Summary | None) -> Md:
    if s is None or s.n == 0:
        return Md("–")
    return Md(f"{_f(s.mean)}/{_f(s.median)} ({_f(s.sd)})")


def _paper(cell: list[float | None] | None) -> Md:
    if cell is None:
        return Md("–")
    mean, median, sd = cell
    return Md(f"{mean:g}/{median:g}" + (f" ({sd:g})" if sd is not None else " (sd not given)"))


def _status(c: Check) -> Md:
    if c.met is None:
        return Md("not checked")
    return Md("met" if c.met else "**missed**")


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    """A Markdown table; every cell that is not `Md` escaped (`markdown_text`)."""
    out = ["| " + " | ".join(map(_md, header)) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(map(_md, r)) + " |" for r in rows]
    return [*out, ""]


def _env(pub: Published, obstacle: str) -> str:
    """The paper's name of an obstacle label (plain text: escaped where it is written)."""
    return pub.obstacles.get(obstacle, obstacle)


def _checks_section(a: Analysis) -> list[str]:
    rows = [
        # What is checked and what the paper says are pushpull's words (see analysis.Check);
        # what this run gives, and the gap, quote the run's labels: escaped.
        [str(i), c.kind, Md(c.what), Md(c.paper), c.here, _status(c), c.gap or ""]
        for i, c in enumerate(a.checks, 1)
    ]
    return _table([Md("#"), "kind", "check", "paper", "this run", "status", "gap"], rows)


def _seeds_section(main: Analysis, others: list[Analysis]) -> list[str]:
    runs = [main, *others]
    header = ["check", *(f"seed {r.run.manifest['seed']}" for r in runs)]
    rows = []
    for i, c in enumerate(main.checks):
        row = [Md(c.key)]  # the report's own keys
        for r in runs:
            other = r.checks[i] if i < len(r.checks) else None
            row.append(_status(other) if other else Md("–"))
        rows.append(row)
    return _table(header, rows)


def _proportion_section(a: Analysis, pub: Published, marks: int) -> list[str]:
    rows: list[list[str]] = []
    cell: CellRow
    for cell in a.tables.get(marks, []):
        d = cell.difference
        rows.append(
            [
                _env(pub, cell.obstacle),
                cell.team,
                str(cell.here.n) if cell.here else "0",
                _summary(cell.here),
                _paper(cell.paper),
                Md(f"{d:+.3f}") if d is not None else Md("–"),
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
        out += [f"**{markdown_text(title)}**{note}", ""]
        rows = []
        for team, here, paper in (
            ("1P1S", s.one, s.paper.one if s.paper else None),
            ("1P2S", s.two, s.paper.two if s.paper else None),
        ):
            diff = Md("–")
            if paper is not None and here.n:
                diff = Md(
                    f"{here.median - paper.median:+.1f} "
                    f"({100 * (here.median / paper.median - 1):+.1f}%)"
                )
            rows.append(
                [
                    team,
                    str(here.n),
                    _f(here.median, 1),
                    _f(here.sd, 1),
                    Md(f"{paper.median:g} ({paper.sd:g}, n = {paper.n})") if paper else Md("–"),
                    diff,
                ]
            )
        out += _table(
            ["team", "n", "median steps", "sd", "paper: median (sd, n)", "difference of medians"],
            rows,
        )
        paper_test = f"U = {s.paper.U:g}, p = {fmt_p(s.paper.p)}" if s.paper else "–"
        note = f" ({markdown_text(s.test.note)})" if s.test.note else ""
        out += [
            f"Mann-Whitney U (two-sided): this run U = {_f(s.test.statistic, 1)}, "
            f"p = {fmt_p(s.test.p)}{note}; paper {paper_test}.",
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
                Md(fmt_p(s.test.p) + (f" ({markdown_text(s.test.note)})" if s.test.note else "")),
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
                    Md(f"{_f(mean[p.a])} vs {_f(mean[p.b])}"),
                    _f(p.test.statistic, 1),
                    _p(p.test.p),
                    _p(p.p_adjusted),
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
            _p(m.test.p),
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


def _cell_name(pub: Published, key) -> str:
    """A cell in words, for report.md (escaped)."""
    marks, obstacle, team = key
    return markdown_text(f"{marks} marks, {_env(pub, obstacle).lower()}, {team}")


def summary(v: Verdict, pub: Published) -> list[str]:
    """The verdict in plain words: what matches, what does not, and what to do next."""
    t = v.test
    if t is None:
        return ["**Verdict: not judged.** No folder holds the paper's cells.", ""]
    seeds = ", ".join(str(s) for s in v.seeds)
    pooled = (
        f"{len(v.runs)} seed{'s' if len(v.runs) != 1 else ''} ({seeds}) pooled, "
        f"{v.min_trials} or more trials per cell"
    )
    head = {True: "matches the paper", False: "does not match the paper", None: "not judged"}
    out = [f"**Verdict: the replication {head[v.matches]}** ({pooled})."]
    together = (
        f"Taken together, the {t.df} published means differ from this model's "
        + ("no more than chance explains" if t.x2 <= t.critical else "by more than chance explains")
        + f": X2 = {t.x2:.1f} against a limit of {t.critical:.2f} (p = {t.p:.2g})."
    )
    out.append(together)
    holm = sorted(v.holm_cells, key=lambda c: -abs(c.test.z))
    if holm:
        listed = "; ".join(
            f"{_cell_name(pub, c.key)}: {c.test.mean_run:.3f} against the paper's "
            f"{c.test.mean_paper:.3f} (z = {c.test.z:+.1f})"
            for c in holm
        )
        out.append(
            f"{len(holm)} of the {len(v.cells)} means differ significantly on their own "
            f"(Holm's correction over the {len(v.cells)} tests): {listed}."
        )
    else:
        out.append("No single mean differs significantly after Holm's correction.")
    worst = sorted(v.cells, key=lambda c: -c.test.z * c.test.z)[:3]
    if worst and t.x2 > t.critical:
        share = sum(c.test.z**2 for c in worst) / t.x2 if t.x2 else 0.0
        out.append(
            f"The three largest contributions ({', '.join(_cell_name(pub, c.key) for c in worst)}) "
            f"make {100 * share:.0f}% of X2."
        )
    missed = v.findings_missed()
    if v.findings < FINDINGS:
        out.append(f"Only {v.findings} of the paper's six findings can be checked in this design.")
    elif missed:
        by: dict[str, list[str]] = {}
        for seed, key in missed:
            by.setdefault(key, []).append(str(seed))
        out.append(
            "Findings that fail: "
            + "; ".join(
                f"`{k}` at seed{'s' if len(ss) > 1 else ''} {', '.join(ss)}" for k, ss in by.items()
            )
            + f"; the other {v.findings - len(by)} hold at every seed."
        )
    else:
        out.append(f"All {v.findings} findings hold at every seed.")
    if len(v.cells) < CELLS:
        out.append(f"The run has {len(v.cells)} of the paper's {CELLS} cells, so it is not judged.")
    if v.cells and v.min_trials < MIN_TRIALS:
        out.append(
            f"A cell has {v.min_trials} trials; the verdict needs {MIN_TRIALS}: give the report a "
            "run of the experiment at another seed as well (`experiment run ... --seed N`)."
        )
    if v.left_out:  # each names a folder and why: escaped, its `code` marks shown as they are
        out.append("Not pooled: " + "; ".join(markdown_text(x) for x in v.left_out) + ".")
    return [" ".join(out), ""]


def _verdict_section(v: Verdict, pub: Published) -> list[str]:
    yes = {True: Md("met"), False: Md("**missed**"), None: Md("not judged")}
    # A criterion is pushpull's words and numbers (verdict.Verdict.criteria): written as it is.
    rows = [[Md(c), yes[m], h] for c, m, h in v.criteria]
    out = _table(["criterion", "status", "these runs"], rows)
    out += [
        "Per cell, z = (mean here - paper's mean) / sqrt(sd_here^2 / n_here + sd_paper^2 / "
        f"{pub.trials}), with the standard error floored at one mark in one trial, "
        f"1 / (marks x {pub.trials}); where the paper prints no sd (marked *) this run's stands "
        "in. p is two-sided (normal); Holm p is adjusted over all the cells together.",
        "",
    ]
    rows = []
    for c in v.cells:
        t = c.test
        rows.append(
            [
                str(c.key[0]),
                _env(pub, c.key[1]),
                c.key[2],
                str(t.n_run),
                Md(f"{t.mean_run:.3f} ({t.sd_run:.3f})"),
                Md(f"{t.mean_paper:.3f} ({t.sd_paper:.3f}{'' if c.paper_sd_printed else '*'})"),
                Md(f"{t.se:.4f}"),
                Md(f"{t.z:+.2f}"),
                _p(t.p),
                Md(fmt_p(t.p_holm) + (" ✗" if c.significant else "")),
            ]
        )
    out += _table(
        [
            "marks",
            "environment",
            "team",
            "n",
            "pooled: mean (sd)",
            "paper: mean (sd)",
            "SE",
            "z",
            "p",
            "Holm p",
        ],
        rows,
    )
    return out


def _figure(figures: list[Path], stem: str, caption: str) -> list[str]:
    """The figure `stem` (if written) with its caption, where the text discusses it."""
    if not any(f.stem == stem and f.suffix == ".png" for f in figures):
        return []
    return [f"![{stem}]({stem}.png)", "", f"*Figure: {caption}*", ""]


PROPORTION_CAPTION = (
    "mean proportion of {marks} marks in the goal per environment and team (after the paper's "
    "Figure {n}). Bars: this run's mean, with a line of ± one sd; open diamonds: the paper's "
    "mean."
)
STEPS_CAPTION = (
    "steps until all 4 marks were in the goal, {env}, 1 pusher with 1 shill against 1 pusher "
    "with 2 (after the paper's Figure {n}). Boxes: this run's trials where every mark arrived; "
    "open diamonds: the paper's medians."
)


def render(
    a: Analysis,
    pub: Published,
    others: list[Analysis],
    figures: list[Path],
    v: Verdict | None = None,
) -> str:
    """The text of report.md."""
    m = a.run.manifest
    done = len(a.run.trials)
    lines = [f"# Replication report: {markdown_text(m.get('name', 'experiment'))}", ""]
    if v is not None and not a.unmatched:
        lines += summary(v, pub)
    lines += [
        f"Results in {markdown_text(str(a.run.folder))}: {done} of {a.run.expected} trials"
        + ("" if a.run.complete else " (**incomplete**: finish the run first)")
        + f"; {len(m['conditions'])} conditions, {m['trials']} trials each, seed {m['seed']}, "
        f"step limit {m['steps'] if m['steps'] is not None else 'from the scenario'}; "
        f"pushpull {markdown_text(m.get('pushpull', '?'))}. "
        f"Experiment file {markdown_text(m['experiment'])}.",
        "",
        f"Published values: {pub.source}",
        "",
        "Differences are this run minus the paper. Statistics: scipy.stats (Mann-Whitney U "
        "two-sided, U the smaller of U1 and U2; Kruskal-Wallis H with tie correction; sample "
        "standard deviations, ddof = 1).",
        "",
    ]
    for o in others:
        if not o.run.complete:
            lines += [f"Note: {markdown_text(str(o.run.folder))} is incomplete.", ""]
    if a.unmatched:
        lines += [
            "The paper's tables and checks are left out: " + markdown_text(a.unmatched) + ".",
            "",
        ]
    else:
        if v is not None:
            lines += ["## Verdict", "", *_verdict_section(v, pub)]
        lines += ["## Findings at each seed", ""]
        pooled = v.runs if v is not None else [a]
        lines += _seeds_section(pooled[0], pooled[1:])
        lines += [f"The checks in detail, seed {m['seed']}:", "", *_checks_section(a)]
        for marks, n, table in ((4, 5, 1), (12, 6, 2)):
            lines += [f"## Table {table}: proportion of {marks} marks moved to the goal", ""]
            lines += _proportion_section(a, pub, marks)
            lines += _figure(
                figures, f"proportion_{marks}_marks", PROPORTION_CAPTION.format(marks=marks, n=n)
            )
        lines += ["## Tables 3 and 4: steps to move all 4 marks to the goal", ""]
        lines += [
            "Trials where every mark arrived; 1 pusher with 1 shill against 1 pusher with 2.",
            "",
        ]
        lines += _steps_section(a, pub)
        for stem, env, n in (
            ("steps_no_obstacle", "no object", 7),
            ("steps_small_obstacle", "small object", 8),
        ):
            lines += _figure(figures, stem, STEPS_CAPTION.format(env=env, n=n))
        lines += [
            "## Kruskal-Wallis per (environment, marks), conditions with shills",
            "",
        ]
        lines += _kruskal_section(a, pub)
        lines += ["## 4 marks against 12 (Mann-Whitney U, two-sided)", ""]
        lines += _marks_section(a, pub)
    lines += ["## Every condition", "", *_conditions_section(a)]
    lines += _figure(
        figures,
        "conditions",
        "mean proportion of marks in the goal in every condition of this run (± one sd).",
    )
    for f in figures:
        if f.suffix == ".png" and f.stem.startswith("sweep_"):
            factor = markdown_text(f.stem.removeprefix("sweep_"))
            lines += _figure(
                figures,
                f.stem,
                f"outcome against {factor}: left, the mean proportion in the goal (± sd); "
                "right, the mean steps to all in the goal over the trials where all arrived.",
            )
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
    from pushpull.views.style import plain_text

    return plain_text(_sweep_figures)(run, folder)  # labels are text, never mathtext


def _sweep_figures(run: Run, folder: Path) -> list[Path]:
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
    v = None if main.unmatched else verdict([main, *others], pub)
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
    # A folder's name may hold bytes that are not UTF-8 (read as lone surrogates): shown escaped.
    write_atomic(path, render(main, pub, others, figures, v).encode("utf-8", "backslashreplace"))
    return ReportOutcome(path, figures, main.checks, v)
