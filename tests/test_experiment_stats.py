"""Statistics and the replication checks, on data whose answers are known."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from scipy import stats as st

from pushpull.experiment import stats
from pushpull.experiment.analysis import ALPHA, Run, Trial, analyse, team_label
from pushpull.experiment.published import published


def test_describe():
    s = stats.describe([1, 2, 3, 4])
    assert (s.n, s.mean, s.median) == (4, 2.5, 2.5)
    assert s.sd == pytest.approx(math.sqrt(5 / 3))  # sample sd, ddof = 1
    assert math.isnan(stats.describe([3]).sd)
    assert stats.describe([]).n == 0


def test_mann_whitney_known_answers():
    r = stats.mann_whitney([1, 2, 3], [4, 5, 6])
    assert r.statistic == 0 and r.p == pytest.approx(0.1)  # exact: 2 of C(6, 3) = 20 orderings
    assert stats.mann_whitney([4, 5, 6], [1, 2, 3]).statistic == 0  # U is min(U1, U2)
    r = stats.mann_whitney([1, 2, 3, 4], [3, 4, 5, 6, 7])
    # U1 counts pairs with x > y, ties as one half: x = 3 ties one y (0.5); x = 4 beats 3 and
    # ties 4 (1.5); 1 and 2 beat nothing. U1 = 2, U2 = 4 * 5 - 2 = 18.
    assert r.statistic == 2.0
    assert not stats.mann_whitney([], [1]).ok


def test_kruskal_known_answer():
    r = stats.kruskal([[1, 2, 3], [4, 5, 6], [7, 8, 9]])
    assert r.statistic == pytest.approx(7.2)  # 12/(9*10) * 3 * (2^2 + 5^2 + 8^2) - 3*10
    assert r.p == pytest.approx(math.exp(-3.6))  # chi-square with 2 df
    same = stats.kruskal([[1, 1], [1, 1]])
    assert not same.ok and "same" in same.note


def test_holm_known_answer():
    assert stats.holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert stats.holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])
    out = stats.holm([0.02, math.nan])
    assert out[0] == pytest.approx(0.02) and math.isnan(out[1])


def test_means_test_known_answers():
    # se = sqrt(0.2^2/40 + 0.2^2/20) = sqrt(0.003); the second cell has no spread at all, so
    # its standard error is the floor (one mark of 4 in one of 20 trials).
    t = stats.means_test(
        [(0.6, 0.2, 40), (0.5, 0.0, 40)], [(0.5, 0.2, 20), (0.45, 0.0, 20)], [1 / 80, 1 / 80]
    )
    first, second = t.cells
    assert first.se == pytest.approx(math.sqrt(0.003))
    assert first.z == pytest.approx(0.1 / math.sqrt(0.003))
    assert first.p == pytest.approx(2 * st.norm.sf(first.z))
    assert second.se == 1 / 80 and second.z == pytest.approx(4.0)
    assert t.x2 == pytest.approx(first.z**2 + 16.0) and t.df == 2
    assert t.critical == pytest.approx(5.991, abs=1e-3)
    assert t.p == pytest.approx(st.chi2.sf(t.x2, 2))
    assert [c.p_holm for c in t.cells] == pytest.approx(stats.holm([first.p, second.p]))
    assert t.significant == [1]
    # An undefined run sd (one trial) counts as no spread.
    one = stats.means_test([(0.5, math.nan, 1)], [(0.5, 0.1, 20)], [0.0])
    assert one.cells[0].se == pytest.approx(0.1 / math.sqrt(20))


def test_thirty_cells_limit_is_the_chi2_quantile():
    from pushpull.experiment.verdict import CELLS

    assert stats.chi2_critical(CELLS, ALPHA) == pytest.approx(43.77, abs=0.005)


def test_verdict_counts_are_the_papers():
    from pushpull.experiment.verdict import CELLS, FINDINGS

    pub = published()
    means = [c for m in pub.proportion.values() for o in m.values() for c in o.values()]
    assert sum(c[0] is not None for c in means) == CELLS
    assert len(pub.findings) == FINDINGS


def test_pairwise_is_one_holm_family():
    groups = {"a": [1, 2, 3, 4, 5], "b": [6, 7, 8, 9, 10], "c": [1, 2, 3, 4, 6]}
    pairs = stats.pairwise_mann_whitney(groups)
    assert [(p.a, p.b) for p in pairs] == [("a", "b"), ("a", "c"), ("b", "c")]
    raw = [st.mannwhitneyu(groups[p.a], groups[p.b]).pvalue for p in pairs]
    assert [p.p_adjusted for p in pairs] == pytest.approx(stats.holm(raw))


def test_team_labels():
    assert [team_label(1, 2), team_label(0, 3), team_label(1, 0), team_label(0, 0)] == [
        "1P2S",
        "3S",
        "1P",
        "0",
    ]


# --- checks on made-up trials -----------------------------------------------------------------
TEAMS = {"1P2S": (1, 2), "1P1S": (1, 1), "1S": (0, 1), "2S": (0, 2), "3S": (0, 3), "1P": (1, 0)}


def _run(proportion, steps_all=lambda m, o, t, i: None, n: int = 20) -> Run:
    """A run of the paper's 36 conditions with n trials each, values from the functions."""
    trials, conditions = [], []
    index = 0
    for marks in (4, 12):
        for obstacle in ("none", "small", "large"):
            for team in TEAMS:
                labels = {"marks": str(marks), "obstacle": obstacle, "team": team}
                conditions.append({"index": index, "key": "", "labels": labels, "seed": 0})
                for i in range(n):
                    trials.append(
                        Trial(
                            index,
                            labels,
                            i,
                            0,
                            proportion(marks, obstacle, team, i),
                            steps_all(marks, obstacle, team, i),
                            2000,
                            marks,
                            team,
                            obstacle,
                        )
                    )
                index += 1
    manifest = {
        "conditions": conditions,
        "trials": n,
        "seed": 1,
        "steps": 2000,
        "factors": {"marks": [], "obstacle": [], "team": []},
    }
    return Run(Path("."), manifest, trials)


