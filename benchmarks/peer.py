"""pushpull against a peer: the same model written for Mesa (benchmarks/mesa_port.py), timed in
the same run, per trial-step (one trial advanced by one step).

Two worlds of the paper experiment: the default one (4 marks, 1 shill, 1 pusher, no obstacle)
and the 15-robot obstacle world (12 marks, 2 shills, 1 pusher, the small obstacle). pushpull
runs a batch of 1 trial and one of 20 trials (every array has a trial axis); Mesa, which has
no batches, runs 1 model and 20 models one after another. Every trial runs the full step limit
(early stopping is switched off in both). Time is processor time (the machine may be shared),
the best of --repeats runs; the load average at the start is printed with it. The ratio
pushpull / Mesa is the time per trial-step of pushpull over Mesa's: below 1, pushpull is
faster (0.5: twice as fast). The marks in the goal at the end, averaged over the trials, show
that the two are the same model (their random numbers differ, so only roughly the same).

    pip install -e '.[bench]'     # Mesa
    python benchmarks/peer.py [--steps 2000] [--batches 1 20] [--repeats 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scale import machine

from pushpull.experiment.spec import load_experiment
from pushpull.spec.compile import compile_team
from pushpull.targets.simulate import simulate

ROOT = Path(__file__).resolve().parent.parent
WORLDS = {
    "default": {"marks": "4", "obstacle": "none", "team": "1P1S"},
    "obstacle": {"marks": "12", "obstacle": "small", "team": "1P2S"},
}


def pushpull_world(labels: dict[str, str]):
    """The paper experiment's condition with these labels, early stopping off."""
    exp = load_experiment(ROOT / "experiments" / "paper.yaml")
    cond = next(c for c in exp.conditions if c.labels == labels)
    scenario, _ = exp.load(cond)
    scenario.stop_when = None
    return scenario


def time_pushpull(labels: dict[str, str], batch: int, steps: int, repeats: int) -> dict:
    scenario = pushpull_world(labels)
    team = compile_team(scenario)
    best, moved = float("inf"), 0.0
    for _ in range(repeats):
        c0 = time.process_time()
        _, result = simulate(scenario, trials=batch, steps=steps, team=team)
        best = min(best, time.process_time() - c0)
        moved = float(np.mean(result.in_region / result.n_measured))
    return {"cpu_s": best, "us_per_trial_step": 1e6 * best / (batch * steps), "moved": moved}


def time_mesa(labels: dict[str, str], batch: int, steps: int, repeats: int) -> dict:
    from mesa_port import PushPull

    counts = {role: int(n) for n, role in re.findall(r"(\d+)([PS])", labels["team"])}
    obstacles = {"none": (), "small": (((140.0, 40.0), 3.0),), "large": (((140.0, 40.0), 10.0),)}
    kw = {
        "marks": int(labels["marks"]),
        "shills": counts.get("S", 0),
        "pushers": counts.get("P", 0),
        "obstacles": obstacles[labels["obstacle"]],
    }
    best, moved = float("inf"), 0.0
    for _ in range(repeats):
        c0 = time.process_time()
        models = []
        for trial in range(batch):
            model = PushPull(seed=trial, **kw)
            for _ in range(steps):
                model.step()
            models.append(model)
        best = min(best, time.process_time() - c0)
        moved = float(np.mean([m.in_goal() / len(m.marks) for m in models]))
    return {"cpu_s": best, "us_per_trial_step": 1e6 * best / (batch * steps), "moved": moved}


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--batches", type=int, nargs="+", default=[1, 20])
    ap.add_argument("--repeats", type=int, default=3, help="best of N runs")
    ap.add_argument("--worlds", nargs="+", choices=list(WORLDS), default=list(WORLDS))
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if args.steps < 1 or args.repeats < 1 or min(args.batches) < 1:
        ap.error("--steps, --repeats and every batch must be at least 1")
    try:
        import mesa
    except ImportError:
        print("error: Mesa is not installed: pip install -e '.[bench]'", file=sys.stderr)
        return 2
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    rows = []
    for world in args.worlds:
        labels = WORLDS[world]
        for batch in args.batches:
            ours = time_pushpull(labels, batch, args.steps, args.repeats)
            peer = time_mesa(labels, batch, args.steps, args.repeats)
            rows.append(
                {
                    "world": world,
                    "labels": labels,
                    "batch": batch,
                    "steps": args.steps,
                    "pushpull_us": round(ours["us_per_trial_step"], 2),
                    "mesa_us": round(peer["us_per_trial_step"], 2),
                    "ratio": round(ours["us_per_trial_step"] / peer["us_per_trial_step"], 3),
                    "pushpull_moved": round(ours["moved"], 3),
                    "mesa_moved": round(peer["moved"], 3),
                }
            )
    report = {
        "benchmark": "peer",
        "machine": machine(),
        "mesa": mesa.__version__,
        "loadavg_at_start": load,
        "rows": rows,
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    m = report["machine"]
    print(f"pushpull vs Mesa {mesa.__version__}: {args.steps} steps, best of {args.repeats}")
    print(f"machine: {m['cpu']}, {m['cores']} cores; load average at start: {load}")
    print(
        f"{'world':>9} {'batch':>5} {'pushpull µs':>12} {'Mesa µs':>9} {'ratio':>7}"
        f" {'speed-up':>8}  moved (pushpull / Mesa)"
    )
    for r in rows:
        print(
            f"{r['world']:>9} {r['batch']:>5} {r['pushpull_us']:>12.1f} {r['mesa_us']:>9.1f}"
            f" {r['ratio']:>7.3f} {1 / r['ratio']:>7.2f}x  {r['pushpull_moved']:.2f} / {r['mesa_moved']:.2f}"
        )
    print("µs of processor time per trial-step; ratio = pushpull / Mesa (below 1: pushpull faster)")
    one = next((r for r in rows if r["world"] == "default" and r["batch"] == 1), None)
    if one and one["steps"] == 2000:
        ok = one["ratio"] <= 0.5
        print(
            f"target: one default-world trial at least 2x faster than Mesa: "
            f"{1 / one['ratio']:.2f}x -> {'met' if ok else 'NOT met'}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
