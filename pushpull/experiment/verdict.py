"""The replication's verdict: the 30 published means tested together, and the findings per seed.

Per cell i of Tables 1-2, `z_i = (mean_run - mean_paper) / sqrt(s_run^2/n_run + s_paper^2/20)`
over the trials of every run given (pooled), with the paper's sd where it prints one and the
run's where it does not, the standard error floored at one mark in one trial, 1 / (marks x 20).
The replication matches when X2 = sum z_i^2 is at most chi2(30) at .95 (43.77), no cell is
significant after Holm's correction over the 30 tests (alpha .05), all six findings hold at
every seed, and every cell has at least 40 trials (two seeds of 20).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from pushpull.experiment import stats
from pushpull.experiment.analysis import ALPHA, Analysis, Key
from pushpull.experiment.published import Published

CELLS = 30  # the published means of Tables 1 and 2
FINDINGS = 6  # the findings the paper's text reports
MIN_TRIALS = 40  # per cell, pooled: two seeds of the paper's 20


@dataclass
class CellVerdict:
    """One published mean against the pooled runs."""

    key: Key
    test: stats.CellTest
    paper_sd_printed: bool  # False: the paper prints no sd, the run's stands in
    significant: bool  # among the means test's Holm-significant cells


@dataclass
class Verdict:
    """Whether the runs given replicate the paper, with the evidence for each criterion."""

    runs: list[Analysis]  # the runs pooled, the first one first
    left_out: list[str]  # runs given but not pooled, and why
    test: stats.MeansTest | None
    cells: list[CellVerdict] = field(default_factory=list)

    @property
    def seeds(self) -> list[int]:
        return [int(r.run.manifest["seed"]) for r in self.runs]

    @property
    def min_trials(self) -> int:
        return min((c.test.n_run for c in self.cells), default=0)

    @property
    def x2_ok(self) -> bool | None:
        if self.test is None or len(self.cells) < CELLS:
            return None
        return self.test.x2 <= self.test.critical

    @property
    def holm_cells(self) -> list[CellVerdict]:
        return [c for c in self.cells if c.significant]

    def findings_missed(self) -> list[tuple[int, str]]:
        """(seed, finding key) for every finding missed or not checkable at a seed."""
        return [
            (seed, c.key)
            for seed, r in zip(self.seeds, self.runs, strict=True)
            for c in r.checks
            if c.finding and c.met is not True
        ]

    @property
    def findings(self) -> int:
        """The number of findings checked per seed (six for the paper's design)."""
        return max((sum(c.finding for c in r.checks) for r in self.runs), default=0)

    @property
    def criteria(self) -> list[tuple[str, bool | None, str]]:
        """(criterion, met, what this gives) for the four parts of the verdict."""
        t = self.test
        x2 = "–" if t is None else f"X2 = {t.x2:.1f} over {t.df} cells (p = {t.p:.3g})"
        holm = self.holm_cells
        missed = self.findings_missed()
        return [
            (
                f"X2 at most chi2({CELLS}, .95) = {stats.chi2_critical(CELLS, ALPHA):.2f}",
                self.x2_ok,
                x2 + ("" if len(self.cells) >= CELLS else f"; {CELLS} cells are needed"),
            ),
            (
                f"no cell significant after Holm's correction (alpha {ALPHA:g})",
                None if not self.cells else not holm,
                f"{len(holm)} of {len(self.cells)} cells",
            ),
            (
                "every finding holds at every seed",
                None if not self.runs or self.findings < FINDINGS else not missed,
                f"{self.findings * len(self.runs) - len(missed)} of "
                f"{self.findings * len(self.runs)} (finding, seed) pairs",
            ),
            (
                f"at least {MIN_TRIALS} trials per cell, pooled",
                # Too few trials leaves the verdict open; it is no evidence against the model.
                True if self.cells and self.min_trials >= MIN_TRIALS else None,
                f"{self.min_trials} ({len(self.runs)} seed{'s' if len(self.runs) != 1 else ''})",
            ),
        ]

    @property
    def matches(self) -> bool | None:
        """True when every criterion is met; None when one cannot be judged; else False."""
        met = [m for _, m, _ in self.criteria]
        if any(m is False for m in met):
            return False
        return None if any(m is None for m in met) else True


def _same_design(a: Analysis, b: Analysis) -> bool:
    ma, mb = a.run.manifest, b.run.manifest
    keys = [c["key"] for c in ma["conditions"]]
    return ma.get("name") == mb.get("name") and [c["key"] for c in mb["conditions"]] == keys


def verdict(runs: list[Analysis], pub: Published) -> Verdict:
    """The verdict over the runs of one experiment (the first run decides which experiment).

    A run of another experiment, or a second run of a seed already counted, is left out of the
    pool (and named in `left_out`), so that no trial is counted twice.
    """
    pooled: list[Analysis] = []
    left_out: list[str] = []
    seen: dict[int, str] = {}
    for r in runs:
        seed = int(r.run.manifest["seed"])
        if r.unmatched:
            left_out.append(f"`{r.run.folder}`: {r.unmatched}")
        elif pooled and not _same_design(pooled[0], r):
            left_out.append(f"`{r.run.folder}`: another experiment than `{pooled[0].run.folder}`")
        elif seed in seen:
            left_out.append(f"`{r.run.folder}`: seed {seed} is already counted (`{seen[seed]}`)")
        else:
            pooled.append(r)
            seen[seed] = str(r.run.folder)
    out = Verdict(pooled, left_out, None)
    if not pooled:
        return out
    keys, run_side, paper_side, floors, printed = [], [], [], [], []
    for rows in pooled[0].tables.values():
        for row in rows:
            if row.paper is None or row.paper[0] is None:
                continue
            key = (row.marks, row.obstacle, row.team)
            values = [t.proportion for r in pooled for t in r.cells.get(key, [])]
            values = [v for v in values if not math.isnan(v)]
            if not values:
                continue
            s = stats.describe(values)
            sd_paper = row.paper[2]
            keys.append(key)
            printed.append(sd_paper is not None)
            run_side.append((s.mean, s.sd, s.n))
            sd = sd_paper if sd_paper is not None else (0.0 if math.isnan(s.sd) else s.sd)
            paper_side.append((row.paper[0], sd, pub.trials))
            floors.append(1.0 / (row.marks * pub.trials))
    if not keys:
        return out
    out.test = stats.means_test(run_side, paper_side, floors, ALPHA)
    flagged = set(out.test.significant)
    out.cells = [
        CellVerdict(k, c, p, i in flagged)
        for i, (k, c, p) in enumerate(zip(keys, out.test.cells, printed, strict=True))
    ]
    return out
