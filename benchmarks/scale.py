"""Steps per second and peak memory of one large world: the scale scenario with N robots.

The team keeps scenarios/scale.yaml's proportions (1,000 marks : 20 shills : 5 pushers) and
every length of the world (arena, regions, the pushers' line, the anchored-wander radius) is
multiplied by sqrt(N / 1025), so the crowd's density, and with it the work per robot, stays
the same whatever N. Every step is run (early stopping is switched off).

Time is the best of --repeats runs: wall clock and processor time (the machine may be shared;
processor time is the steadier figure). Memory: the peak resident set size of the process
(resource.getrusage ru_maxrss, which includes Python and the libraries) and, from one more run
under tracemalloc, the peak of memory allocated by Python and numpy during a run.

With --lower-bound the same run also times, on the same start positions, a step that does the
least any crowd model with repulsion must do (`lower_bound`): one KD-tree build, one 3.5 m pair
query, a bincount sum of the repulsion, a wander direction, the speed cap and the clamp to the
arena. It prints pushpull's time per step over that one (the ratio; 2: twice the bound) at each
N given to --agents.

Large worlds search their neighbours on a grid compiled with Numba when it is installed
(pip install 'pushpull-robotics[fast]'), else with KD-trees; the report names which ran.
--compare-trees also times the same run with the KD-trees (PUSHPULL_REFERENCE=1, the
reference path) and prints the ratio.

    python benchmarks/scale.py --agents 1000 --steps 200 [--json] [--baseline FILE]
    python benchmarks/scale.py --agents 10000 100000 --steps 200 --lower-bound [--compare-trees]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import resource
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
import scipy
from scipy.spatial import cKDTree

from pushpull.runtime import gridsearch
from pushpull.runtime.engine import Runtime
from pushpull.runtime.neighbors import choose
from pushpull.runtime.reference import REFERENCE_ENV
from pushpull.spec.compile import Team, compile_team
from pushpull.spec.models import Scenario, load_scenario
from pushpull.targets.simulator import Simulator

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "scale.yaml"
BASE_AGENTS = 1025  # the scenario as written


def machine() -> dict:
    """The processor model (as lscpu names it) and the cores this process may use."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count() or 1
    return {
        "cpu": model,
        "cores": cores,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
    }


def scaled_scenario(agents: int) -> Scenario:
    """The scale scenario with `agents` robots and its world stretched to the same density."""
    sc = load_scenario(SCENARIO)
    spec = sc.spec
    team = spec.team
    base = {role: rs.count for role, rs in team.items()}
    total = sum(base.values())
    shills = max(1, round(agents * base["shill"] / total))
    pushers = max(1, round(agents * base["pusher"] / total))
    team["shill"].count, team["pusher"].count = shills, pushers
    team["mark"].count = max(1, agents - shills - pushers)
    s = math.sqrt(agents / BASE_AGENTS)
    spec.arena.width *= s
    spec.arena.height *= s
    spec.arena.origin = [v * s for v in spec.arena.origin]
    for region in spec.regions.values():
        region.center = [v * s for v in region.center]
        region.radius *= s
    for obstacle in spec.obstacles:
        obstacle.center = [v * s for v in obstacle.center]
    # The pushers wait on a line behind the crowd, as long as the start region is wide.
    at = np.asarray(team["pusher"].placement.at, float) * s
    y = np.linspace(at[:, 1].min(), at[:, 1].max(), pushers) if pushers > 1 else at[:1, 1]
    team["pusher"].placement.at = [[float(at[0, 0]), float(v)] for v in y]
    stretched: set[int] = set()  # missions may share an assemblage: stretch each once
    for mission in sc.missions.values():
        for asm in mission.assemblages.values():
            for term in asm.terms:
                if term.use.behavior == "StayNear" and id(term) not in stretched:
                    stretched.add(id(term))
                    term.params = dataclasses.replace(term.params, radius=term.params.radius * s)
    sc.stop_when = None  # run every step
    return sc


