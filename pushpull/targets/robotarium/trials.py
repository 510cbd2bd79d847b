"""Many seeds of a scenario on the Robotarium target, as a table of figures.

    python -m pushpull.targets.robotarium.trials scenarios/robotarium.yaml --seeds 0-19

One row per seed (iterations of the library's start-up phase, steps, measured agents in the
region, violations, closest approach between the library's collision points, largest wheel
speed), then the totals, for the `rps` importable here. docs/robotarium.md quotes its output.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from pushpull.runtime.engine import Runtime
from pushpull.spec.models import load_scenario
from pushpull.targets.robotarium import find_rps
from pushpull.targets.robotarium.target import robotarium_target


def _seeds(text: str) -> list[int]:
    first, _, last = text.partition("-")
    return list(range(int(first), int(last or first) + 1))


def run_seed(scenario, seed: int, steps: int | None = None) -> dict:
    """One trial on the Robotarium target: the summary figures of its run."""
    team, target = robotarium_target(scenario, seed=seed)
    result = Runtime(team, target, seed, [0]).run(steps or scenario.spec.steps)
    report = target.report()
    return {
        "seed": seed,
        "startup": report["startup_iterations"],
        "steps": int(result.steps_run[0]),
        "in_region": int(result.in_region[0]),
        "measured": result.n_measured,
        **report["violations"],
        "closest": report["closest_approach"],
        "max_wheel": report["commands"]["max_wheel"],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pushpull.targets.robotarium.trials")
    parser.add_argument("scenario")
    parser.add_argument("--seeds", default="0-19", help="A-B: seeds A to B (default 0-19)")
    parser.add_argument("--steps", type=int, help="step limit (default: the scenario's)")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    lib = find_rps()
    print(f"rps {lib.version} ({lib.generation})")
    print("seed startup  steps  in  boundary collision actuator barrier  closest  max_wheel")
    rows = []
    start = time.perf_counter()
    for seed in _seeds(args.seeds):
        r = run_seed(scenario, seed, args.steps)
        rows.append(r)
        print(
            f"{r['seed']:>4} {r['startup']:>7} {r['steps']:>6} {r['in_region']:>3} {r['boundary']:>9} "
            f"{r['collision']:>9} {r['actuator']:>8} {r['barrier_failures']:>7} "
            f"{r['closest']:>8.3f} {r['max_wheel']:>10.2f}",
            flush=True,
        )
    done = [r for r in rows if r["in_region"] == r["measured"]]
    steps = [r["steps"] for r in done]
    startup = [r["startup"] for r in rows]
    if any(startup):
        print(
            f"start-up phase: median {statistics.median(startup)}, range {min(startup)}-{max(startup)} iterations"
        )
    print(
        f"{scenario.spec.name}: all {rows[0]['measured']} in the region in {len(done)} of "
        f"{len(rows)} trials; steps when all in: median "
        f"{statistics.median(steps) if steps else '-'}, range "
        f"{(min(steps), max(steps)) if steps else '-'}; mean in the region "
        f"{statistics.mean(r['in_region'] for r in rows):.2f}; at least "
        f"{max(rows[0]['measured'] - 1, 0)} in {sum(r['in_region'] >= r['measured'] - 1 for r in rows)} "
        f"of {len(rows)}"
    )
    print(
        "violations: boundary {}, collision {}, actuator {}, barrier failures {}; closest "
        "approach {:.3f} m; largest wheel speed {:.2f} rad/s; {:.0f} s".format(
            *(sum(r[k] for r in rows) for k in ("boundary", "collision", "actuator")),
            sum(r["barrier_failures"] for r in rows),
            min(r["closest"] for r in rows),
            max(r["max_wheel"] for r in rows),
            time.perf_counter() - start,
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
