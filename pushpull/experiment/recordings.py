"""`experiment run --record-trials K`: the first K trials of each condition as MCAP files.

A trial's numbers depend only on its condition's seed and its index, not on the batch it runs
in (pushpull/runtime/seeding.py), so recording runs those trials again, one condition at a time, with
every step kept; the recording is the trial trials.csv reports. The results folder holds one
experiment (its run.json says which), so a recording already there is that trial's: it is
kept, never written again, and a run stopped while recording finishes the rest when run again.
"""

from __future__ import annotations

from pathlib import Path

from pushpull.outputs.mcap import write_mcap
from pushpull.outputs.progress import Progress
from pushpull.outputs.trace import Trace
from pushpull.outputs.vectors import DEFAULT_ROBOTS
from pushpull.targets.simulate import simulate
from pushpull.views.style import default_style


def recording_name(condition: int, trial: int) -> str:
    return f"condition-{condition}-trial-{trial}.mcap"


def record_trials(plan, folder: Path, k: int, quiet: bool = False) -> tuple[list[Path], list[Path]]:
    """Write `folder`/condition-C-trial-T.mcap for the first `k` trials of every condition
    that has none yet; the recordings written, and those kept."""
    exp = plan.experiment
    folder.mkdir(parents=True, exist_ok=True)
    style = default_style()
    written, kept = [], []
    with Progress(len(exp.conditions), "recording", unit="conditions", quiet=quiet) as progress:
        for cond, seed in zip(exp.conditions, plan.seeds, strict=True):
            trials = []
            for trial in range(min(k, plan.trials)):
                path = folder / recording_name(cond.index, trial)
                if path.exists():
                    kept.append(path)
                else:
                    trials.append(trial)
            if not trials:
                progress.update()
                continue
            scenario, _ = exp.load(cond)
            n = sum(rs.count for rs in scenario.spec.team.values())
            team, result = simulate(
                scenario,
                seed=seed,
                trials=trials,
                steps=plan.steps,
                record=True,
                vectors=list(range(n)) if 0 < n <= DEFAULT_ROBOTS else None,
            )
            for b, trial in enumerate(trials):
                path = folder / recording_name(cond.index, trial)
                write_mcap(Trace.from_run(team, result, b), path, style)
                written.append(path)
            progress.update()
    return written, kept
