"""One condition's trials: the plan of a run, the batch that runs them, and their rows.

What both executors of an experiment share: the local worker processes
(pushpull.experiment.runner) and a Dask cluster (pushpull.experiment.cluster).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

from pushpull.errors import PushpullError, SpecError
from pushpull.experiment.grid import Condition
from pushpull.experiment.spec import (
    RESULT_COLUMNS,
    Experiment,
)
from pushpull.runtime.engine import RunResult, Runtime
from pushpull.runtime.obstacles import Obstacles
from pushpull.spec.compile import compile_team, obstacles_of
from pushpull.spec.models import ScenarioSpec
from pushpull.targets.simulate import simulate
from pushpull.targets.simulator import Simulator


class ConditionFailed(PushpullError):
    """A condition could not be run (its files changed and broke, or a behaviour failed)."""

    exit_code = 1


@dataclass
class Plan:
    """What a run does: the experiment, its arguments resolved, and the manifest describing it."""

    experiment: Experiment
    seed: int
    trials: int
    steps: int | None  # None: each condition's scenario gives its own
    columns: list[str]
    seeds: list[int]  # per condition
    agents: list[int]  # per condition: robots in the team (to start the biggest first)
    manifest: dict[str, Any]
    trial_bytes: list[int] = field(default_factory=list)  # per condition: memory of one trial
    # Per condition: what it shares with the conditions it may share a batch with (None:
    # alone; see pushpull.experiment.batching). All None: every condition in its own batches.
    keys: list[str | None] = field(default_factory=list)


def role_column(role: str) -> str:
    """The column of trials.csv holding a role's number of agents: mark -> marks."""
    return f"{role}s"


def result_columns(exp: Experiment, spec: ScenarioSpec) -> list[str]:
    """trials.csv's columns: the condition, its factors, team sizes, obstacle, then outcomes."""
    cols = ["condition", *exp.factors]
    cols += [role_column(r) for r in spec.team if role_column(r) not in cols]
    if "obstacle" not in cols:
        cols.append("obstacle")
    cols += RESULT_COLUMNS
    return cols


def obstacle_text(spec: ScenarioSpec) -> str:
    """'none', or each obstacle as 'r3@140,40' joined by '+' (the column when no factor sets it)."""
    if not spec.obstacles:
        return "none"
    return "+".join(f"r{o.radius:g}@{o.center[0]:g},{o.center[1]:g}" for o in spec.obstacles)


def trial_rows(
    exp: Experiment, cond: Condition, spec: ScenarioSpec, seed: int, result: RunResult
) -> list[dict[str, Any]]:
    """One row per trial of a batch, keyed by trials.csv's columns."""
    base: dict[str, Any] = {"condition": cond.index, **cond.labels}
    for role, rs in spec.team.items():
        base.setdefault(role_column(role), rs.count)
    base.setdefault("obstacle", obstacle_text(spec))
    out = []
    n = result.n_measured
    for b, trial in enumerate(result.trials):
        first = int(result.all_in_step[b])
        inside = int(result.in_region[b])
        out.append(
            {
                **base,
                "trial": trial,
                "seed": seed,
                "proportion_in_goal": repr(inside / n) if n else "",
                "steps_to_all_in_goal": first if first >= 0 else "",
                "steps_run": int(result.steps_run[b]),
                "in_goal": inside,
                "measured": n,
            }
        )
    return out


def run_condition(
    exp: Experiment, index: int, trials: list[int], seed: int, steps: int | None
) -> tuple[list[dict[str, Any]], float]:
    """Run some trials of one condition in one batch: their rows, and the processor time used."""
    c0 = time.process_time()
    cond = exp.conditions[index]
    try:
        scenario, _ = exp.load(cond)
        _, result = simulate(scenario, seed=seed, trials=trials, steps=steps)
    except SpecError as exc:
        raise ConditionFailed(f"condition {index} ({cond.title}):\n{exc}") from None
    except Exception as exc:  # a behaviour's failure, reported with its condition
        raise ConditionFailed(f"condition {index} ({cond.title}): {exc}") from None
    return trial_rows(exp, cond, scenario.spec, seed, result), time.process_time() - c0


def run_batch(
    exp: Experiment, parts: list[tuple[int, list[int]]], seeds: list[int], steps: int | None
) -> list[tuple[int, list[dict[str, Any]], float]]:
    """Run trials of one or more conditions (parts: condition index, trials) as one batch:
    per condition its index, rows, and its share of the processor time used."""
    if len(parts) == 1:
        index, trials = parts[0]
        rows, seconds = run_condition(exp, index, trials, seeds[index], steps)
        return [(index, rows, seconds)]
    c0 = time.process_time()
    titles = "; ".join(f"{i} ({exp.conditions[i].title})" for i, _ in parts)
    try:
        loaded = [exp.load(exp.conditions[i])[0] for i, _ in parts]
        team = compile_team(loaded[0])
        obstacles, order, trial_seeds = [], [], []
        for (index, trials), scenario in zip(parts, loaded, strict=True):
            obstacles += [obstacles_of(scenario.spec)] * len(trials)
            order += trials
            trial_seeds += [seeds[index]] * len(trials)
        team.world.trial_obstacles = Obstacles.per_trial(obstacles)
        sim = Simulator(loaded[0].spec, team.world, trial_seeds[0], order, seeds=trial_seeds)
        runtime = Runtime(team, sim, trial_seeds[0], order, seeds=trial_seeds)
        result = runtime.run(steps or loaded[0].spec.steps)
    except SpecError as exc:
        raise ConditionFailed(f"conditions {titles}:\n{exc}") from None
    except Exception as exc:  # a behaviour's failure, reported with its conditions
        raise ConditionFailed(f"conditions {titles}: {exc}") from None
    seconds = time.process_time() - c0
    out, start = [], 0
    for (index, trials), scenario in zip(parts, loaded, strict=True):
        part = _trials_of(result, slice(start, start + len(trials)))
        rows = trial_rows(exp, exp.conditions[index], scenario.spec, seeds[index], part)
        out.append((index, rows, seconds * len(trials) / len(order)))
        start += len(trials)
    return out


def _trials_of(result: RunResult, sl: slice) -> RunResult:
    """The part of a batch's result that belongs to the trials `sl` (a run without traces)."""
    return dataclasses.replace(
        result,
        trials=result.trials[sl],
        steps_run=result.steps_run[sl],
        all_in_step=result.all_in_step[sl],
        in_region=result.in_region[sl],
        occupancy=result.occupancy[sl],
    )