def _paper_like(marks, obstacle, team, i):
    """Each cell's mean equals the paper's (values spread symmetrically around it)."""
    cell = published().cell(marks, obstacle, team)
    if cell is None:
        return 0.0
    return cell[0] + (0.05 if i % 2 else -0.05) * (cell[0] > 0.05)


def _paper_steps(marks, obstacle, team, i):
    table = published().steps.get(obstacle)
    if marks != 4 or table is None or team not in ("1P1S", "1P2S"):
        return None
    median = (table.one if team == "1P1S" else table.two).median
    return median + (i - 9.5) * 2


def _checks(run: Run) -> dict:
    return {c.key: c for c in analyse(run).checks}


def test_a_run_like_the_paper_meets_the_numeric_targets():
    checks = _checks(_run(_paper_like, _paper_steps))
    assert checks["medians_within"].met is True
    assert checks["pusher_alone"].met is True
    assert checks["twelve_never_all"].met is True
    assert checks["push_pull_beats_pull"].met is True
    assert checks["one_shill_faster"].met is True


def test_missed_targets_say_by_how_much():
    def off(marks, obstacle, team, i):
        return min(1.0, _paper_like(marks, obstacle, team, i) + (0.25 if team == "2S" else 0))

    def slow(marks, obstacle, team, i):
        s = _paper_steps(marks, obstacle, team, i)
        return None if s is None else s * 1.10

    checks = _checks(_run(off, slow))
    assert "means_within" not in checks  # the old per-seed target is gone: see the verdict
    medians = checks["medians_within"]
    assert medians.met is False and "+10.0%" in medians.here
    assert "4 of 4 medians are more than 5% off, the worst by 5.0 points" in medians.gap


def test_a_pusher_that_moves_a_mark_misses_the_finding():
    def moved(marks, obstacle, team, i):
        return (
            0.25
            if (team, obstacle, marks, i) == ("1P", "small", 4, 3)
            else _paper_like(marks, obstacle, team, i)
        )

    check = _checks(_run(moved))["pusher_alone"]
    assert check.met is False
    assert "1 of 120 trials" in check.here and "0.250" in check.gap


def test_a_twelve_mark_success_misses_the_finding():
    def all_in(marks, obstacle, team, i):
        return 1500 if (marks, obstacle, team, i) == (12, "none", "1P2S", 0) else None

    check = _checks(_run(_paper_like, all_in))["twelve_never_all"]
    assert check.met is False and "1 of 360" in check.here


