"""Conditions that differ only in their obstacles run as one batch, and every trial's numbers
stay the ones it has alone, bit for bit."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from pushpull.behaviors import AvoidObstacle
from pushpull.experiment import batching
from pushpull.experiment.runner import make_plan, run, run_batch
from pushpull.experiment.spec import load_experiment
from pushpull.experiment.store import read_rows
from pushpull.experiment.trials import run_condition
from pushpull.runtime.engine import Runtime
from pushpull.runtime.obstacles import Obstacles
from pushpull.spec.compile import compile_team, obstacles_of
from pushpull.targets.simulator import Simulator

# Obstacles in the start region, where the robots are from the first step: none, one, two.
OBSTACLE_LEVELS = """
      - {label: none, set: {obstacles: []}}
      - {label: one, set: {obstacles: [{center: [24.0, 41.0], radius: 3.0}]}}
      - {label: two, set: {obstacles: [{center: [16.0, 38.0], radius: 2.0}, {center: [26.0, 44.0], radius: 1.5}]}}
"""


def _experiment(tmp_path: Path, root: Path, trials: int = 3, steps: int = 120) -> Path:
    for folder in ("missions", "assemblages"):
        shutil.copytree(root / folder, tmp_path / folder, dirs_exist_ok=True)
    (tmp_path / "scenarios").mkdir(exist_ok=True)
    shutil.copy(root / "scenarios/default.yaml", tmp_path / "scenarios/default.yaml")
    f = tmp_path / "obstacles.yaml"
    f.write_text(
        f"""experiment: obstacles