def lower_bound(pos: np.ndarray, bounds, steps: int, seed: int = 0) -> np.ndarray:
    """`steps` steps of the one-query crowd: repel within 3.5 m, wander, cap the speed, clamp.

    `pos` [N, 2] start positions (not changed); returns the end positions.
    """
    rng = np.random.default_rng(seed)
    pos = pos.copy()
    n = len(pos)
    xmin, ymin, xmax, ymax = bounds
    r, speed, cap = 3.5, 0.2, 0.2
    for _ in range(steps):
        pairs = cKDTree(pos, balanced_tree=False).query_pairs(r, output_type="ndarray")
        i = np.concatenate([pairs[:, 0], pairs[:, 1]])
        j = np.concatenate([pairs[:, 1], pairs[:, 0]])
        ox, oy = pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1]
        d = np.sqrt(ox * ox + oy * oy)
        w = np.divide(r - d, r * d, out=np.zeros(d.shape), where=d > 1e-9)
        angle = 2.0 * np.pi * rng.random(n)
        vx = np.bincount(i, weights=w * ox, minlength=n) + 0.75 * np.cos(angle)
        vy = np.bincount(i, weights=w * oy, minlength=n) + 0.75 * np.sin(angle)
        length = speed * np.sqrt(vx * vx + vy * vy)
        scale = speed * np.where(length > cap, cap / np.maximum(length, 1e-300), 1.0)
        pos[:, 0] = np.minimum(np.maximum(pos[:, 0] + vx * scale, xmin), xmax)
        pos[:, 1] = np.minimum(np.maximum(pos[:, 1] + vy * scale, ymin), ymax)
    return pos


def measure_lower_bound(agents: int, steps: int, repeats: int) -> dict:
    """Time `lower_bound` on the scale scenario's start positions for `agents` robots."""
    sc = scaled_scenario(agents)
    team = compile_team(sc)
    sim = Simulator(sc.spec, team.world, sc.spec.seed, [0])
    sim.reset()
    start = sim.sense()[0].copy()
    wall, cpu = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        lower_bound(start, team.world.bounds, steps)
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return {"wall_s": round(min(wall), 4), "cpu_s": round(min(cpu), 4)}


def searches(method: str) -> str:
    """What answers the neighbour queries of a run with this method."""
    if method == "dense":
        return "dense arrays"
    if gridsearch.available():
        import numba

        return f"compiled grid (Numba {numba.__version__})"
    return "KD-trees"


def measure_trees(agents: int, steps: int, trials: int, repeats: int, method) -> dict:
    """`measure` with the compiled grid switched off (the reference path: KD-trees)."""
    before = os.environ.get(REFERENCE_ENV)
    os.environ[REFERENCE_ENV] = "1"
    try:
        return measure(agents, steps, trials, repeats, method)
    finally:
        if before is None:
            del os.environ[REFERENCE_ENV]
        else:
            os.environ[REFERENCE_ENV] = before


def run_once(sc: Scenario, team: Team, steps: int, trials: int, method: str) -> None:
    indices = list(range(trials))
    sim = Simulator(sc.spec, team.world, sc.spec.seed, indices)
    Runtime(team, sim, sc.spec.seed, indices, neighbors=method).run(steps)


def measure(agents: int, steps: int, trials: int, repeats: int, method: str | None) -> dict:
    sc = scaled_scenario(agents)
    team = compile_team(sc)
    n = team.world.n_agents
    method = method or choose(n, trials)
    wall, cpu = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        run_once(sc, team, steps, trials, method)
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    tracemalloc.start()
    run_once(sc, team, steps, trials, method)
    _, traced = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    best_wall, best_cpu = min(wall), min(cpu)
    return {
        "search": searches(method),
        "agents": n,
        "team": {r.name: r.agents.stop - r.agents.start for r in team.roles},
        "trials": trials,
        "steps": steps,
        "neighbors": method,
        "wall_s": round(best_wall, 4),
        "cpu_s": round(best_cpu, 4),
        "steps_per_s": round(steps / best_wall, 1),
        "steps_per_s_cpu": round(steps / best_cpu, 1),
        "peak_rss_mib": round(rss / 1024, 1),
        "peak_traced_mib": round(traced / 2**20, 1),
    }


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--agents", type=int, nargs="+", default=[BASE_AGENTS], help="robots in the world"
    )
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--trials", type=int, default=1, help="trials run at once (a batch)")
    ap.add_argument("--repeats", type=int, default=3, help="best of N runs")
    ap.add_argument(
        "--neighbors",
        choices=["auto", "dense", "kdtree"],
        default="auto",
        help="neighbour method (auto: chosen by team size, as in every run)",
    )
    ap.add_argument(
        "--lower-bound",
        action="store_true",
        help="also time the one-query lower bound and print the ratio to it",
    )
    ap.add_argument(
        "--compare-trees",
        action="store_true",
        help="also time the run with KD-trees instead of the compiled grid, and print the ratio",
    )
    ap.add_argument("--json", action="store_true", help="print JSON")
    ap.add_argument("--baseline", type=Path, help="a JSON file written earlier with --json")
    args = ap.parse_args()
    if min(args.agents) < 3 or args.steps < 1 or args.trials < 1 or args.repeats < 1:
        ap.error("--agents must be at least 3; --steps, --trials and --repeats at least 1")
    if args.baseline and len(args.agents) > 1:
        ap.error("--baseline compares one world: give one --agents value")
    if args.lower_bound and args.trials != 1:
        ap.error("--lower-bound times one trial: leave --trials at 1")
    method = None if args.neighbors == "auto" else args.neighbors
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    reports = []
    for agents in args.agents:
        row = measure(agents, args.steps, args.trials, args.repeats, method)
        report = {"benchmark": "scale", "machine": machine(), "loadavg_at_start": load, **row}
        if args.lower_bound:
            bound = measure_lower_bound(agents, args.steps, args.repeats)
            report["lower_bound_cpu_s"] = bound["cpu_s"]
            report["lower_bound_wall_s"] = bound["wall_s"]
            report["ratio_to_lower_bound"] = round(row["cpu_s"] / bound["cpu_s"], 3)
        if args.compare_trees:
            trees = measure_trees(agents, args.steps, args.trials, args.repeats, method)
            report["trees_cpu_s"] = trees["cpu_s"]
            report["trees_steps_per_s_cpu"] = trees["steps_per_s_cpu"]
            report["ratio_to_trees"] = round(row["cpu_s"] / trees["cpu_s"], 3)
        if args.baseline:
            try:
                base = json.loads(args.baseline.read_text())
                report["ratio_vs_baseline"] = round(
                    row["steps_per_s_cpu"] / base["steps_per_s_cpu"], 3
                )
                report["ratio_vs_baseline_wall"] = round(
                    row["steps_per_s"] / base["steps_per_s"], 3
                )
            except (OSError, ValueError, KeyError) as exc:
                print(f"error: cannot read baseline {args.baseline}: {exc}", file=sys.stderr)
                return 2
        reports.append(report)
        if not args.json:
            print_report(report, args.repeats)
    if args.json:
        print(json.dumps(reports[0] if len(reports) == 1 else reports, indent=2))
    return 0


