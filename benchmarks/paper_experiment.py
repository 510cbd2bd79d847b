"""Wall and CPU time of the whole paper experiment (36 conditions x 20 trials = 720 trials).

Runs `experiments/paper.yaml` from scratch into a temporary folder, as
`pushpull experiment run` does (checking every condition, then the trials over worker
processes), and prints the wall time, the CPU time of the simulations (summed over workers),
trials per second, and whether the target (at most 10 s of wall time) is met. Because other work
on the machine slows the wall time, the load average at the start is printed too; CPU time is
the figure to compare across busy runs. On a virtual machine the host may also take CPU time
from it for other guests ("steal"); the share of the machine's time stolen during the run is
printed where Linux reports it (/proc/stat), since it slows the wall time without any change in
pushpull. `--json` prints one JSON object; `--baseline FILE` compares with such an object saved
earlier (ratio > 1: faster now). `--unbatched` first runs the experiment with every condition in
batches of its own, the way it ran before conditions shared batches, and prints the ratio of the
two runs and whether their trials.csv are the same, byte for byte.

    python benchmarks/paper_experiment.py [--workers N] [--trials N] [--json] [--baseline FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

from pushpull.experiment.runner import default_workers, make_plan, run, warm_up
from pushpull.experiment.spec import load_experiment
from pushpull.experiment.store import read_rows

ROOT = Path(__file__).resolve().parent.parent
TARGET_S = 10.0


def cpu_ticks() -> list[int] | None:
    """The machine's CPU time so far, in ticks per state (/proc/stat's "cpu" line), if known."""
    try:
        with open("/proc/stat") as fh:
            fields = fh.readline().split()
    except OSError:
        return None
    return [int(v) for v in fields[1:9]] if fields and fields[0] == "cpu" else None


def steal_share(before: list[int] | None, after: list[int] | None) -> float | None:
    """The share of the machine's time taken by the host between two cpu_ticks() readings."""
    if before is None or after is None or len(before) < 8 or len(after) < 8:
        return None
    delta = [b - a for a, b in zip(before, after, strict=True)]
    total = sum(delta)
    return round(delta[7] / total, 3) if total > 0 else None


def measure(experiment: Path, workers: int, trials: int | None, batched: bool = True) -> dict:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    ticks = cpu_ticks()
    w0, c0 = time.perf_counter(), time.process_time()
    if workers != 1:
        warm_up()
    plan = make_plan(load_experiment(experiment), trials=trials)
    if not batched:  # every condition in batches of its own, as before batching
        plan.keys = [None] * len(plan.keys)
    plan_s = time.perf_counter() - w0
    with tempfile.TemporaryDirectory() as tmp:
        outcome = run(plan, Path(tmp) / "out", workers=workers, quiet=True)
        rows = read_rows(Path(tmp) / "out")
        csv_bytes = (Path(tmp) / "out" / "trials.csv").read_bytes()
    wall = time.perf_counter() - w0
    main_cpu = time.process_time() - c0
    stolen = steal_share(ticks, cpu_ticks())
    # Batches run until their last trial stops: the trial-steps the runtime actually computed.
    longest: dict[str, int] = {}
    count: dict[str, int] = {}
    for r in rows:
        c = r["condition"]
        longest[c] = max(longest.get(c, 0), int(r["steps_run"]))
        count[c] = count.get(c, 0) + 1
    trial_steps = sum(longest[c] * count[c] for c in longest)
    sim_cpu = sum(outcome.per_condition_cpu.values())
    cpu = sim_cpu + (main_cpu if outcome.workers > 1 else main_cpu - sim_cpu)
    return {
        "trials": outcome.ran,
        "conditions": len(plan.experiment.conditions),
        "workers": outcome.workers,
        "wall_s": round(wall, 2),
        "plan_s": round(plan_s, 2),
        "run_wall_s": round(outcome.wall_s, 2),
        "cpu_s": round(cpu, 2),
        "sim_cpu_s": round(sim_cpu, 2),
        "trials_per_s": round(outcome.ran / wall, 2),
        "trial_steps_per_cpu_s": round(trial_steps / sim_cpu, 1) if sim_cpu else None,
        "load_average_at_start": load,
        "steal_share": stolen,
        "trials_csv": csv_bytes,
    }


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--experiment", type=Path, default=ROOT / "experiments/paper.yaml")
    ap.add_argument("--workers", type=int, default=default_workers())
    ap.add_argument("--trials", type=int, help="trials per condition (default: the file's)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--baseline", type=Path, help="a JSON file written earlier with --json")
    ap.add_argument(
        "--unbatched",
        action="store_true",
        help="first run it with every condition in batches of its own (the baseline, in this "
        "run), print the ratio and whether trials.csv is the same",
    )
    args = ap.parse_args()
    alone = measure(args.experiment, args.workers, args.trials, False) if args.unbatched else None
    row = measure(args.experiment, args.workers, args.trials)
    same_csv = None if alone is None else alone.pop("trials_csv") == row["trials_csv"]
    row.pop("trials_csv")
    report = {
        "benchmark": "paper_experiment",
        "machine": platform.machine(),
        "cores": default_workers(),
        "python": platform.python_version(),
        **row,
    }
    if args.baseline:
        base = json.loads(args.baseline.read_text())
        report["ratio_vs_baseline"] = round(base["wall_s"] / row["wall_s"], 3)
        report["cpu_ratio_vs_baseline"] = round(base["cpu_s"] / row["cpu_s"], 3)
    if alone is not None:
        report["unbatched"] = alone
        report["cpu_ratio_vs_unbatched"] = round(alone["cpu_s"] / row["cpu_s"], 3)
        report["wall_ratio_vs_unbatched"] = round(alone["wall_s"] / row["wall_s"], 3)
        report["trials_csv_identical"] = same_csv
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    if alone is not None:
        print(
            f"each condition alone: {alone['wall_s']:.2f} s wall, {alone['cpu_s']:.2f} s CPU "
            f"(load at start {alone['load_average_at_start']})"
        )
    print(f"paper experiment: {row['conditions']} conditions, {row['trials']} trials")
    print(f"workers           {row['workers']} (of {report['cores']} cores)")
    print(f"load at start     {row['load_average_at_start']}")
    if row["steal_share"] is not None:
        print(f"stolen by host    {row['steal_share']:.1%} of the machine's time during the run")
    print(f"wall time         {row['wall_s']:.2f} s (checking conditions {row['plan_s']:.2f} s)")
    print(f"CPU time          {row['cpu_s']:.2f} s ({row['sim_cpu_s']:.2f} s in simulations)")
    print(f"trials per second {row['trials_per_s']:.2f}")
    print(f"trial-steps/CPU s {row['trial_steps_per_cpu_s']}")
    if "ratio_vs_baseline" in report:
        print(
            f"vs baseline       wall x{report['ratio_vs_baseline']}, "
            f"CPU x{report['cpu_ratio_vs_baseline']} (>1 = faster now)"
        )
    if alone is not None:
        print(
            f"vs each condition alone: CPU x{report['cpu_ratio_vs_unbatched']}, wall "
            f"x{report['wall_ratio_vs_unbatched']} (>1 = faster batched); trials.csv "
            + ("identical" if same_csv else "DIFFERENT")
        )
    met = row["wall_s"] <= TARGET_S
    print(
        f"target: the whole experiment in at most {TARGET_S:.0f} s: {row['wall_s']:.2f} s wall -> "
        + ("met" if met else "NOT met")
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
