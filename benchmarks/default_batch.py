"""Steps per second and peak memory of the default scenario for batches of 1, 20 and 100 trials.

Every trial runs the full step limit (early stopping is switched off) so that figures compare
across versions. Time is the best of --repeats runs (wall clock and processor time; on a shared
machine processor time is the steadier figure). Memory: the peak of memory allocated by Python
and numpy during one more run under tracemalloc, per batch, and the peak resident set size of
the whole process (resource.getrusage ru_maxrss). Prints a table, or JSON with --json;
--baseline FILE compares with a saved JSON run and prints the ratio (>1 = faster now).

    python benchmarks/default_batch.py [--steps 2000] [--batches 1 20 100] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import sys
import time
import tracemalloc
from pathlib import Path

from pushpull.spec.compile import compile_team
from pushpull.targets.simulate import scenario_with_mission, simulate

ROOT = Path(__file__).resolve().parent.parent


def measure(batch: int, steps: int, repeats: int) -> dict:
    scenario = scenario_with_mission(ROOT / "missions/mark.yaml", None)
    scenario.stop_when = None  # run every step, so that runs of any outcome compare
    team = compile_team(scenario)
    wall, cpu = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        simulate(scenario, trials=batch, steps=steps, team=team)
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    best_wall, best_cpu = min(wall), min(cpu)
    tracemalloc.start()
    simulate(scenario, trials=batch, steps=steps, team=team)
    _, traced = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {
        "trials": batch,
        "steps": steps,
        "wall_s": round(best_wall, 4),
        "cpu_s": round(best_cpu, 4),
        "steps_per_s": round(steps / best_wall, 1),
        "trial_steps_per_s": round(batch * steps / best_wall, 1),
        "peak_traced_mib": round(traced / 2**20, 2),
    }


def cpu_model() -> str:
    """The processor model, as lscpu names it."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--batches", type=int, nargs="+", default=[1, 20, 100])
    ap.add_argument("--repeats", type=int, default=3, help="best of N runs")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--baseline", type=Path, help="a JSON file written earlier with --json")
    args = ap.parse_args()
    rows = [measure(b, args.steps, args.repeats) for b in args.batches]
    report = {
        "benchmark": "default_batch",
        "machine": platform.machine(),
        "cpu": cpu_model(),
        "cores": cores(),
        "python": platform.python_version(),
        "peak_rss_mib": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "rows": rows,
    }
    if args.baseline:
        base = {r["trials"]: r for r in json.loads(args.baseline.read_text())["rows"]}
        for r in rows:
            if r["trials"] in base:
                r["ratio_vs_baseline"] = round(base[r["trials"]]["wall_s"] / r["wall_s"], 3)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"default scenario, {args.steps} steps, best of {args.repeats}")
    print(f"machine: {report['cpu']}, {report['cores']} cores")
    print(
        f"{'trials':>6} {'wall s':>8} {'cpu s':>8} {'steps/s':>9} {'trial-steps/s':>14}"
        f" {'peak MiB':>9}  ratio"
    )
    for r in rows:
        ratio = r.get("ratio_vs_baseline", "")
        print(
            f"{r['trials']:>6} {r['wall_s']:>8.3f} {r['cpu_s']:>8.3f} {r['steps_per_s']:>9.1f} {r['trial_steps_per_s']:>14.1f} {r['peak_traced_mib']:>9.2f}  {ratio}"
        )
    print(
        f"peak memory: traced per run (tracemalloc) as above; {report['peak_rss_mib']:.1f} MiB"
        " resident for the whole process (ru_maxrss)"
    )
    target = next((r for r in rows if r["trials"] == 20 and r["steps"] == 2000), None)
    if target:
        print(
            f"target: 20 trials x 2000 steps under 2 s: {target['wall_s']:.3f} s wall -> "
            + ("met" if target["wall_s"] < 2 else "NOT met")
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
