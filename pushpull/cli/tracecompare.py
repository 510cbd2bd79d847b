"""`pushpull trace compare SIM RUN`: how two runs of one scenario differ, step by step.

Either run is a folder written by `pushpull mission run --out DIR` (or its trace.csv), or the
file an exported Robotarium script writes (`pushpull_run.json`, returned by the Robotarium
under "Data Files"), or a folder holding one. The comparison is the paper's own question of
simulation against the testbed: the position error of every robot at every step, the steps
each role spent in each state, the marks in the goal and the step they were all in, and the
verdict of the Robotarium's end-of-script check where a run has one.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pushpull.cli.args import add_force
from pushpull.errors import Problem, SpecError
from pushpull.targets.robotarium import RUN_FILE, RUN_FORMAT

if TYPE_CHECKING:  # numpy and the trace reader load when a comparison runs, not with the CLI
    import numpy as np

    from pushpull.outputs.trace import Trace

VERDICT_WORDS = ("No errors", "No hard errors", "Errors detected", "will NOT run")


@dataclass
class Run:
    """One run to compare: its trace, which agents are measured in which region, and more."""

    name: str
    trace: Trace
    measure_role: str
    measure_region: str
    library_report: list[str] | None = None  # the end-of-script check's lines, if it ran
    library: str = ""  # e.g. "rps 2.1.0 (2.x)"
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        """The line of the end-of-script check that says whether the script passes."""
        if self.library_report is None:
            return "none: not run on the Robotarium's library"
        for line in self.library_report:
            if any(w in line for w in VERDICT_WORDS):
                return line.strip()
        return "none: the check printed no verdict"

    def measured(self) -> range:
        a, b = self.trace.world["roles"].get(self.measure_role, (0, 0))
        return range(a, b)

    def in_region(self) -> np.ndarray:
        """[T] measured agents inside the measured region at each step."""
        import numpy as np

        region = self.trace.world["regions"][self.measure_region]
        pos = self.trace.pos[:, list(self.measured())]
        d2 = ((pos - np.asarray(region["center"], float)) ** 2).sum(axis=-1)
        return (d2 <= float(region["radius"]) ** 2).sum(axis=1)

    def arrival(self) -> int | None:
        """The first step with every measured agent in the region (None: never)."""
        import numpy as np

        n = len(self.measured())
        hits: np.ndarray | list[int] = np.flatnonzero(self.in_region() == n) if n else []
        return int(hits[0]) if len(hits) else None

    def time_in_state(self) -> dict[str, dict[str, int]]:
        """Agent-steps each role spent in each state (every step but the last, as a run counts)."""
        import numpy as np

        out = {}
        state = self.trace.state[:-1]
        for role, names in self.trace.world["states"].items():
            a, b = self.trace.world["roles"][role]
            counts = np.bincount(state[:, a:b].ravel(), minlength=len(names))
            out[role] = {s: int(counts[k]) for k, s in enumerate(names)}
        return out


def _bad(path: str, message: str) -> SpecError:
    return SpecError([Problem(path, 1, 1, message)])


def load_run(path: str | Path) -> Run:
    """A run folder, its trace.csv, or an exported script's data file; located errors else."""
    from pushpull.outputs.trace import read_run
    from pushpull.spec.reading import display_path

    path = Path(path)
    if path.is_dir() and (path / RUN_FILE).is_file() and not (path / "trace.csv").exists():
        path = path / RUN_FILE
    if path.suffix == ".json" and path.name != "summary.json":
        return _load_robot_file(path)
    trace, summary = read_run(path)  # the summary's fields are checked there
    name = display_path(path)
    rob = summary.get("robotarium") or {}
    role = summary.get("measure_role") or "mark"
    region = summary.get("measure_region") or "goal"
    _check_measure(role, region, trace.world, name)
    return Run(
        name=name,
        trace=trace,
        measure_role=role,
        measure_region=region,
        library_report=rob.get("library_report"),
        library=_library(rob.get("library")),
    )


def _library(lib: Any) -> str:
    return f"rps {lib.get('version')} ({lib.get('generation')})" if lib else ""


def _check_measure(role: str, region: str, world: dict[str, Any], name: str) -> None:
    from pushpull.escaping import printable

    if region not in world["regions"] or role not in world["roles"]:
        raise _bad(
            name,
            f"measure names role '{printable(role)}' and region '{printable(region)}', "
            "not in its world",
        )


#: The fields of a Robotarium run file that a comparison reads, besides its world, poses and
#: states: each with the types it may hold (None: absent or null).
_RUN_FIELDS: dict[str, tuple[type, ...]] = {
    "measure": (dict,),
    "library": (dict,),
    "library_report": (list,),
    "startup_iterations": (int,),
    "to_start": (int, float),
    "violations": (dict,),
}


