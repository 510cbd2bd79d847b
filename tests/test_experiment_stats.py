"""Statistics and the replication checks, on data whose answers are known."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from scipy import stats as st

from pushpull.experiment import stats
from pushpull.experiment.analysis import Run, Trial, analyse, team_label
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


def test_chance_outside_known_answers():
    # A cell whose trials all agree never differs; so does a tolerance no gap can pass.
    c = stats.chance_outside([[0.5] * 20, [0.0, 1.0] * 10], [(20, 20), (20, 20)], 1.0)
    assert c.per_cell == [0.0, 0.0] and c.expected == 0.0 and c.all_within == 1.0
    # One trial a side from {0, 1}: the two means differ (by 1) exactly when the draws differ,
    # with probability 1/2.
    c = stats.chance_outside([[0.0, 1.0]], [(1, 1)], 0.1, draws=40_000)
    assert c.per_cell[0] == pytest.approx(0.5, abs=0.01)
    assert c.all_within == pytest.approx(0.5, abs=0.01) and c.expected == c.per_cell[0]
    # Two such independent cells: neither differs in a quarter of the draws.
    c = stats.chance_outside([[0.0, 1.0]] * 2, [(1, 1)] * 2, 0.1, draws=40_000)
    assert c.expected == pytest.approx(1.0, abs=0.02)
    assert c.all_within == pytest.approx(0.25, abs=0.01)
    # The stream is fixed by the seed.
    again = stats.chance_outside([[0.0, 1.0]] * 2, [(1, 1)] * 2, 0.1, draws=40_000)
    assert again == c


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
    assert checks["means_within"].met is True
    assert "30 of 30 within" in checks["means_within"].here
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
    means = checks["means_within"]
    assert means.met is False and "24 of 30 within" in means.here
    assert "6 cells are more than 0.10 off" in means.gap
    assert "beyond the tolerance" in means.gap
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
