"""What the gallery's missions do, over many trials, beside the paper's team in the same world.

For each mission of docs/gallery.md: the scenario with the gallery mission flying its role, and
the same scenario with the paper's mission for that role (the baseline; the sentries have none,
as the paper has no such role). Prints, per team, the mean proportion of marks in
the goal at the end, the trials with every mark in, and the share of the role's time spent in
each of its states.

    python benchmarks/gallery.py [--trials 20] [--seed 1]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from pushpull.spec.models import load_mission
from pushpull.targets.simulate import scenario_with_mission, simulate

ROOT = Path(__file__).resolve().parent.parent
GALLERY = [  # (scenario, gallery mission, the paper's mission for its role or None)
    ("sentry", "sentry", None),
    ("relay", "relay", "shill"),
    ("stuck", "pusher_recover", "pusher"),
    ("patrol", "patrol_sentry", None),
]


def measure(scenario: Path, mission: Path, trials: int, seed: int) -> dict:
    role = load_mission(mission).role
    sc = scenario_with_mission(mission, scenario)
    team, result = simulate(sc, seed=seed, trials=trials)
    share = {}
    for r in team.roles:
        if r.name != role:
            continue
        occ = result.occupancy[:, r.first_state : r.first_state + len(r.state_names)].sum(0)
        share = {s: occ[i] / max(1, occ.sum()) for i, s in enumerate(r.state_names)}
    return {
        "role": role,
        "moved": float(np.mean(result.in_region / max(1, result.n_measured))),
        "all_in": int(np.sum(result.all_in_step >= 0)),
        "share": share,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    print(f"{args.trials} trials per team, seed {args.seed}")
    print(f"{'scenario':<8} {'mission':<38} {'moved':>6} {'all in':>7}  time in each state")
    for scen, mission, paper in GALLERY:
        scenario = ROOT / "scenarios" / "gallery" / f"{scen}.yaml"
        runs = [
            ("missions/gallery/" + mission + ".yaml", ROOT / "missions/gallery" / f"{mission}.yaml")
        ]
        if paper:
            runs.append((f"missions/{paper}.yaml (paper)", ROOT / "missions" / f"{paper}.yaml"))
        for label, file in runs:
            m = measure(scenario, file, args.trials, args.seed)
            states = ", ".join(f"{s} {v:.2f}" for s, v in m["share"].items())
            print(
                f"{scen:<8} {label:<38} {m['moved']:>6.3f} {m['all_in']:>4}/{args.trials}  {states}"
            )


if __name__ == "__main__":
    main()