def _load_robot_file(path: Path) -> Run:
    import numpy as np

    from pushpull.outputs.trace import Trace
    from pushpull.spec.admission import check_values, check_world, n_agents
    from pushpull.spec.reading import DATA_LIMIT, display_path, load_json

    name = display_path(path)
    data = load_json(path, DATA_LIMIT, what="Robotarium run file")
    hint = f"give the {RUN_FILE} an exported Robotarium script wrote, or a run folder"
    if not isinstance(data, dict) or data.get("format") != RUN_FORMAT:
        raise _bad(name, f"not a pushpull Robotarium run file (no format: {RUN_FORMAT}); {hint}")
    if data.get("version") != 1:
        raise _bad(name, "written by a newer pushpull (version is not 1); export again")
    world = check_world(data.get("world"), name)
    read = {k: data.get(k) for k in _RUN_FIELDS}
    check_values(read, name)
    for key, kinds in _RUN_FIELDS.items():
        v = read[key]
        if v is not None and (not isinstance(v, kinds) or isinstance(v, bool)):
            raise _bad(name, f"'{key}' must be {' or '.join(k.__name__ for k in kinds)}")
    measure, lib, report = read["measure"] or {}, read["library"] or {}, read["library_report"]
    role, region = measure.get("role", "mark"), measure.get("region", "goal")
    if not (isinstance(role, str) and isinstance(region, str)):
        raise _bad(name, "'measure' must name a role and a region")
    if not all(isinstance(v, str | int | float) for v in lib.values()):
        raise _bad(name, "'library' must hold its version and generation as text")
    if report is not None and not all(isinstance(s, str) for s in report):
        raise _bad(name, "'library_report' must be a list of lines of text")
    _check_measure(role, region, world, name)
    n = n_agents(world)
    poses = _array(data.get("poses"), name, "poses", float, (None, n, 3))
    states = _array(data.get("states"), name, "states", int, (poses.shape[0], n))
    for r, (a, b) in world["roles"].items():
        bad = (states[:, a:b] < 0) | (states[:, a:b] >= len(world["states"][r]))
        if bad.any():
            t, i = np.argwhere(bad)[0]
            raise _bad(name, f"states[{t}][{a + i}] is not a state of {r}")
    return Run(
        name=name,
        trace=Trace(world=world, pos=poses[:, :, :2], state=states, title=name),
        measure_role=role,
        measure_region=region,
        library_report=report,
        library=_library(lib),
        extra={k: read[k] for k in ("startup_iterations", "to_start", "violations")},
    )


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _nested(value: Any, depth: int) -> bool:
    """Whether `value` is lists nested `depth` deep with numbers (not booleans, not text that
    numpy would read as numbers) at the bottom."""
    level = [value]
    for _ in range(depth):
        if not all(isinstance(v, list) for v in level):
            return False
        level = [x for v in level for x in v]
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in level)


def _array(value: Any, name: str, key: str, kind: type, shape: tuple) -> np.ndarray:
    """`value` as an array of `shape` (None: any length, at least 1) of finite numbers."""
    import numpy as np

    from pushpull.spec.admission import COORD_LIMIT

    want = " x ".join("T" if s is None else str(s) for s in shape)
    arr = None
    if _nested(value, len(shape)):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):  # ragged
            arr = None
    if (
        arr is None
        or arr.ndim != len(shape)
        or any(s is not None and a != s for a, s in zip(arr.shape, shape, strict=True))
        or arr.shape[0] < 1
    ):
        raise _bad(
            name, f"'{key}' must be a {want} array (steps x robots{' x 3' * (kind is float)})"
        )
    if not (np.isfinite(arr).all() and (np.abs(arr) <= COORD_LIMIT).all()):
        raise _bad(
            name, f"'{key}' holds a value that is not a finite number (within {COORD_LIMIT:g})"
        )
    if kind is int:
        if (arr != np.round(arr)).any():
            raise _bad(name, f"'{key}' must hold whole numbers (state indices)")
        return arr.astype(np.int64)
    return arr


def compare(sim: Run, run: Run) -> dict[str, Any]:
    """The differences of two runs of one team, as plain data."""
    import numpy as np

    if sim.trace.world["roles"] != run.trace.world["roles"]:
        raise SpecError(
            [
                Problem(
                    run.name,
                    0,
                    0,
                    f"its team {run.trace.world['roles']} is not that of {sim.name} "
                    f"({sim.trace.world['roles']}): compare runs of one scenario",
                )
            ]
        )
    steps = min(sim.trace.n_steps, run.trace.n_steps)
    err = np.hypot(*(sim.trace.pos[:steps] - run.trace.pos[:steps]).transpose(2, 0, 1))
    roles = sim.trace.agent_roles
    robots = []
    for i in range(sim.trace.n_agents):
        e = err[:, i]
        robots.append(
            {
                "robot": i,
                "role": roles[i],
                "mean": float(e.mean()),
                "max": float(e.max()),
                "max_step": int(e.argmax()),
                "final": float(e[-1]),
            }
        )

    def side(r: Run) -> dict[str, Any]:
        inside = r.in_region()
        return {
            "file": r.name,
            "library": r.library,
            "steps": r.trace.n_steps - 1,
            "marks_in_goal": int(inside[-1]),
            "marks": len(r.measured()),
            "all_in_step": r.arrival(),
            "time_in_state": r.time_in_state(),
            "verdict": r.verdict,
        }

    return {
        "compared_steps": steps,
        "position_error": robots,
        "max_error": float(err.max()),
        "sim": side(sim),
        "run": side(run),
        "error": err,
    }