def test_pull_as_good_as_push_pull_misses_the_finding():
    def equal(marks, obstacle, team, i):
        if team in ("1P2S", "1P1S", "1S", "2S", "3S"):
            return [0.25, 0.5, 0.75, 1.0][i % 4]
        return 0.0

    run = _run(equal)
    a = analyse(run)
    check = {c.key: c for c in a.checks}["push_pull_beats_pull"]
    assert check.met is False and "holds in 0 of 6" in check.here
    assert all(not s.test.ok or s.test.p > 0.05 for s in a.kruskal)


def test_a_run_without_the_papers_columns_is_not_matched():
    run = _run(_paper_like)
    run.trials = [
        Trial(t.condition, t.labels, t.trial, 0, t.proportion, None, 1, None, None, "")
        for t in run.trials
    ]
    a = analyse(run)
    assert a.unmatched and not a.checks


# --- the verdict ------------------------------------------------------------------------------
def _spread_like(marks, obstacle, team, i):
    """Whole marks, spread like the paper's trials: quantiles of a beta distribution with the
    paper's mean and sd (0.05 where none is printed), rounded to k / marks."""
    cell = published().cell(marks, obstacle, team)
    if cell is None:
        return 0.0
    mean, sd = cell[0], cell[2] if cell[2] is not None else 0.05
    if sd == 0 or mean in (0.0, 1.0):
        return mean
    common = mean * (1 - mean) / sd**2 - 1
    q = st.beta.ppf(((i % 20) + 0.5) / 20, mean * common, (1 - mean) * common)
    return round(q * marks) / marks


def _verdict(*runs: Run):
    from pushpull.experiment.verdict import verdict

    return verdict([analyse(r) for r in runs], published())


def _seeded(run: Run, seed: int, folder: str) -> Run:
    run.manifest["seed"] = seed
    run.folder = Path(folder)
    return run


def test_a_run_like_the_paper_matches():
    v = _verdict(
        _seeded(_run(_spread_like, _paper_steps), 1, "a"),
        _seeded(_run(_spread_like, _paper_steps), 2, "b"),
    )
    assert len(v.cells) == 30 and v.min_trials == 40
    assert v.test.x2 < 20 and not v.holm_cells
    assert v.findings == 6 and not v.findings_missed()
    assert v.matches is True
    # The three cells without a printed sd use the run's.
    assert sum(not c.paper_sd_printed for c in v.cells) == 3


def test_twenty_trials_a_cell_are_not_judged_and_two_seeds_are_pooled():
    one = _seeded(_run(_spread_like, _paper_steps), 1, "a")
    v = _verdict(one)
    assert v.min_trials == 20 and v.matches is None
    two = _seeded(_run(_spread_like, _paper_steps), 2, "b")
    v = _verdict(one, two)
    assert v.min_trials == 40 and v.seeds == [1, 2] and v.matches is True


def test_the_same_seed_twice_is_counted_once():
    a = _seeded(_run(_paper_like, _paper_steps), 1, "a")
    b = _seeded(_run(_paper_like, _paper_steps), 1, "b")
    v = _verdict(a, b)
    assert v.min_trials == 20 and v.seeds == [1]
    assert "seed 1 is already counted" in v.left_out[0]


def test_a_shifted_cell_fails_the_verdict_and_is_named():
    from pushpull.experiment.report import summary

    def off(marks, obstacle, team, i):
        shift = 0.3 if (marks, obstacle, team) == (12, "large", "1P2S") else 0.0
        return max(0.0, _spread_like(marks, obstacle, team, i) - shift)

    v = _verdict(_run(off, _paper_steps, n=40))
    [bad] = v.holm_cells
    assert bad.key == (12, "large", "1P2S") and bad.test.z < -5
    # One cell far off fails the verdict even where the sum of squares stays under its limit.
    assert v.x2_ok is True and v.matches is False
    text = summary(v, published())[0]
    assert "does not match" in text and "12 marks, big object, 1P2S" in text
    assert "1 of the 30 means differ significantly" in text


def test_a_finding_missed_at_one_seed_fails_the_verdict():
    def moved(marks, obstacle, team, i):
        if (team, obstacle, marks, i) == ("1P", "small", 4, 3):
            return 0.25
        return _spread_like(marks, obstacle, team, i)

    good = _seeded(_run(_spread_like, _paper_steps), 1, "a")
    bad = _seeded(_run(moved, _paper_steps), 2, "b")
    v = _verdict(good, bad)
    assert v.findings_missed() == [(2, "pusher_alone")] and v.matches is False
