"""What recording the behaviours' vectors costs: the default run with and without them.

Runs the default scenario (one trial, until every mark is in the goal) three ways, each the
best of --repeats runs in processor time: no trace, a trace of positions and states, and that
trace with every robot's vectors. Prints each time and its ratio to the first, so the cost of
recording, and that not recording costs nothing, can be read off.

    python benchmarks/vectors.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from pushpull.spec.compile import compile_team
from pushpull.targets.simulate import scenario_with_mission, simulate

ROOT = Path(__file__).resolve().parent.parent


def best(repeats: int, **kw) -> tuple[float, int]:
    scenario = scenario_with_mission(ROOT / "missions" / "mark.yaml", None)
    team = compile_team(scenario)
    times, steps = [], 0
    for _ in range(repeats):
        start = time.process_time()
        _, result = simulate(scenario, team=team, **kw)
        times.append(time.process_time() - start)
        steps = int(result.steps_run[0])
    return min(times), steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    plain, steps = best(args.repeats)
    rows = [
        ("no trace", plain),
        ("trace (positions, states)", best(args.repeats, record=True)[0]),
        ("trace + vectors of all 6 robots", best(args.repeats, record=True, vectors=range(6))[0]),
    ]
    print(f"default scenario, 1 trial, {steps} steps; best of {args.repeats} (processor time)")
    for name, secs in rows:
        print(f"  {name:<34} {secs:7.3f} s  {1e6 * secs / steps:7.1f} us/step  x{secs / plain:.2f}")


if __name__ == "__main__":
    main()