def format_comparison(c: dict[str, Any]) -> str:
    """The comparison as text."""
    s, r = c["sim"], c["run"]
    lines = [
        f"sim  {s['file']}" + (f"  [{s['library']}]" if s["library"] else ""),
        f"run  {r['file']}" + (f"  [{r['library']}]" if r["library"] else ""),
        f"steps compared {c['compared_steps']} (sim ran {s['steps']}, run {r['steps']})",
        "position error per robot (m):  mean     max  (at step)   final",
    ]
    for e in c["position_error"]:
        lines.append(
            f"  robot {e['robot']:>2} {e['role']:<10} {e['mean']:>9.4f} {e['max']:>7.4f} "
            f"({e['max_step']:>6}) {e['final']:>9.4f}"
        )

    def when(x: dict[str, Any]) -> str:
        return "never" if x["all_in_step"] is None else f"at step {x['all_in_step']}"

    lines.append(
        f"marks in goal: sim {s['marks_in_goal']} of {s['marks']} (all in {when(s)}), "
        f"run {r['marks_in_goal']} of {r['marks']} (all in {when(r)})"
    )
    lines.append("time in state (agent-steps):       sim      run")
    for role, states in s["time_in_state"].items():
        for state, n in states.items():
            m = r["time_in_state"].get(role, {}).get(state, 0)
            lines.append(f"  {role + '.' + state:<30} {n:>7} {m:>8}")
    lines.append(f"verdict sim: {s['verdict']}")
    lines.append(f"verdict run: {r['verdict']}")
    return "\n".join(lines)


def plot_comparison(c: dict[str, Any], sim: Run, run: Run, out: Path) -> None:
    """Per-step error per robot, marks in the goal over time, and time in state."""
    import matplotlib
    import numpy as np

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pushpull.outputs.files import write_atomic

    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(9, 10), dpi=120)
    for e in c["position_error"]:
        ax1.plot(c["error"][:, e["robot"]], lw=0.9, label=f"robot {e['robot']} ({e['role']})")
    ax1.set_xlabel("step")
    ax1.set_ylabel("position error (m)")
    ax1.set_title("sim vs run: distance between the two positions of each robot")
    ax1.legend(fontsize=7, ncol=3)
    ax2.plot(sim.in_region(), label="sim", lw=1.2)
    ax2.plot(run.in_region(), label="run", lw=1.2, ls="--")
    ax2.set_xlabel("step")
    ax2.set_ylabel(f"{sim.measure_role}s in {sim.measure_region}")
    ax2.legend(fontsize=8)
    labels, a, b = [], [], []
    for role, states in c["sim"]["time_in_state"].items():
        for state, n in states.items():
            labels.append(f"{role}.{state}")
            a.append(n)
            b.append(c["run"]["time_in_state"].get(role, {}).get(state, 0))
    x = np.arange(len(labels))
    ax3.bar(x - 0.2, a, 0.4, label="sim")
    ax3.bar(x + 0.2, b, 0.4, label="run")
    ax3.set_xticks(x, labels, rotation=30, ha="right", fontsize=7)
    ax3.set_ylabel("agent-steps")
    ax3.legend(fontsize=8)
    fig.tight_layout()
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format=out.suffix.lstrip(".") or "png")
    plt.close(fig)
    write_atomic(out, buf.getvalue())


def cmd_trace_compare(args: argparse.Namespace) -> int:
    """Print (and plot) how two runs differ."""
    from pushpull.outputs.files import check_new_files

    out = Path(args.output)
    if out.suffix.lower() not in (".png", ".svg", ".pdf"):
        raise SpecError([Problem(str(out), 0, 0, "the figure must end in .png, .svg or .pdf")])
    check_new_files([out], args.force, "--output")
    sim, run = load_run(args.sim), load_run(args.run)
    c = compare(sim, run)
    if args.json:
        print(json.dumps({k: v for k, v in c.items() if k != "error"}))
    else:
        print(format_comparison(c))
    plot_comparison(c, sim, run, out)
    if not args.json:
        print(f"wrote {out}")
    return 0


def add_parser(tsub) -> None:
    """Add `trace compare` to the `trace` subparsers."""
    p = tsub.add_parser(
        "compare",
        help="how two runs differ: a simulated run against a Robotarium run's data file, or any two",
    )
    where = (
        "a run folder written by 'mission run --out DIR', its trace.csv, or the "
        f"{RUN_FILE} an exported Robotarium script wrote"
    )
    p.add_argument("sim", help=where)
    p.add_argument("run", help=where)
    p.add_argument(
        "-o",
        "--output",
        default="compare.png",
        help="the figure (.png, .svg, .pdf; default compare.png)",
    )
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")
    add_force(p, "the figure")
    p.set_defaults(func=cmd_trace_compare)
