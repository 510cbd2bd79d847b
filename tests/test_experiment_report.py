"""A report built from a small experiment laid out like the paper's."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from pushpull.cli import main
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
    for heading in (
        "# Replication report: mini",
        "## Targets and findings",
        "### The same checks for other seeds",
        "## Table 1: proportion of 4 marks moved to the goal",
        "## Table 2: proportion of 12 marks moved to the goal",
        "## Tables 3 and 4: steps to move all 4 marks to the goal",
        "## Kruskal-Wallis per (environment, marks), conditions with shills",
        "## 4 marks against 12",
        "## Every condition",
        "## Figures",
    ):
        assert heading in text, heading
    assert "48 of 48 trials" in text and "seed 11" in text and "| seed 12 |" in text
    # The paper's values stand beside this run's, e.g. Table 1, small object, 1P1S.
    assert "| Small object | 1P1S | 2 |" in text and "0.9/1 (0.15)" in text
    assert "Holm" in text and "Mann-Whitney" in text
    # No large obstacle in this run: the checks that need all 30 cells cannot be met.
    assert "| means_within | " in text  # the seeds table, one row per check
    means = next(line for line in text.splitlines() if "mean proportions of Tables 1-2" in line)
    assert "of 20 within" in means and ("not checked" in means or "**missed**" in means)
    chance = next(line for line in text.splitlines() if "chance alone" in line)
    assert "each of the 20 cells' trials" in chance and "10,000 draws" in chance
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
