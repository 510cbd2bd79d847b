"""The statistics of the report, each a thin layer over scipy.stats.

- `describe`: n, mean, median and sample standard deviation (ddof = 1, as SPSS and the paper).
- `mann_whitney`: two-sided Mann-Whitney U (scipy's `mannwhitneyu`, method 'auto': exact
  without ties for small samples, else the normal approximation with tie correction). U is
  reported as the smaller of U1 and U2, the figure SPSS prints and the paper quotes.
- `kruskal`: Kruskal-Wallis H over groups (scipy's `kruskal`, tie-corrected).
- `holm`: Holm's step-down adjustment of a family of p-values (controls the family-wise error
  rate), the correction applied to the post hoc pairwise Mann-Whitney tests.
- `chance_outside`: a resampling (numpy) of how often two runs of one model would differ by
  more than a tolerance, cell by cell: what an exact model would score on the means target.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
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


def pairwise_mann_whitney(groups: dict[str, Sequence[float]]) -> list[Pairwise]:
    """Every pair of groups compared by Mann-Whitney U, Holm-adjusted as one family."""
    pairs = list(combinations(groups, 2))
    tests = [mann_whitney(groups[a], groups[b]) for a, b in pairs]
    adjusted = holm([t.p for t in tests])
    return [Pairwise(a, b, t, q) for (a, b), t, q in zip(pairs, tests, adjusted, strict=True)]


@dataclass(frozen=True)
class Chance:
    """How often chance alone puts the means of two runs of the same model apart.

    `per_cell[i]` is the share of draws in which cell i's two means differ by more than the
    tolerance; `expected` is the mean number of such cells per draw and `all_within` the share
    of draws with none.
    """

    draws: int
    per_cell: list[float]
    expected: float
    all_within: float


def chance_outside(
    cells: Sequence[Sequence[float]],
    sizes: Sequence[tuple[int, int]],
    tolerance: float,
    draws: int = 10_000,
    seed: int = 0,
) -> Chance:
    """Resample each cell's values into two runs of the given sizes and compare their means.

    This is what an exact model would score against the paper: cell i's two runs are drawn
    with replacement from `cells[i]` (sizes[i] trials each), as though both came from the
    distribution those values were drawn from. The random stream is fixed by `seed`.
    """
    rng = np.random.default_rng(seed)
    beyond = np.zeros((draws, len(cells)), dtype=bool)
    for i, (values, (na, nb)) in enumerate(zip(cells, sizes, strict=True)):
        x = np.asarray(values, float)
        a = x[rng.integers(0, x.size, (draws, na))].mean(axis=1)
        b = x[rng.integers(0, x.size, (draws, nb))].mean(axis=1)
        beyond[:, i] = np.abs(a - b) > tolerance + 1e-12
    per_draw = beyond.sum(axis=1)
    return Chance(
        draws,
        beyond.mean(axis=0).tolist(),
        float(per_draw.mean()) if draws else math.nan,
        float((per_draw == 0).mean()) if draws else math.nan,
    )
