"""Which trials of an experiment run together in one batch.

A batch advances all its trials with one Python-level step, so the fixed cost of a step (a few
hundred small numpy calls for the paper's teams) is shared by every trial in it. Conditions
whose scenarios differ only in their obstacles can share a batch: each trial then has its own
obstacles (pushpull.runtime.obstacles), its own seed and index, and so its own numbers, bit for bit the
ones it has alone (tests/test_experiment_batching.py). Conditions that differ in anything else
(team sizes, parameters, step limits) run in batches of their own.

How big a batch: the cost model below, measured with `benchmarks/batch_cost.py` on the paper's
worlds, gives the time of one step of B trials of N robots as
`STEP_FIXED_S + STEP_PAIR_S * B * N**2` (the dense neighbour arrays are B x N x N). A batch is
made as large as the cost model says is still worth it, `MAX_FIXED_SHARE` of the step at most
being fixed cost, within the dense path's limit (larger batches would go to the KD-tree path,
slower for small teams) and the memory there is (pushpull.spec.admission's estimate of a trial); and
batches are split again while there are fewer than two per worker, so that every worker has
work until the end.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

from pushpull.experiment.grid import Condition
from pushpull.runtime.neighbors import DENSE_MAX_AGENTS, DENSE_MAX_ENTRIES
from pushpull.spec.compile import Team

#: Cost model of one step (seconds of processor time), fitted by benchmarks/batch_cost.py.
STEP_FIXED_S = 4.0e-4
STEP_PAIR_S = 5.0e-8
#: A batch grows until the fixed cost is at most this share of its step.
MAX_FIXED_SHARE = 0.1


@dataclass
class Batch:
    """Trials run as one batch: (condition index, trial indices) for each condition in it."""

    parts: list[tuple[int, list[int]]]
    agents: int

    @property
    def trials(self) -> int:
        return sum(len(t) for _, t in self.parts)


def batch_key(condition: Condition, team: Team) -> str | None:
    """What a condition shares with every condition it may share a batch with: all its
    settings but the obstacles. None when it must run alone: a behaviour or trigger of its
    team reads the obstacles other than per trial (`per_trial_obstacles`)."""
    parts: list[object] = [leaf for expression in team.triggers() for leaf in expression.leaves()]
    parts += [b for role in team.roles for a in role.assemblages for b in a.behaviors]
    if not all(getattr(obj, "per_trial_obstacles", False) for obj in parts):
        return None
    kept = [
        [s.kind, s.name, list(s.path), s.value]
        for s in condition.settings
        if not (s.kind == "scenario" and s.path and s.path[0] == "obstacles")
    ]
    return json.dumps(kept, sort_keys=True, default=str)


def step_cost(batch: int, agents: int) -> float:
    """Seconds of processor time for one step of `batch` trials of `agents` robots."""
    return STEP_FIXED_S + STEP_PAIR_S * batch * agents * agents


def largest_batch(agents: int) -> int:
    """The batch size past which the cost model sees little gain, within the dense limit."""
    per_trial = STEP_PAIR_S * agents * agents
    size = math.ceil(STEP_FIXED_S * (1 - MAX_FIXED_SHARE) / (MAX_FIXED_SHARE * per_trial))
    if agents <= DENSE_MAX_AGENTS:
        size = min(size, DENSE_MAX_ENTRIES // max(1, agents * agents))
    return max(1, size)


def plan_batches(
    tasks: list[tuple[int, list[int]]],
    keys: list[str | None],
    agents: list[int],
    workers: int,
    room: list[int] | None = None,
) -> list[Batch]:
    """Group the missing trials of each condition (`tasks`) into batches, biggest first.

    `room`: per condition, the most trials a batch holding it may have (memory), if known.
    """
    groups: dict[object, list[tuple[int, list[int]]]] = {}
    for index, trials in tasks:
        key = keys[index] if keys[index] is not None else ("alone", index)
        groups.setdefault(key, []).append((index, trials))
    batches = []
    for parts in groups.values():
        n = agents[parts[0][0]]
        size = largest_batch(n)
        if room is not None:
            size = max(1, min([size, *(room[i] for i, _ in parts)]))
        batches.extend(_split(parts, n, size))
    # Fewer than two batches per worker leaves workers idle at the end: split the biggest.
    while len(batches) < 2 * workers:
        big = max(batches, key=lambda b: b.trials, default=None)
        if big is None or big.trials < 2:
            break
        batches.remove(big)
        batches.extend(_split(big.parts, big.agents, math.ceil(big.trials / 2)))
    batches.sort(key=lambda b: -step_cost(b.trials, b.agents))
    return batches


def _split(parts: list[tuple[int, list[int]]], agents: int, size: int) -> list[Batch]:
    """Batches of at most `size` trials, in order, a condition's trials kept together where
    they fit."""
    total = sum(len(t) for _, t in parts)
    count = math.ceil(total / size)
    size = math.ceil(total / count)  # as even as possible
    out, current, room = [], [], size
    for index, trials in parts:
        trials = list(trials)
        while trials:
            take, trials = trials[:room], trials[room:]
            current.append((index, take))
            room -= len(take)
            if room == 0:
                out.append(Batch(current, agents))
                current, room = [], size
    if current:
        out.append(Batch(current, agents))
    return out
