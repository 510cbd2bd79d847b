"""The statistics of the report, each a thin layer over scipy.stats.

- `describe`: n, mean, median and sample standard deviation (ddof = 1, as SPSS and the paper).
- `mann_whitney`: two-sided Mann-Whitney U (scipy's `mannwhitneyu`, method 'auto': exact
  without ties for small samples, else the normal approximation with tie correction). U is
  reported as the smaller of U1 and U2, the figure SPSS prints and the paper quotes.
- `kruskal`: Kruskal-Wallis H over groups (scipy's `kruskal`, tie-corrected).
- `holm`: Holm's step-down adjustment of a family of p-values (controls the family-wise error
  rate), the correction applied to the post hoc pairwise Mann-Whitney tests.
- `means_test`: each published mean against this run's by a z test (standard error of the
  difference from both sides' sds), the sum of squares against chi2 (scipy's `chi2`), and the
  per-cell p-values Holm-adjusted: the replication's verdict.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np
from scipy import stats as st


@dataclass(frozen=True)
class Summary:
    """n, mean, median and sample standard deviation of some values (NaN where undefined)."""

    n: int
    mean: float
    median: float
    sd: float


def describe(values: Sequence[float]) -> Summary:
    """The summary of `values` (sd with ddof = 1; NaN for fewer than two values)."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return Summary(0, math.nan, math.nan, math.nan)
    sd = float(np.std(x, ddof=1)) if x.size > 1 else math.nan
    return Summary(int(x.size), float(np.mean(x)), float(np.median(x)), sd)


@dataclass(frozen=True)
class TestResult:
    """A test's statistic and two-sided p-value; `note` says why there is none, if so."""

    name: str
    statistic: float
    p: float
    note: str = ""

    @property
    def ok(self) -> bool:
        return not math.isnan(self.p)


def mann_whitney(a: Sequence[float], b: Sequence[float]) -> TestResult:
    """Two-sided Mann-Whitney U test of a against b; U is min(U1, U2)."""
    x, y = np.asarray(a, float), np.asarray(b, float)
    if x.size == 0 or y.size == 0:
        return TestResult("Mann-Whitney U", math.nan, math.nan, "a group is empty")
    res = st.mannwhitneyu(x, y, alternative="two-sided", method="auto")
    u1 = float(res.statistic)
    u = min(u1, x.size * y.size - u1)
    return TestResult("Mann-Whitney U", u, float(res.pvalue))


def kruskal(groups: Sequence[Sequence[float]]) -> TestResult:
    """Kruskal-Wallis H test over the groups (each a sequence of values)."""
    arrays = [np.asarray(g, float) for g in groups]
    if len(arrays) < 2 or any(a.size == 0 for a in arrays):
        return TestResult("Kruskal-Wallis H", math.nan, math.nan, "needs two non-empty groups")
    if np.unique(np.concatenate(arrays)).size == 1:
        return TestResult("Kruskal-Wallis H", math.nan, math.nan, "every value is the same")
    res = st.kruskal(*arrays)
    return TestResult("Kruskal-Wallis H", float(res.statistic), float(res.pvalue))


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm-adjusted p-values, in the order given (NaN entries stay NaN and do not count)."""
    p = np.asarray(pvalues, float)
    out = np.full(p.shape, math.nan)
    idx = np.flatnonzero(~np.isnan(p))
    m = idx.size
    order = idx[np.argsort(p[idx], kind="stable")]
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out.tolist()


@dataclass(frozen=True)
class Pairwise:
    """One post hoc comparison: two groups, the test, and its Holm-adjusted p-value."""

    a: str
    b: str
    test: TestResult
    p_adjusted: float


def pairwise_mann_whitney(groups: Mapping[str, Sequence[float]]) -> list[Pairwise]:
    """Every pair of groups compared by Mann-Whitney U, Holm-adjusted as one family."""
    pairs = list(combinations(groups, 2))
    tests = [mann_whitney(groups[a], groups[b]) for a, b in pairs]
    adjusted = holm([t.p for t in tests])
    return [Pairwise(a, b, t, q) for (a, b), t, q in zip(pairs, tests, adjusted, strict=True)]


@dataclass(frozen=True)
class CellTest:
    """One published mean against this run's: the standard error of the difference and z.

    `se` is sqrt(sd_run^2 / n_run + sd_paper^2 / n_paper), floored at `floor`; `p` is the
    two-sided normal p-value of z and `p_holm` its Holm adjustment over the family tested.
    """

    mean_run: float
    sd_run: float
    n_run: int
    mean_paper: float
    sd_paper: float
    n_paper: int
    se: float
    z: float
    p: float
    p_holm: float


@dataclass(frozen=True)
class MeansTest:
    """The z tests of many published means at once, and their sum of squares against chi2."""

    cells: list[CellTest]
    x2: float  # sum of z^2
    df: int  # the number of cells
    critical: float  # chi2(df) quantile at 1 - alpha
    p: float  # chi2(df) upper tail of x2
    alpha: float

    @property
    def significant(self) -> list[int]:
        """Indices of the cells whose Holm-adjusted p is below alpha."""
        return [i for i, c in enumerate(self.cells) if c.p_holm < self.alpha]


def chi2_critical(df: int, alpha: float) -> float:
    """The chi2(df) quantile at 1 - alpha: the largest sum of df squared z scores chance explains."""
    return float(st.chi2.ppf(1.0 - alpha, df))


def means_test(
    run: Sequence[tuple[float, float, int]],
    paper: Sequence[tuple[float, float, int]],
    floors: Sequence[float],
    alpha: float = 0.05,
) -> MeansTest:
    """z_i = (mean_run - mean_paper) / se_i per cell; X2 = sum z_i^2 against chi2(cells).

    `run` and `paper` hold (mean, sd, n) per cell; se_i = sqrt(sd_run^2/n_run +
    sd_paper^2/n_paper), at least floors[i]. Under the hypothesis that both come from the same
    model each z_i is about standard normal, so X2 follows chi2 with one degree per cell.
    Per-cell p-values are two-sided (scipy.stats.norm) and Holm-adjusted as one family.
    """
    cells = []
    for (mr, sr, nr), (mp, sp, np_), floor in zip(run, paper, floors, strict=True):
        sr = 0.0 if math.isnan(sr) else sr
        se = max(math.sqrt(sr * sr / nr + sp * sp / np_), floor)
        z = (mr - mp) / se
        cells.append((mr, sr, nr, mp, sp, np_, se, z, float(2.0 * st.norm.sf(abs(z)))))
    adjusted = holm([c[-1] for c in cells])
    tests = [CellTest(*c, q) for c, q in zip(cells, adjusted, strict=True)]
    x2 = float(sum(t.z * t.z for t in tests))
    df = len(tests)
    return MeansTest(
        tests,
        x2,
        df,
        chi2_critical(df, alpha) if df else math.nan,
        float(st.chi2.sf(x2, df)) if df else math.nan,
        alpha,
    )