scenario: scenarios/default.yaml
trials: {trials}
steps: {steps}
seed: 11
factors:
  - name: marks
    levels:
      - {{label: 4, set: {{team.mark.count: 4}}}}
      - {{label: 12, set: {{team.mark.count: 12}}}}
  - name: obstacle
    levels:{OBSTACLE_LEVELS}"""
    )
    return f


def test_padded_obstacles_mark_the_empty_slots():
    one = (np.array([[1.0, 2.0]]), np.array([3.0]))
    two = (np.array([[1.0, 2.0], [5.0, 6.0]]), np.array([3.0, 1.0]))
    none = (np.zeros((0, 2)), np.zeros(0))
    obs = Obstacles.per_trial([one, two, none])
    assert len(obs) == 2 and obs.varies
    assert obs.present.tolist() == [[True, False], [True, True], [False, False]]
    assert np.array_equal(obs.trial(1)[1], [3.0, 1.0]) and len(obs.trial(2)[1]) == 0
    assert not Obstacles.per_trial([one, one]).varies
    cx, cy, r, present = obs.slot(1, (1,))
    assert cx.shape == cy.shape == r.shape == (3, 1)
    assert present[:, 0].tolist() == [False, True, False] and r[1, 0] == 1.0


@pytest.mark.parametrize("method", ["dense", "kdtree"])
def test_a_mixed_batch_gives_each_trial_its_own_numbers(tmp_path, root, method):
    exp = load_experiment(_experiment(tmp_path, root))
    conds = [c for c in exp.conditions if c.labels["marks"] == "12"]
    seeds = [exp.seed_of(c) for c in conds]
    alone = []
    for cond, seed in zip(conds, seeds, strict=True):
        sc, _ = exp.load(cond)
        team = compile_team(sc)
        sim = Simulator(sc.spec, team.world, seed, [0, 1])
        r = Runtime(team, sim, seed, [0, 1], neighbors=method).run(90, record=True)
        alone.append((sim.pos.copy(), r))
    # The same six trials in one batch: each its own obstacles (0, 1 or 2) and seed.
    scenarios = [exp.load(c)[0] for c in conds]
    team = compile_team(scenarios[0])
    per_trial, trial_seeds = [], []
    for sc, seed in zip(scenarios, seeds, strict=True):
        world = compile_team(sc).world
        per_trial += [(world.obstacle_centers, world.obstacle_radii)] * 2
        trial_seeds += [seed] * 2
    team.world.trial_obstacles = Obstacles.per_trial(per_trial)
    order = [0, 1] * 3
    sim = Simulator(scenarios[0].spec, team.world, seeds[0], order, seeds=trial_seeds)
    r = Runtime(team, sim, seeds[0], order, neighbors=method, seeds=trial_seeds).run(
        90, record=True
    )
    for k, (pos, one) in enumerate(alone):
        part = slice(2 * k, 2 * k + 2)
        assert np.array_equal(sim.pos[part], pos), f"condition {conds[k].title} moved"
        assert np.array_equal(r.trace_state[:, part], one.trace_state)
        assert np.array_equal(r.occupancy[part], one.occupancy)
    # The obstacles mattered: the runs with and without them differ.
    assert not np.array_equal(alone[0][0], alone[1][0])


def test_obstacles_of_a_scenario_are_its_compiled_worlds(tmp_path, root):
    exp = load_experiment(_experiment(tmp_path, root))
    for cond in exp.conditions:
        sc, _ = exp.load(cond)
        world = compile_team(sc).world
        for got, want in zip(
            obstacles_of(sc.spec), (world.obstacle_centers, world.obstacle_radii), strict=True
        ):
            assert got.dtype == want.dtype and got.shape == want.shape
            assert np.array_equal(got, want)


def test_run_batch_rows_are_the_conditions_own(tmp_path, root):
    exp = load_experiment(_experiment(tmp_path, root, steps=200))
    plan = make_plan(exp)
    parts = [(c.index, [0, 1, 2]) for c in exp.conditions if c.labels["marks"] == "4"]
    keys = {plan.keys[i] for i, _ in parts}
    assert len(keys) == 1 and None not in keys  # they may share a batch
    merged = run_batch(exp, parts, plan.seeds, plan.steps)
    assert [i for i, _, _ in merged] == [i for i, _ in parts]
    for index, rows, seconds in merged:
        own, _ = run_condition(exp, index, [0, 1, 2], plan.seeds[index], plan.steps)
        assert rows == own
        assert seconds > 0


def test_a_batched_run_writes_the_same_trials_csv(tmp_path, root):
    exp = load_experiment(_experiment(tmp_path, root, trials=2, steps=150))
    batched = make_plan(exp)
    assert len(set(batched.keys)) == 2 and None not in batched.keys  # 4 and 12 marks
    alone = make_plan(exp)
    alone.keys = [None] * len(alone.keys)
    for plan, out in ((batched, "batched"), (alone, "alone")):
        run(plan, tmp_path / out, workers=1, quiet=True)
    a = (tmp_path / "batched" / "trials.csv").read_bytes()
    assert a == (tmp_path / "alone" / "trials.csv").read_bytes()
    assert len(read_rows(tmp_path / "batched")) == 12


def test_a_team_that_reads_obstacles_otherwise_runs_alone(tmp_path, root, monkeypatch):
    exp = load_experiment(_experiment(tmp_path, root))
    monkeypatch.setattr(AvoidObstacle, "per_trial_obstacles", False)
    assert make_plan(exp).keys == [None] * len(exp.conditions)


def test_batches_group_by_key_and_leave_every_worker_work():
    tasks = [(i, list(range(20))) for i in range(6)]
    keys = ["a", "a", "a", "b", None, None]
    batches = batching.plan_batches(tasks, keys, [6] * 6, workers=1)
    groups = sorted(sorted(i for i, _ in b.parts) for b in batches)
    assert groups == [[0, 1, 2], [3], [4], [5]]
    assert sorted(b.trials for b in batches) == [20, 20, 20, 60]
    # With more workers than batches the biggest are split, trials kept whole and in order.
    batches = batching.plan_batches(tasks[:1], ["a"], [6], workers=2)
    assert [b.parts for b in batches] == [[(0, list(range(5 * k, 5 * k + 5)))] for k in range(4)]


def test_the_largest_batch_keeps_to_the_dense_path():
    from pushpull.runtime.neighbors import DENSE_MAX_ENTRIES, choose

    for agents in (6, 15, 40, 100):
        size = batching.largest_batch(agents)
        assert size >= 1
        assert choose(agents, size) == "dense"
        assert size * agents * agents <= DENSE_MAX_ENTRIES


def test_a_team_with_a_sub_mission_shares_batches(root):
    from types import SimpleNamespace

    from pushpull.spec.models import load_scenario
    from pushpull.triggers import InScope

    team = compile_team(load_scenario(root / "scenarios/gallery/patrol.yaml"))
    assert any(isinstance(t, InScope) for t in team.triggers()), "the sub-mission's triggers"
    assert batching.batch_key(SimpleNamespace(settings=[]), team) is not None