def print_report(report: dict, repeats: int) -> None:
    """One world's figures, ratios and targets as text."""
    m = report["machine"]
    print(
        f"scale scenario: {report['agents']} robots {report['team']}, {report['trials']} trial(s)"
    )
    print(
        f"machine: {m['cpu']}, {m['cores']} cores; neighbours: {report['neighbors']}, "
        f"searched with {report['search']}; load average at start: {report['loadavg_at_start']}"
    )
    print(
        f"{report['steps']} steps, best of {repeats}: {report['wall_s']:.3f} s wall, "
        f"{report['cpu_s']:.3f} s cpu -> {report['steps_per_s']:.1f} steps/s "
        f"({report['steps_per_s_cpu']:.1f} per cpu second)"
    )
    print(
        f"peak memory: {report['peak_rss_mib']:.1f} MiB resident (ru_maxrss, whole process), "
        f"{report['peak_traced_mib']:.1f} MiB allocated during a run (tracemalloc)"
    )
    if "ratio_vs_baseline" in report:
        print(
            f"vs baseline: x{report['ratio_vs_baseline']} (cpu), "
            f"x{report['ratio_vs_baseline_wall']} (wall); >1 = faster now"
        )
    if "ratio_to_trees" in report:
        print(
            f"the same run on KD-trees: {report['trees_cpu_s']:.3f} s cpu "
            f"({report['trees_steps_per_s_cpu']:.1f} steps/s) -> this run / trees = "
            f"{report['ratio_to_trees']:.2f}"
        )
    if "ratio_to_lower_bound" in report:
        steps = report["steps"]
        print(
            f"lower bound (one tree, one 3.5 m pair query, bincount, wander, cap, clamp): "
            f"{report['lower_bound_cpu_s']:.3f} s cpu ({1e3 * report['lower_bound_cpu_s'] / steps:.2f}"
            f" ms a step) -> pushpull / bound = {report['ratio_to_lower_bound']:.2f}"
        )
    n, rate = report["agents"], report["steps_per_s_cpu"]
    targets = {1000: (100.0, None), 10000: (100.0, 2.0), 100000: (10.0, 2.5)}
    for agents, (need, within) in targets.items():
        if abs(n - agents) <= agents * 0.05:
            ok = rate >= need
            print(
                f"target: {agents} agents at >= {need:g} steps/s: "
                f"{rate:.1f} per cpu second -> {'met' if ok else 'NOT met'}"
            )
            if within is not None and "ratio_to_lower_bound" in report:
                ok = report["ratio_to_lower_bound"] <= within
                print(
                    f"target: within {within:g}x the lower bound: "
                    f"{report['ratio_to_lower_bound']:.2f} -> {'met' if ok else 'NOT met'}"
                )
            if agents == 100000:
                ok = report["peak_rss_mib"] < 600
                print(
                    f"target: memory under 600 MiB: {report['peak_rss_mib']:.0f} MiB resident"
                    f" -> {'met' if ok else 'NOT met'}"
                )
    print()


if __name__ == "__main__":
    sys.exit(main())
