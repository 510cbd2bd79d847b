"""A report built from a small experiment laid out like the paper's."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from pushpull.cli.main import main
from pushpull.experiment.runner import make_plan, run
from pushpull.experiment.spec import load_experiment

ROOT = Path(__file__).resolve().parent.parent
TEAMS = {"1P2S": (1, 2), "1P1S": (1, 1), "1S": (0, 1), "2S": (0, 2), "3S": (0, 3), "1P": (1, 0)}


def _levels(teams) -> str:
    return "\n".join(
        f"      - {{label: {t}, set: {{team.pusher.count: {p}, team.shill.count: {s}}}}}"
        for t, (p, s) in teams.items()
    )


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> list[Path]:
    """The paper's design cut down (no large obstacle, 2 trials, 60 steps), with two seeds."""
    tmp = tmp_path_factory.mktemp("report")
    for folder in ("missions", "assemblages", "scenarios"):
        shutil.copytree(ROOT / folder, tmp / folder)
    f = tmp / "mini.yaml"
    f.write_text(
        f"""experiment: mini
scenario: scenarios/default.yaml
trials: 2
steps: 60
seed: 11
factors:
  - name: marks
    levels:
      - {{label: 4, set: {{team.mark.count: 4}}}}
      - {{label: 12, set: {{team.mark.count: 12}}}}
  - name: obstacle
    levels:
      - {{label: none, set: {{obstacles: []}}}}
      - {{label: small, set: {{obstacles: [{{center: [140.0, 40.0], radius: 3.0}}]}}}}
  - name: team
    levels:
{_levels(TEAMS)}
"""
    )
    exp = load_experiment(f)
    out = []
    for seed in (11, 12):
        folder = tmp / f"seed{seed}"
        run(make_plan(exp, seed=seed), folder, workers=1, quiet=True)
        out.append(folder)
    return out


def test_report_from_a_small_experiment(runs, tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["experiment", "report", *map(str, runs), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "wrote" in printed and "checks:" in printed
    text = (out / "report.md").read_text()
    # The verdict opens the report, in words, then its evidence.
    assert text.splitlines()[2].startswith("**Verdict: the replication ")
    assert "20 of the paper's 30 cells, so it is not judged" in text
    assert "verdict:" in printed and "X2 = " in printed
    for heading in (
        "# Replication report: mini",
        "## Verdict",
        "## Findings at each seed",
        "## Table 1: proportion of 4 marks moved to the goal",
        "## Table 2: proportion of 12 marks moved to the goal",
        "## Tables 3 and 4: steps to move all 4 marks to the goal",
        "## Kruskal-Wallis per (environment, marks), conditions with shills",
        "## 4 marks against 12",
        "## Every condition",
    ):
        assert heading in text, heading
    assert "48 of 48 trials" in text and "seed 11" in text and "| seed 12 |" in text
    # The paper's values stand beside this run's, e.g. Table 1, small object, 1P1S.
    assert "| Small object | 1P1S | 2 |" in text and "0.9/1 (0.15)" in text
    assert "Holm" in text and "Mann-Whitney" in text
    # Per cell: pooled over both seeds (2 + 2 trials), z and the Holm-adjusted p.
    assert "| 4 | Small object | 1P1S | 4 |" in text
    assert (
        "| marks | environment | team | n | pooled: mean (sd) | paper: mean (sd) | SE | z |" in text
    )
    assert "means_within" not in text
    assert "| pusher_alone | " in text  # the per-seed findings table
    # Figures stand where they are discussed, each with a caption.
    figure = text.index("![proportion_4_marks](proportion_4_marks.png)")
    assert text.index("## Table 1") < figure < text.index("*Figure: mean proportion of 4 marks")
    assert figure < text.index("## Table 2")
    assert text.count("*Figure: ") == 5
    for stem in (
        "proportion_4_marks",
        "proportion_12_marks",
        "steps_no_obstacle",
        "steps_small_obstacle",
        "conditions",
    ):
        for ext in ("png", "svg"):
            assert (out / f"{stem}.{ext}").stat().st_size > 1000, stem
        assert f"![{stem}]({stem}.png)" in text


def test_report_of_a_folder_without_a_run(tmp_path, capsys):
    assert main(["experiment", "report", str(tmp_path), "-o", str(tmp_path / "r")]) == 2
    assert "holds no experiment run" in capsys.readouterr().err
