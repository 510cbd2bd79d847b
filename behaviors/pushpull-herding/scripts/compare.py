"""Compare the herding behaviours with the paper's in its 12-mark conditions; print a table.

The world is pushpull's scenarios/default.yaml (the paper's arena, regions, motion and
placements) with 12 marks and each variant's missions. For each obstacle (none, small, large),
shill count (1, 2) and team variant, run 20 trials of 2000 steps in one batch with
pushpull.targets.simulate.simulate and report the proportion of the 12 marks in the goal at the end (mean,
median, standard deviation), how many trials brought all 12 in, and the share of the
shepherd's time spent collecting.

    python behaviors/pushpull-herding/scripts/compare.py [--trials 20] [--steps 2000] [--seed 1]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from pushpull.spec.models import Circle, load_scenario
from pushpull.targets.simulate import simulate

HERE = Path(__file__).resolve().parent.parent
CORE = HERE.parent.parent
OBSTACLES = {
    "none": [],
    "small": [Circle(center=[140.0, 40.0], radius=3.0)],
    "large": [Circle(center=[140.0, 40.0], radius=10.0)],
}
# Team variants: which mark and pusher missions fly (the shill's is the paper's throughout).
VARIANTS = {
    "paper": (CORE / "missions/mark.yaml", CORE / "missions/pusher.yaml"),
    "shepherd": (CORE / "missions/mark.yaml", HERE / "missions/pusher.yaml"),
    "cohesive": (HERE / "missions/mark.yaml", CORE / "missions/pusher.yaml"),
    "both": (HERE / "missions/mark.yaml", HERE / "missions/pusher.yaml"),
    "rear": (CORE / "missions/mark.yaml", HERE / "missions/pusher_rear.yaml"),
    "both-rear": (HERE / "missions/mark.yaml", HERE / "missions/pusher_rear.yaml"),
}


def condition(variant: str, obstacle: str, shills: int, marks: int = 12):
    """pushpull's default scenario with the variant's missions, the obstacle and team size set."""
    mark, pusher = VARIANTS[variant]
    base = load_scenario(CORE / "scenarios/default.yaml", override={"mark": mark, "pusher": pusher})
    team = dict(base.spec.team)
    team["mark"] = team["mark"].model_copy(update={"count": marks})
    team["shill"] = team["shill"].model_copy(update={"count": shills})
    spec = base.spec.model_copy(update={"team": team, "obstacles": OBSTACLES[obstacle]})
    return dataclasses.replace(base, spec=spec)


def measure(variant: str, obstacle: str, shills: int, trials: int, steps: int, seed: int) -> dict:
    scenario = condition(variant, obstacle, shills)
    team, result = simulate(scenario, seed=seed, trials=trials, steps=steps)
    prop = result.in_region / result.n_measured
    pusher = next(r for r in team.roles if r.name == "pusher")
    occ = result.occupancy[:, pusher.first_state : pusher.first_state + len(pusher.state_names)]
    collect = (
        occ[:, pusher.state_names.index("Collect")].sum() / max(occ.sum(), 1)
        if "Collect" in pusher.state_names
        else None
    )
    done = result.all_in_step[result.all_in_step >= 0]
    return {
        "variant": variant,
        "obstacle": obstacle,
        "shills": shills,
        "mean": float(prop.mean()),
        "median": float(np.median(prop)),
        "sd": float(prop.std(ddof=1)),
        "all_in": int((result.all_in_step >= 0).sum()),
        "median_steps_all_in": float(np.median(done)) if len(done) else None,
        "collect_share": None if collect is None else float(collect),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--json", help="also write the rows to this file")
    args = ap.parse_args()
    rows = []
    print(
        f"12 marks, {args.trials} trials x {args.steps} steps, seed {args.seed}; "
        "proportion of marks in the goal"
    )
    print(
        f"{'obstacle':<8} {'team':<6} {'variant':<9} {'mean':>6} {'median':>6} {'sd':>6} "
        f"{'all in':>6} {'steps':>6} {'collect':>7} {'time s':>6}"
    )
    for obstacle in OBSTACLES:
        for shills in (2, 1):
            for variant in args.variants:
                t0 = time.perf_counter()
                r = measure(variant, obstacle, shills, args.trials, args.steps, args.seed)
                r["seconds"] = time.perf_counter() - t0
                rows.append(r)
                steps = (
                    "-" if r["median_steps_all_in"] is None else f"{r['median_steps_all_in']:.0f}"
                )
                coll = "-" if r["collect_share"] is None else f"{r['collect_share']:.2f}"
                print(
                    f"{obstacle:<8} {'1P/' + str(shills) + 'S':<6} {variant:<9} {r['mean']:6.3f} "
                    f"{r['median']:6.3f} {r['sd']:6.3f} {r['all_in']:>6} {steps:>6} {coll:>7} "
                    f"{r['seconds']:6.1f}",
                    flush=True,
                )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
