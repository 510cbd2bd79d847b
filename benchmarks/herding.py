"""The herding plugin on the small-team path: one trial per step, scalar kernels against numpy.

One trial of the herding scenario (behaviors/pushpull-herding/scenarios/herding.yaml: 12
cohesive marks, 1 shill, the shepherd pusher) is timed on the small-team path, where every
class is computed by its scalar kernel, and on the numpy path (PUSHPULL_REFERENCE=1). The
built-ins' reference is timed the same way: the paper's default world (scenarios/default.yaml:
4 marks, 1 shill, 1 pusher) and, as the like-for-like one, that world with 12 marks
(`paper-12`: the paper experiment's 12-mark, no-obstacle, 1P/1S condition, the herding
scenario's world and team sizes with the paper's own missions). The speed-up is the numpy
path's time per step over the scalar path's: a plugin whose classes have kernels should get
about the built-ins' speed-up for a team of its size (the scalar path's cost grows with the
pairs of robots, the numpy path's much less).

Every step is run (early stopping is switched off). Time is processor time (the machine may be
shared) of `Runtime.run` alone (compiling the team is left out), the best of --repeats runs;
the load average at the start is printed with it. The two paths' results (occupancy, the marks
in the goal at the end) are checked equal, byte for byte.

    python benchmarks/herding.py [--steps 2000] [--repeats 5] [--worlds herding paper-12 default]
                                 [--json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scale import machine

from pushpull.runtime.engine import RunResult, Runtime
from pushpull.runtime.reference import REFERENCE_ENV
from pushpull.spec.compile import compile_team
from pushpull.spec.models import load_scenario
from pushpull.targets.simulator import Simulator

ROOT = Path(__file__).resolve().parent.parent
#: Each world: its scenario file and the number of marks (None: the file's).
WORLDS = {
    "herding": (ROOT / "behaviors" / "pushpull-herding" / "scenarios" / "herding.yaml", None),
    "paper-12": (ROOT / "scenarios" / "default.yaml", 12),
    "default": (ROOT / "scenarios" / "default.yaml", None),
}
PATHS = {"scalar": "0", "numpy": "1"}  # the path -> PUSHPULL_REFERENCE


def time_path(world: str, path: str, steps: int, repeats: int) -> tuple[dict, RunResult]:
    """Best processor time of one trial of `world` for `steps` steps on `path`."""
    path_of, marks = WORLDS[world]
    scenario = load_scenario(path_of)
    if marks is not None:
        scenario.spec.team["mark"].count = marks
    team = dataclasses.replace(compile_team(scenario), stop_when=None)  # every step runs
    seed, trials = scenario.spec.seed, [0]
    before = os.environ.get(REFERENCE_ENV)
    os.environ[REFERENCE_ENV] = PATHS[path]
    try:
        best, result = float("inf"), None
        for _ in range(repeats):
            rt = Runtime(team, Simulator(scenario.spec, team.world, seed, trials), seed, trials)
            if rt.path != path:
                raise SystemExit(f"error: {world} ran on the {rt.path} path, not the {path} one")
            c0 = time.process_time()
            result = rt.run(steps)
            best = min(best, time.process_time() - c0)
    finally:
        if before is None:
            del os.environ[REFERENCE_ENV]
        else:
            os.environ[REFERENCE_ENV] = before
    assert result is not None
    row = {
        "world": world,
        "path": path,
        "robots": team.world.n_agents,
        "steps": steps,
        "cpu_s": round(best, 4),
        "us_per_step": round(1e6 * best / steps, 2),
        "in_goal": int(result.in_region[0]),
        "measured": result.n_measured,
    }
    return row, result


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=5, help="best of N runs")
    ap.add_argument("--worlds", nargs="+", choices=list(WORLDS), default=list(WORLDS))
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if args.steps < 1 or args.repeats < 1:
        ap.error("--steps and --repeats must be at least 1")
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    rows, speedups = [], {}
    for world in args.worlds:
        timed = {path: time_path(world, path, args.steps, args.repeats) for path in PATHS}
        (fast, a), (ref, b) = timed["scalar"], timed["numpy"]
        if a.occupancy.tobytes() != b.occupancy.tobytes() or a.in_region[0] != b.in_region[0]:
            print(f"error: {world}: the two paths' results differ", file=sys.stderr)
            return 1
        rows += [fast, ref]
        speedups[world] = round(ref["us_per_step"] / fast["us_per_step"], 2)
    report = {
        "benchmark": "herding",
        "machine": machine(),
        "loadavg_at_start": load,
        "repeats": args.repeats,
        "rows": rows,
        "speedup": speedups,
    }
    for ref in ("paper-12", "default"):
        if "herding" in speedups and ref in speedups:
            report[f"herding_over_{ref}"] = round(speedups["herding"] / speedups[ref], 3)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    m = report["machine"]
    print(f"one trial, {args.steps} steps, best of {args.repeats}: scalar kernels against numpy")
    print(f"machine: {m['cpu']}, {m['cores']} cores; load average at start: {load}")
    print(f"{'world':>8} {'robots':>6} {'scalar µs':>10} {'numpy µs':>9} {'speed-up':>8}  in goal")
    for world, x in speedups.items():
        fast, ref = (r for r in rows if r["world"] == world)
        print(
            f"{world:>8} {fast['robots']:>6} {fast['us_per_step']:>10.1f}"
            f" {ref['us_per_step']:>9.1f} {x:>7.2f}x  {fast['in_goal']} / {fast['measured']}"
        )
    print("µs of processor time per step; speed-up = numpy µs / scalar µs (same results)")
    for ref in ("paper-12", "default"):
        if f"herding_over_{ref}" in report:
            print(
                f"the herding plugin's speed-up is {report[f'herding_over_{ref}']:.2f} times "
                f"the built-ins' in {ref}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
