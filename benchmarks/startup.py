"""How quickly the `pushpull` command starts, against Python itself on the same machine.

Runs, in turns so that a busy machine slows each alike, --repeats times each:

- bare Python (`python -c pass`),
- the import baseline (`python -c "import numpy, yaml, pydantic"`, the libraries validation
  cannot do without),
- one pydantic model defined and validated after the same imports (the least any validation
  through pydantic costs: pydantic's first validator imports importlib.metadata, and with it
  the email package, and scans every installed distribution for pydantic plugins),
- `pushpull --help`,
- `pushpull mission validate missions/mark.yaml`,

with byte-code cached as in an installed package (in a temporary PYTHONPYCACHEPREFIX, so the
checkout is left as it is), and prints the best and the median wall-clock time of each (processor time too: on a shared
machine it is the steadier figure), then the two targets: `mission validate` within 1.5x the
import baseline, and `--help` within 0.15 s of bare Python, each with its ratio or difference
from the best wall-clock times (judged) and from the best processor times; and the pydantic
floor against the import baseline, and `mission validate` against that floor, which say how
much of the gap is pydantic's and how much pushpull's. Exits 1 when a target is missed.

    python benchmarks/startup.py [--repeats 15] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VALIDATE_RATIO = 1.5  # mission validate / import baseline, at most
HELP_OVER_BARE_S = 0.15  # pushpull --help - bare Python, at most
PYDANTIC_FLOOR = (
    "import numpy, yaml, pydantic\n"
    "from pydantic import BaseModel\n"
    "class M(BaseModel):\n"
    "    x: int\n"
    "M(x=1)\n"
)


def _pushpull() -> list[str]:
    """The installed console script beside this Python, else `python -m pushpull`."""
    script = Path(sys.executable).with_name("pushpull")
    if script.is_file() and os.access(script, os.X_OK):
        return [str(script)]
    found = shutil.which("pushpull")
    return [found] if found else [sys.executable, "-m", "pushpull"]


def commands() -> dict[str, list[str]]:
    py, pp = sys.executable, _pushpull()
    return {
        "bare Python": [py, "-c", "pass"],
        "import numpy, yaml, pydantic": [py, "-c", "import numpy, yaml, pydantic"],
        "+ one pydantic model validated": [py, "-c", PYDANTIC_FLOOR],
        "pushpull --help": [*pp, "--help"],
        "pushpull mission validate": [*pp, "mission", "validate", "missions/mark.yaml"],
    }


def _environment(cache: str) -> dict[str, str]:
    """This environment, with byte-code cached (in `cache`) as an installed package has it."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = cache
    return env


def _once(cmd: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall-clock and processor seconds (the child's user + system time) of one run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{done.stderr.decode(errors='replace')}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def measure(repeats: int) -> dict[str, dict[str, float]]:
    cmds = commands()
    wall: dict[str, list[float]] = {k: [] for k in cmds}
    cpu: dict[str, list[float]] = {k: [] for k in cmds}
    with tempfile.TemporaryDirectory(prefix="pushpull-pycache-") as cache:
        env = _environment(cache)
        for cmd in cmds.values():  # write the byte-code and warm the file cache first
            _once(cmd, env)
        for _ in range(repeats):
            for name, cmd in cmds.items():
                w, c = _once(cmd, env)
                wall[name].append(w)
                cpu[name].append(c)
    return {
        name: {
            "best_s": round(min(wall[name]), 4),
            "median_s": round(statistics.median(wall[name]), 4),
            "best_cpu_s": round(min(cpu[name]), 4),
        }
        for name in cmds
    }


def targets(t: dict[str, dict[str, float]]) -> dict[str, dict]:
    def ratio(key: str) -> float:
        return t["pushpull mission validate"][key] / t["import numpy, yaml, pydantic"][key]

    def over(key: str) -> float:
        return t["pushpull --help"][key] - t["bare Python"][key]

    def share(a: str, b: str, key: str) -> float:
        return round(t[a][key] / t[b][key], 3)

    floor, base = "+ one pydantic model validated", "import numpy, yaml, pydantic"

    return {
        "validate_ratio": {
            "value": round(ratio("best_s"), 3),
            "cpu": round(ratio("best_cpu_s"), 3),
            "target": VALIDATE_RATIO,
        },
        "help_over_bare_s": {
            "value": round(over("best_s"), 4),
            "cpu": round(over("best_cpu_s"), 4),
            "target": HELP_OVER_BARE_S,
        },
        "pydantic_floor_ratio": {
            "value": share(floor, base, "best_s"),
            "cpu": share(floor, base, "best_cpu_s"),
        },
        "validate_over_floor_ratio": {
            "value": share("pushpull mission validate", floor, "best_s"),
            "cpu": share("pushpull mission validate", floor, "best_cpu_s"),
        },
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=15, help="runs of each command (15)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()
    times = measure(max(1, args.repeats))
    met = targets(times)
    ok = all(m["value"] <= m["target"] for m in met.values() if "target" in m)
    if args.json:
        print(json.dumps({"times": times, "targets": met, "met": ok, "repeats": args.repeats}))
        return 0 if ok else 1
    print(f"{'command':<32} {'best s':>8} {'median s':>9} {'best CPU s':>11}")
    for name, t in times.items():
        print(f"{name:<32} {t['best_s']:>8.3f} {t['median_s']:>9.3f} {t['best_cpu_s']:>11.3f}")
    v, h = met["validate_ratio"], met["help_over_bare_s"]
    print(
        f"mission validate / import baseline: {v['value']:.2f}x wall, {v['cpu']:.2f}x CPU "
        f"(target <= {v['target']}x) " + ("met" if v["value"] <= v["target"] else "MISSED")
    )
    print(
        f"--help - bare Python: {h['value']:.3f} s wall, {h['cpu']:.3f} s CPU "
        f"(target <= {h['target']} s) " + ("met" if h["value"] <= h["target"] else "MISSED")
    )
    f, o = met["pydantic_floor_ratio"], met["validate_over_floor_ratio"]
    print(
        f"one pydantic model validated / import baseline: {f['value']:.2f}x wall, "
        f"{f['cpu']:.2f}x CPU (pydantic's share: no validation through it starts quicker)"
    )
    print(
        f"mission validate / one pydantic model validated: {o['value']:.2f}x wall, "
        f"{o['cpu']:.2f}x CPU (pushpull's share)"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
