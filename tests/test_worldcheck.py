"""Values that pass the schema but would break a run, or make it lie, are refused at their line."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from pushpull.errors import SpecError
from pushpull.spec.compile import compile_team
from pushpull.spec.models import load_scenario
from pushpull.targets.simulator import Simulator

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def project(tmp_path: Path) -> Path:
    for d in ("missions", "assemblages", "scenarios"):
        shutil.copytree(ROOT / d, tmp_path / d)
    return tmp_path


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))


def _problem(path: Path) -> list:
    with pytest.raises(SpecError) as err:
        load_scenario(path)
    return err.value.problems


SCENARIO = "scenarios/default.yaml"


@pytest.mark.parametrize(
    ("old", "new", "line", "needle"),
    [
        ("width: 240.0", "width: 1e308", 4, "too large"),
        ("[20.0, 40.0], radius", "[.nan, 40.0], radius", 6, "not a number"),
        ("[220.0, 40.0]", "[2200.0, 40.0]", 7, "region 'goal' has its centre (2200, 40) outside"),
        ("obstacles: []", "obstacles: [{center: [120, 30], radius: 500}]", 8, "covers the whole"),
        ("obstacles: []", "obstacles: [{center: [20, 40], radius: 15}]", 6, "wholly inside"),
        ("obstacles: []", "obstacles: [{center: [40, 40], radius: 35}]", 6, "wholly inside"),
        (
            "obstacles: []",
            "obstacles: [{center: [120, 0], radius: 20}, {center: [120, 40], radius: 25}]",
            8,
            "cut the arena into parts",
        ),
        ("threshold: {blocks: [1, 2]}", "threshold: {blocks: [1, .nan]}", 15, "not a number"),
        ("[[10.0, 40.0]]", "[[-10.0, 40.0]]", 23, "outside the arena"),
        ("[[10.0, 40.0]]", "[[.inf, 40.0]]", 23, "too large"),
        ("max_speed: 0.265", "max_speed: 1000.0", 24, "crosses the whole arena"),
        ("width: 240.0", "width: 0.001", 4, "times the other"),
    ],
)
def test_a_world_a_run_cannot_use_is_refused_at_its_line(project, old, new, line, needle):
    path = project / SCENARIO
    _edit(path, old, new)
    problems = _problem(path)
    assert any(
        p.file.endswith("default.yaml") and p.line == line and needle in p.message for p in problems
    ), problems


def test_a_gain_that_would_overflow_is_refused(project):
    path = project / "assemblages/go_to_goal.yaml"
    text = path.read_text()
    path.write_text(text.replace("gain:", "gain: 1e308 #", 1))
    problems = _problem(project / SCENARIO)
    assert any(p.file.endswith("go_to_goal.yaml") and "too large" in p.message for p in problems)


def test_robots_stay_inside_the_arena_whatever_the_obstacles_do(project):
    # An obstacle reaching past the bottom wall: a robot between its centre and the wall is
    # pushed out of it radially, through the wall; the walls must still hold it.
    path = project / SCENARIO
    _edit(path, "obstacles: []", "obstacles: [{center: [120, 10], radius: 15}]")
    scenario = load_scenario(path)
    team = compile_team(scenario)
    sim = Simulator(scenario.spec, team.world, seed=0, trials=[0])
    sim.reset()
    sim.pos[0, 0] = (120.0, 8.0)
    down = np.zeros_like(sim.pos)
    down[..., 1] = -5.0
    sim.act(down, np.ones(1, dtype=bool))
    x0, y0, x1, y1 = team.world.bounds
    pos = sim.pos
    assert (pos[..., 0] >= x0).all() and (pos[..., 0] <= x1).all()
    assert (pos[..., 1] >= y0).all() and (pos[..., 1] <= y1).all()
