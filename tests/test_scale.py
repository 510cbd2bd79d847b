"""Large worlds: the scale scenario runs on the KD-tree path, and memory does not grow with steps."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from pushpull.runtime import neighbors
from pushpull.runtime.engine import Runtime
from pushpull.spec.compile import compile_team
from pushpull.spec.models import load_scenario
from pushpull.targets.simulate import scenario_with_mission, simulate
from pushpull.targets.simulator import Simulator


@pytest.fixture
def no_dense(monkeypatch):
    """Make any use of the dense [B, N, N] arrays an error."""

    def refuse(*args, **kwargs):
        raise AssertionError("a dense [B, N, N] array was built")

    monkeypatch.setattr(neighbors, "_components", refuse)
    monkeypatch.setattr(neighbors, "_dense_sight", refuse)


def test_the_scale_scenario_runs_on_kd_trees(root, no_dense):
    sc = load_scenario(root / "scenarios/scale.yaml")
    team = compile_team(sc)
    assert team.world.n_agents == 1025
    sim = Simulator(sc.spec, team.world, sc.spec.seed, [0])
    rt = Runtime(team, sim, sc.spec.seed, [0])
    assert rt.neighbors == "kdtree"
    r = rt.run(70, record=True)
    assert r.steps_run.tolist() == [70]
    assert np.isfinite(r.trace_pos).all()
    moved = np.linalg.norm(r.trace_pos[-1, 0] - r.trace_pos[0, 0], axis=1)
    assert (moved > 0).mean() > 0.9
    names = team.state_names
    last = r.trace_state[-1, 0]
    # The pusher has started pushing, the shills have set off, and marks follow them.
    assert (last[team.world.roles["pusher"]] == names.index("pusher.PushToGoal")).all()
    assert (last[team.world.roles["shill"]] == names.index("shill.GoToGoal")).all()
    assert (last[team.world.roles["mark"]] == names.index("mark.FollowShill")).any()


def test_a_ten_thousand_robot_world_needs_no_flags(root, no_dense):
    sc = load_scenario(root / "scenarios/scale.yaml")
    team_spec = sc.spec.team
    team_spec["mark"].count, team_spec["shill"].count = 9975, 20
    for region in sc.spec.regions.values():  # room for the crowd: ten times the area
        region.center = [v * 10**0.5 for v in region.center]
        region.radius *= 10**0.5
    sc.spec.arena.width *= 10**0.5
    sc.spec.arena.height *= 10**0.5
    team, r = simulate(sc, trials=1, steps=3)
    assert team.world.n_agents == 10000
    assert r.steps_run.tolist() == [3]


def _memory(sc, team, trials: int, steps: int, record: bool) -> tuple[int, int]:
    """(bytes held at the last step, peak bytes) allocated during a run, by tracemalloc."""
    held = []
    tracemalloc.start()
    try:
        simulate(
            sc,
            trials=trials,
            steps=steps,
            team=team,
            record=record,
            on_step=lambda t, active: held.append(tracemalloc.get_traced_memory()[0]),
        )
        return held[-1], tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("world", ["paper", "crowd"])
def test_memory_does_not_grow_with_the_number_of_steps(root, world):
    if world == "paper":
        sc = scenario_with_mission(root / "missions/mark.yaml", None)
        trials, short, long = 5, 260, 520  # both past the first redraw of the noise block
    else:
        sc = load_scenario(root / "scenarios/scale.yaml")
        sc.spec.team["mark"].count, sc.spec.team["shill"].count = 250, 5
        trials, short, long = 1, 30, 120
    sc.stop_when = None
    team = compile_team(sc)
    assert (team.world.n_agents > neighbors.DENSE_MAX_AGENTS) == (world == "crowd")
    held_short, peak_short = _memory(sc, team, trials, short, record=False)
    held_long, peak_long = _memory(sc, team, trials, long, record=False)
    assert held_long < 1.25 * held_short + 2**18, (held_short, held_long)
    assert peak_long < 1.25 * peak_short + 2**20, (peak_short, peak_long)
    # The measurement does see memory kept step by step: a full trace.
    traced, _ = _memory(sc, team, trials, long, record=True)
    assert traced - held_long > 0.5 * long * trials * team.world.n_agents * 2 * 4
