"""From trials.csv to the paper's tables, its statistical tests, and the replication checks.

Conditions are matched to the paper's by three things each row carries: the number of marks
(`marks`), the obstacle label (`obstacle`: none, small or large) and the team, named from the
`pushers` and `shills` columns (1 pusher and 2 shills = 1P2S, 1 shill = 1S, 1 pusher = 1P).
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pushpull.experiment import stats
from pushpull.experiment.published import Published, published
from pushpull.experiment.store import read_manifest, read_rows

OBSTACLES = ("large", "small", "none")  # the paper's row order: big, small, no object
TEAMS_WITH_SHILLS = ("1P2S", "1P1S", "1S", "2S", "3S")  # the columns of Tables 1 and 2
PUSH_PULL = ("1P2S", "1P1S")
PULL = ("1S", "2S", "3S")
ALPHA = 0.05
MEDIAN_TOLERANCE = 0.05  # each median of Tables 3-4 within this fraction of the paper's


def team_label(pushers: int, shills: int) -> str:
    """'1P2S', '1P1S', '2S', '1P', or '0' for nobody."""
    text = (f"{pushers}P" if pushers else "") + (f"{shills}S" if shills else "")
    return text or "0"


@dataclass(frozen=True)
class Trial:
    """One row of trials.csv, typed."""

    condition: int
    labels: dict[str, str]  # factor -> label
    trial: int
    seed: int
    proportion: float  # NaN when nothing was measured
    steps_all: int | None  # steps until every mark was in, None if they never all were
    steps_run: int
    marks: int | None
    team: str | None  # from pushers and shills, when both columns exist
    obstacle: str


@dataclass
class Run:
    """A results folder read back: its manifest and trials."""

    folder: Path
    manifest: dict[str, Any]
    trials: list[Trial]

    @property
    def factors(self) -> list[str]:
        return list(self.manifest.get("factors", {}))

    @property
    def expected(self) -> int:
        return len(self.manifest["conditions"]) * int(self.manifest["trials"])

    @property
    def complete(self) -> bool:
        return len(self.trials) == self.expected


def _int(text: str) -> int | None:
    return int(text) if text not in ("", None) else None


def read_run(folder: Path) -> Run:
    """Read a results folder written by `pushpull experiment run`.

    Each trial's labels are its condition's labels in run.json, exactly as the experiment file
    gives them (`store.read_rows`: trials.csv's cells are written for spreadsheets, with a
    leading `'` before a formula's first character, and are checked against them, not read)."""
    manifest = read_manifest(folder)
    factors = list(manifest.get("factors", {}))
    trials = []
    for r in read_rows(folder):
        pushers, shills = _int(r.get("pushers", "")), _int(r.get("shills", ""))
        team = None if pushers is None or shills is None else team_label(pushers, shills)
        prop = r["proportion_in_goal"]
        trials.append(
            Trial(
                condition=int(r["condition"]),
                labels={f: r[f] for f in factors},
                trial=int(r["trial"]),
                seed=int(r["seed"]),
                proportion=float(prop) if prop != "" else math.nan,
                steps_all=_int(r["steps_to_all_in_goal"]),
                steps_run=int(r["steps_run"]),
                marks=_int(r.get("marks", "")),
                team=team,
                obstacle=r.get("obstacle", ""),
            )
        )
    trials.sort(key=lambda t: (t.condition, t.trial))
    return Run(Path(folder), manifest, trials)


# --- the paper's cells ------------------------------------------------------------------------
Key = tuple[int, str, str]  # (marks, obstacle, team)


def paper_cells(run: Run) -> tuple[dict[Key, list[Trial]], str]:
    """Trials grouped by (marks, obstacle, team); '' or why the run cannot be matched so."""
    if any(t.marks is None or t.team is None for t in run.trials):
        return {}, "the results lack the marks, shills or pushers columns"
    cells: dict[Key, list[Trial]] = defaultdict(list)
    conditions: dict[Key, set[int]] = defaultdict(set)
    for t in run.trials:
        assert t.marks is not None and t.team is not None  # refused above
        key = (t.marks, t.obstacle, t.team)
        cells[key].append(t)
        conditions[key].add(t.condition)
    shared = [k for k, c in conditions.items() if len(c) > 1]
    if shared:
        m, o, tm = shared[0]
        return {}, (
            f"several conditions share marks {m}, obstacle {o}, team {tm} (another factor "
            "varies), so they cannot be matched to the paper's cells"
        )
    return dict(cells), ""


@dataclass
class CellRow:
    """One cell of Table 1 or 2: this run's summary beside the paper's."""

    marks: int
    obstacle: str
    team: str
    here: stats.Summary | None
    paper: list[float | None] | None

    @property
    def difference(self) -> float | None:
        if self.here is None or self.paper is None or self.paper[0] is None:
            return None
        return self.here.mean - self.paper[0]


def proportion_table(cells: dict[Key, list[Trial]], pub: Published, marks: int) -> list[CellRow]:
    """Table 1 (marks = 4) or 2 (marks = 12), in the paper's order."""
    out = []
    for obstacle in OBSTACLES:
        for team in TEAMS_WITH_SHILLS:
            trials = cells.get((marks, obstacle, team))
            here = stats.describe([t.proportion for t in trials]) if trials else None
            out.append(CellRow(marks, obstacle, team, here, pub.cell(marks, obstacle, team)))
    return out


@dataclass
class StepsComparison:
    """Tables 3 and 4: steps to bring all 4 marks in, 1 shill against 2 (with the pusher)."""

    obstacle: str
    one: stats.Summary
    two: stats.Summary
    test: stats.TestResult
    paper: Any  # published.StepsTable or None


def steps_comparison(
    cells: dict[Key, list[Trial]], pub: Published, obstacle: str
) -> StepsComparison | None:
    a, b = cells.get((4, obstacle, "1P1S")), cells.get((4, obstacle, "1P2S"))
    if a is None or b is None:
        return None
    sa = [t.steps_all for t in a if t.steps_all is not None]
    sb = [t.steps_all for t in b if t.steps_all is not None]
    return StepsComparison(
        obstacle,
        stats.describe(sa),
        stats.describe(sb),
        stats.mann_whitney(sa, sb),
        pub.steps.get(obstacle),
    )


@dataclass
class KruskalSection:
    """Kruskal-Wallis over the conditions with shills of one (environment, marks) pair."""

    obstacle: str
    marks: int
    groups: dict[str, list[float]]
    test: stats.TestResult
    pairs: list[stats.Pairwise]

    def cross(self) -> list[stats.Pairwise]:
        """The post hoc pairs of a push-and-pull team with a pull-only team."""
        return [p for p in self.pairs if (p.a in PUSH_PULL) != (p.b in PUSH_PULL)]

    def within(self) -> list[stats.Pairwise]:
        """The post hoc pairs that differ only in the number of shills."""
        return [p for p in self.pairs if (p.a in PUSH_PULL) == (p.b in PUSH_PULL)]

    def push_pull_better(self) -> bool:
        """KW p < .05, and every push-and-pull team beats every pull-only team post hoc."""
        if not self.test.ok or self.test.p >= ALPHA:
            return False
        mean = {k: sum(v) / len(v) for k, v in self.groups.items()}
        cross = self.cross()
        return bool(cross) and all(
            p.p_adjusted < ALPHA and _push_pull_mean(p, mean) > _pull_mean(p, mean) for p in cross
        )


def _push_pull_mean(p: stats.Pairwise, mean: dict[str, float]) -> float:
    return mean[p.a] if p.a in PUSH_PULL else mean[p.b]


def _pull_mean(p: stats.Pairwise, mean: dict[str, float]) -> float:
    return mean[p.b] if p.a in PUSH_PULL else mean[p.a]


def kruskal_sections(cells: dict[Key, list[Trial]]) -> list[KruskalSection]:
    out = []
    for marks in (4, 12):
        for obstacle in OBSTACLES:
            groups = {
                team: [t.proportion for t in cells[(marks, obstacle, team)]]
                for team in TEAMS_WITH_SHILLS
                if (marks, obstacle, team) in cells
            }
            if len(groups) < 2:
                continue
            test = stats.kruskal(list(groups.values()))
            out.append(
                KruskalSection(obstacle, marks, groups, test, stats.pairwise_mann_whitney(groups))
            )
    return out


@dataclass
class MarksComparison:
    """4 marks against 12 for one (environment, team): proportions moved."""

    obstacle: str
    team: str
    four: stats.Summary
    twelve: stats.Summary
    test: stats.TestResult


def marks_comparisons(cells: dict[Key, list[Trial]]) -> list[MarksComparison]:
    out = []
    for obstacle in OBSTACLES:
        for team in TEAMS_WITH_SHILLS:
            a, b = cells.get((4, obstacle, team)), cells.get((12, obstacle, team))
            if not a or not b:
                continue
            pa, pb = [t.proportion for t in a], [t.proportion for t in b]
            out.append(
                MarksComparison(
                    obstacle,
                    team,
                    stats.describe(pa),
                    stats.describe(pb),
                    stats.mann_whitney(pa, pb),
                )
            )
    return out


# --- the checks -------------------------------------------------------------------------------
@dataclass
class Check:
    """A finding or numeric target: what the paper says, what this run gives, met or not.

    `met` is None when this run lacks the conditions needed to check it. `key`, `what` and
    `paper` are pushpull's own words and numbers, which report.md writes as Markdown; `here`
    and `gap` may quote the run's labels (text from the experiment file), which it escapes.
    """

    key: str
    what: str
    paper: str
    here: str
    met: bool | None
    gap: str = ""
    kind: str = "finding"  # "finding" or "target"

    @property
    def finding(self) -> bool:
        """One of the paper's findings (a target is a number of ours, not the paper's claim)."""
        return self.kind == "finding"


@dataclass
class Analysis:
    """Everything the report shows about one run."""

    run: Run
    cells: dict[Key, list[Trial]]
    unmatched: str  # why the paper's cells could not be formed, or ''
    tables: dict[int, list[CellRow]] = field(default_factory=dict)
    steps: list[StepsComparison] = field(default_factory=list)
    kruskal: list[KruskalSection] = field(default_factory=list)
    marks: list[MarksComparison] = field(default_factory=list)
    checks: list[Check] = field(default_factory=list)


def fmt_p(p: float) -> str:
    """A p-value as the report prints it."""
    if math.isnan(p):
        return "n/a"
    if p < 0.0001:
        return "< .0001"
    return f"{p:.4f}".lstrip("0") if p < 1 else "1"


def _check_pusher_alone(cells) -> Check:
    alone = {k: v for k, v in cells.items() if k[2].endswith("P") and "S" not in k[2]}
    paper = "no mark reached the goal in any of the 6 pusher-only conditions"
    if not alone:
        return Check(
            "pusher_alone", "the pusher alone moves no mark", paper, "no such condition", None
        )
    moved = [(k, t) for k, ts in alone.items() for t in ts if t.proportion > 0]
    n = sum(len(v) for v in alone.values())
    here = f"{len(moved)} of {n} trials in {len(alone)} conditions moved a mark" + (
        "" if len(alone) >= 6 else " (the paper has 6 such conditions)"
    )
    gap = ""
    if moved:
        worst = max(moved, key=lambda kt: kt[1].proportion)
        gap = (
            f"{len(moved)} trials moved marks; the most: {worst[1].proportion:.3f} in marks "
            f"{worst[0][0]}, obstacle {worst[0][1]}"
        )
    return Check(
        "pusher_alone",
        "the pusher alone moves no mark",
        paper,
        here,
        _met(not moved, len(alone), 6),
        gap,
    )


def _met(ok: bool, have: int, need: int) -> bool | None:
    """Missed if it fails on what there is; met only if all `need` cases are there."""
    if not ok:
        return False
    return True if have >= need else None


def _check_push_pull(kw: list[KruskalSection]) -> Check:
    what = "push + pull moves more marks than pull alone, per (environment, marks)"
    paper = "Kruskal-Wallis p < .05 in each; post hoc, both push-and-pull teams beat each pull-only team"
    if not kw:
        return Check("push_pull_beats_pull", what, paper, "no conditions with shills", None)
    bad = []
    for s in kw:
        if not s.push_pull_better():
            worst = max((p.p_adjusted for p in s.cross()), default=math.nan)
            bad.append(
                f"marks {s.marks}, obstacle {s.obstacle}: KW p {fmt_p(s.test.p)}, largest "
                f"adjusted post hoc p {fmt_p(worst)}"
            )
    here = f"holds in {len(kw) - len(bad)} of {len(kw)} (environment, marks) pairs" + (
        "" if len(kw) >= 6 else " (the paper has 6)"
    )
    return Check(
        "push_pull_beats_pull", what, paper, here, _met(not bad, len(kw), 6), "; ".join(bad)
    )


def _check_shills_same(kw: list[KruskalSection]) -> Check:
    what = "the number of shills makes no significant difference to the proportion"
    paper = "no significant difference between numbers of shills"
    pairs = [(s, p) for s in kw for p in s.within()]
    if not pairs:
        return Check("shills_no_difference", what, paper, "no such pairs", None)
    sig = [(s, p) for s, p in pairs if p.p_adjusted < ALPHA]
    here = f"{len(sig)} of {len(pairs)} post hoc pairs differ significantly (Holm, p < .05)"
    gap = "; ".join(
        f"marks {s.marks}, obstacle {s.obstacle}: {p.a} vs {p.b} adjusted p {fmt_p(p.p_adjusted)}"
        for s, p in sig
    )
    return Check("shills_no_difference", what, paper, here, not sig, gap)


def _check_four_twelve(mc: list[MarksComparison]) -> Check:
    what = "4 marks do better than 12"
    paper = "p < .001 in three of the four comparisons with variance"
    pp = [m for m in mc if m.team in PUSH_PULL]
    if not pp:
        return Check(
            "four_beat_twelve",
            what,
            paper,
            "no push-and-pull team was run with both 4 and 12 marks",
            None,
        )
    higher = [m for m in pp if m.four.mean > m.twelve.mean]
    sig = [m for m in higher if m.test.p < ALPHA]
    strong = [m for m in higher if m.test.p < 0.001]
    here = (
        f"4-mark mean higher in {len(higher)} of {len(pp)} (environment, push-and-pull team) "
        f"pairs; Mann-Whitney p < .05 in {len(sig)}, p < .001 in {len(strong)}"
    )
    need = len(pp) - 1
    met = len(higher) == len(pp) and len(sig) >= need
    gap = (
        ""
        if met
        else "; ".join(
            f"obstacle {m.obstacle}, {m.team}: {m.four.mean:.3f} vs {m.twelve.mean:.3f}, "
            f"p {fmt_p(m.test.p)}"
            for m in pp
            if m not in sig
        )
    )
    return Check(
        "four_beat_twelve",
        what + f" (mean higher in every pair, p < .05 in at least {need} of {len(pp)})",
        paper,
        here,
        met,
        gap,
    )


def _check_twelve_never(cells) -> Check:
    what = "no 12-mark trial gets every mark in"
    paper = "not a single 12-mark trial got all marks into the goal"
    twelve = [t for k, ts in cells.items() if k[0] == 12 for t in ts]
    if not twelve:
        return Check("twelve_never_all", what, paper, "no 12-mark trials", None)
    all_in = [t for t in twelve if t.steps_all is not None]
    here = f"{len(all_in)} of {len(twelve)} 12-mark trials got every mark in"
    return Check(
        "twelve_never_all",
        what,
        paper,
        here,
        not all_in,
        f"{len(all_in)} trials did" if all_in else "",
    )


def _check_one_faster(steps: list[StepsComparison]) -> Check:
    what = "with 4 marks, 1 shill brings all marks in faster than 2 (no or small obstacle)"
    paper = "Mann-Whitney p = .022 (no object) and .0016 (small object)"
    use = [s for s in steps if s.obstacle in ("none", "small")]
    if len(use) < 2:
        return Check("one_shill_faster", what, paper, "missing conditions", None)
    parts, bad = [], []
    for s in use:
        ok = s.test.ok and s.test.p < ALPHA and s.one.median < s.two.median
        if s.one.n == 0 or s.two.n == 0:
            parts.append(
                f"obstacle {s.obstacle}: all marks arrived in {s.one.n} (1 shill) and "
                f"{s.two.n} (2 shills) trials, too few to compare"
            )
        else:
            parts.append(
                f"obstacle {s.obstacle}: median {s.one.median:g} vs {s.two.median:g}, "
                f"p {fmt_p(s.test.p)}"
            )
        if not ok:
            bad.append(parts[-1])
    return Check("one_shill_faster", what, paper, "; ".join(parts), not bad, "; ".join(bad))


def _check_medians(steps: list[StepsComparison]) -> Check:
    what = f"the medians of Tables 3-4 within {100 * MEDIAN_TOLERANCE:.0f}% of the paper's"
    use = [s for s in steps if s.paper is not None]
    if not use:
        return Check(
            "medians_within", what, "Tables 3 and 4", "no matching cells", None, kind="target"
        )
    parts, bad, gaps = [], [], []
    for s in use:
        for team, here, paper in (("1P1S", s.one, s.paper.one), ("1P2S", s.two, s.paper.two)):
            if here.n == 0:
                text = (
                    f"{s.obstacle} {team}: no trial brought every mark in (paper {paper.median:g})"
                )
                parts.append(text)
                bad.append(text)
                continue
            rel = here.median / paper.median - 1
            text = f"{s.obstacle} {team}: {here.median:g} vs {paper.median:g} ({100 * rel:+.1f}%)"
            parts.append(text)
            if abs(rel) > MEDIAN_TOLERANCE:
                bad.append(text)
                gaps.append(abs(rel) - MEDIAN_TOLERANCE)
    if bad:
        worst = f", the worst by {100 * max(gaps):.1f} points beyond it" if gaps else ""
        bad = [
            f"{len(bad)} of {len(parts)} medians are more than "
            f"{100 * MEDIAN_TOLERANCE:.0f}% off{worst}"
        ]
    return Check(
        "medians_within",
        what,
        "Tables 3 and 4",
        "; ".join(parts),
        not bad,
        "; ".join(bad),
        "target",
    )


def analyse(run: Run, pub: Published | None = None) -> Analysis:
    """The paper's tables, tests and checks for a run (as far as its conditions allow)."""
    pub = pub or published()
    cells, why = paper_cells(run)
    a = Analysis(run, cells, why)
    if not cells:
        return a
    a.tables = {m: proportion_table(cells, pub, m) for m in (4, 12)}
    a.steps = [
        s for s in (steps_comparison(cells, pub, o) for o in ("none", "small", "large")) if s
    ]
    a.kruskal = kruskal_sections(cells)
    a.marks = marks_comparisons(cells)
    a.checks = [
        _check_pusher_alone(cells),
        _check_push_pull(a.kruskal),
        _check_four_twelve(a.marks),
        _check_twelve_never(cells),
        _check_one_faster(a.steps),
        _check_shills_same(a.kruskal),
        _check_medians(a.steps),
    ]
    return a
