"""The cost model behind the experiment runner's batch sizes (pushpull/experiment/batching.py).

Times one step of B trials for several B on two of the paper's worlds (6 robots without an
obstacle, 15 robots with the small one), every trial running every step, and fits
`step = fixed + pair * B * N**2` by least squares (N robots: the dense neighbour arrays are
B x N x N). Prints each measurement, the fit, and how far the fit is from each measurement;
the constants STEP_FIXED_S and STEP_PAIR_S in batching.py are such a fit. Processor time, the
best of --repeats runs; the load average is printed with it (the machine may be shared).

    python benchmarks/batch_cost.py [--steps 300] [--batches 1 20 60 120] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peer import WORLDS, pushpull_world

from pushpull.experiment.batching import STEP_FIXED_S, STEP_PAIR_S, step_cost
from pushpull.spec.compile import compile_team
from pushpull.targets.simulate import simulate


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--batches", type=int, nargs="+", default=[1, 20, 60, 120])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    if args.steps < 1 or args.repeats < 1 or min(args.batches) < 1:
        ap.error("--steps, --repeats and every batch must be at least 1")
    print(f"load average at start: {os.getloadavg() if hasattr(os, 'getloadavg') else None}")
    rows = []
    for world, labels in WORLDS.items():
        scenario = pushpull_world(labels)
        team = compile_team(scenario)
        n = team.world.n_agents
        for batch in args.batches:
            best = float("inf")
            for _ in range(args.repeats):
                c0 = time.process_time()
                simulate(scenario, trials=batch, steps=args.steps, team=team)
                best = min(best, time.process_time() - c0)
            rows.append((world, n, batch, best / args.steps))
    x = np.array([b * n * n for _, n, b, _ in rows], float)
    y = np.array([t for *_, t in rows])
    pair, fixed = np.polyfit(x, y, 1)
    print(f"{'world':>9} {'N':>3} {'B':>4} {'step µs':>9} {'fit µs':>8} {'model µs':>9}")
    for world, n, b, t in rows:
        print(
            f"{world:>9} {n:>3} {b:>4} {1e6 * t:>9.1f} {1e6 * (fixed + pair * b * n * n):>8.1f}"
            f" {1e6 * step_cost(b, n):>9.1f}"
        )
    print(f"fit: STEP_FIXED_S = {fixed:.3g}, STEP_PAIR_S = {pair:.3g}")
    print(
        f"in use (batching.py): STEP_FIXED_S = {STEP_FIXED_S:.3g}, STEP_PAIR_S = {STEP_PAIR_S:.3g}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
