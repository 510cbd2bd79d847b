"""A hostile corpus: inputs a careless or malicious user might give, each run through the CLI.

Every case builds its files in a folder of its own (a copy of the project's shipped files is
made once), runs `pushpull` in this process with stdout and stderr captured, and is handled
well when: the exit status is the one expected (2 for a refusal), there is no traceback,
stderr is short (every line at most `LINE_CAP` characters, `ERR_CAP` in all), no secret of a
foreign file appears in the output, the expected words appear, and it ends within `TIME_CAP`
seconds. Run it as a script for the figure:

    python tests/hostile.py            # cases tried, handled well, and each failure
"""

from __future__ import annotations

import contextlib
import io
import os
import random
import shutil
import signal
import socket
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINE_CAP = 1500
ERR_CAP = 64_000
TIME_CAP = 30.0
SECRET = "s3cr3t-T0KEN"


@dataclass
class Case:
    """One hostile input: how to make its files, the command, and what a good answer is."""

    name: str
    klass: str
    make: Callable[[Path], list[str]]  # given its folder, writes files and returns the argv
    code: int | tuple[int, ...] = 2
    needle: str = ""


@dataclass
class Result:
    case: Case
    code: int | None
    out: str
    err: str
    seconds: float
    problems: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems


class _Timeout(BaseException):
    pass


def run_cli(argv: list[str], limit: float = TIME_CAP) -> tuple[int | None, str, str, float]:
    """Run `pushpull argv` in this process: (exit status, stdout, stderr, seconds).

    An exception that escapes is written to stderr as a traceback (and the status is None);
    a run past `limit` seconds is stopped by an alarm and reported the same way.
    """
    from pushpull.cli.main import main

    out, err = io.StringIO(), io.StringIO()

    def alarm(signum, frame):
        raise _Timeout

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, limit)
    t0 = time.perf_counter()
    code: int | None
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 2
            except _Timeout:
                code = None
                print(f"TIMEOUT after {limit} s", file=err)
            except BaseException:
                code = None
                traceback.print_exc(file=err)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    return code, out.getvalue(), err.getvalue(), time.perf_counter() - t0


def judge(case: Case, code, out: str, err: str, seconds: float) -> Result:
    res = Result(case, code, out, err, seconds)
    want = case.code if isinstance(case.code, tuple) else (case.code,)
    if code not in want:
        res.problems.append(f"exit {code}, expected {' or '.join(map(str, want))}")
    for bad in ("Traceback", "Exception ignored", "TIMEOUT"):
        if bad in err or bad in out:
            res.problems.append(f"'{bad}' in the output")
    if len(err) > ERR_CAP:
        res.problems.append(f"stderr is {len(err):,} characters")
    longest = max((len(line) for line in err.splitlines()), default=0)
    if longest > LINE_CAP:
        res.problems.append(f"a line of {longest:,} characters")
    if SECRET in out or SECRET in err:
        res.problems.append("a foreign file's secret was quoted")
    if case.needle and case.needle not in err + out:
        res.problems.append(f"'{case.needle}' not in the output")
    if seconds > TIME_CAP:
        res.problems.append(f"took {seconds:.1f} s")
    return res


# --- building blocks -----------------------------------------------------------------------------
def project(folder: Path) -> Path:
    """A copy of the shipped missions, assemblages, scenarios and experiments in `folder`."""
    for d in ("missions", "assemblages", "scenarios", "experiments"):
        shutil.copytree(ROOT / d, folder / d, dirs_exist_ok=True)
    return folder


def edit(path: Path, old: str, new: str) -> Path:
    text = path.read_text()
    if old not in text:
        raise AssertionError(f"{old!r} not in {path}")
    path.write_text(text.replace(old, new, 1))
    return path


def write(path: Path, data: str | bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data)
    return path


def special(path: Path, kind: str) -> Path:
    """Make `path` a FIFO, a loop, a dangling link, a folder, a socket or a link to a device."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "loop":
        path.symlink_to(path.name)
    elif kind == "dangling":
        path.symlink_to("nowhere-at-all.yaml")
    elif kind == "folder":
        path.mkdir()
    elif kind == "socket":
        s = socket.socket(socket.AF_UNIX)
        s.bind(str(path))
        _SOCKETS.append(s)
    elif kind in ("zero", "null", "urandom"):
        path.symlink_to(f"/dev/{kind}")
    else:
        raise ValueError(kind)
    return path


_SOCKETS: list[socket.socket] = []
SAYS = {
    "fifo": "named pipe (FIFO)",
    "loop": "symbolic link that loops",
    "dangling": "no such file",
    "folder": "is a folder",
    "socket": "is a socket",
    "zero": "character device",
    "null": "character device",
    "urandom": "character device",
}
SPECIALS = ("fifo", "loop", "dangling", "folder", "socket", "zero", "null", "urandom")

SCENARIO = "scenarios/default.yaml"
MARK = "missions/mark.yaml"


def _scen(d: Path, old: str, new: str) -> list[str]:
    project(d)
    edit(d / SCENARIO, old, new)
    return ["scenario", "validate", str(d / SCENARIO)]


def _deep_block(depth: int) -> str:
    return "role: mark\nx:\n" + "".join("  " * i + "- k:\n" for i in range(1, depth))


def _secret_mapping() -> str:
    return f"root:{SECRET}:19000:0:99999:7:::\nadmin: {SECRET}\npassword: {SECRET}\n"


# --- the corpus ----------------------------------------------------------------------------------
def cases() -> list[Case]:
    out: list[Case] = []
    add = out.append

    # Special files, at every place a file is named or listed.
    for kind in SPECIALS:
        needle = SAYS[kind]
        add(
            Case(
                f"mission file is {kind}",
                "special",
                lambda d, k=kind: ["mission", "validate", str(special(d / "m.yaml", k))],
                needle=needle,
            )
        )
        add(
            Case(
                f"scenario file is {kind}",
                "special",
                lambda d, k=kind: ["scenario", "validate", str(special(d / "s.yaml", k))],
            )
        )
        add(
            Case(
                f"experiment file is {kind}",
                "special",
                lambda d, k=kind: ["experiment", "validate", str(special(d / "e.yaml", k))],
            )
        )
        add(
            Case(
                f"{kind} in an assemblages folder",
                "special",
                lambda d, k=kind: (
                    project(d),
                    special(d / "assemblages/x.yaml", k),
                    ["scenario", "validate", str(d / SCENARIO)],
                )[-1],
            )
        )
        add(
            Case(
                f"style file is {kind}",
                "special",
                lambda d, k=kind: (
                    project(d),
                    [
                        "mission",
                        "run",
                        str(d / MARK),
                        "--steps",
                        "3",
                        "--animate",
                        str(d / "a.gif"),
                        "--style",
                        str(special(d / "st.yaml", k)),
                    ],
                )[-1],
            )
        )
        add(
            Case(
                f"scenario's mission is {kind}",
                "special",
                lambda d, k=kind: (
                    project(d),
                    special(d / "missions/odd.yaml", k),
                    edit(d / SCENARIO, "../missions/mark.yaml", "../missions/odd.yaml"),
                    ["scenario", "validate", str(d / SCENARIO)],
                )[-1],
            )
        )
        add(
            Case(
                f"trace.csv is {kind}",
                "special",
                lambda d, k=kind: (
                    write(d / "run/summary.json", "{}"),
                    special(d / "run/trace.csv", k),
                    ["trace", "plot", str(d / "run/trace.csv"), "-o", str(d / "f.png")],
                )[-1],
            )
        )
    for kind in ("fifo", "loop", "zero", "folder"):
        add(
            Case(
                f"sub-mission is {kind}",
                "special",
                lambda d, k=kind: (
                    project(d),
                    special(d / "missions/sub.yaml", k),
                    edit(
                        d / "missions/pusher.yaml",
                        "  Pause:\n    assemblage: Hold",
                        "  Pause:\n    mission: sub.yaml",
                    ),
                    ["mission", "validate", str(d / "missions/pusher.yaml")],
                )[-1],
                needle=SAYS[kind],
            )
        )
    add(
        Case(
            "sub-mission is a secret",
            "disclosure",
            lambda d: (
                project(d),
                write(d / "missions/sub.yaml", _secret_mapping()),
                edit(
                    d / "missions/pusher.yaml",
                    "  Pause:\n    assemblage: Hold",
                    "  Pause:\n    mission: sub.yaml",
                ),
                ["mission", "validate", str(d / "missions/pusher.yaml")],
            )[-1],
            needle="not a mission file",
        )
    )
    add(
        Case(
            "mission is /dev/zero",
            "special",
            lambda d: ["mission", "validate", "/dev/zero"],
            needle="character device",
        )
    )
    add(Case("scenario is /dev/stdin", "special", lambda d: ["scenario", "validate", "/dev/stdin"]))
    add(
        Case(
            "mission is /proc/self/environ",
            "special",
            lambda d: ["mission", "validate", "/proc/self/environ"],
        )
    )

    # Size and depth limits.
    for depth in (100, 300, 500, 5000):
        add(
            Case(
                f"block nesting {depth}",
                "limits",
                lambda d, n=depth: [
                    "mission",
                    "validate",
                    str(write(d / "m.yaml", _deep_block(n))),
                ],
            )
        )
        add(
            Case(
                f"flow nesting {depth}",
                "limits",
                lambda d, n=depth: [
                    "scenario",
                    "validate",
                    str(write(d / "s.yaml", "name: x\narena: " + "[" * n + "]" * n + "\n")),
                ],
            )
        )
        add(
            Case(
                f"trigger nesting {depth}",
                "limits",
                lambda d, n=depth: (
                    project(d),
                    edit(
                        d / "missions/pusher.yaml",
                        "when: {after: {steps: 50}}",
                        "when: " + "{not: " * n + "{after: {steps: 50}}" + "}" * n,
                    ),
                    ["mission", "validate", str(d / "missions/pusher.yaml")],
                )[-1],
            )
        )
    add(
        Case(
            "1 MB key",
            "limits",
            lambda d: [
                "mission",
                "validate",
                str(write(d / "m.yaml", "role: mark\n" + "k" * 1_000_000 + ": 1\n")),
            ],
            needle="a key of 1,000,000 characters",
        )
    )
    add(
        Case(
            "300-character key",
            "limits",
            lambda d: [
                "mission",
                "validate",
                str(write(d / "m.yaml", "role: mark\n" + "k" * 300 + ": 1\n")),
            ],
            needle="keys are names",
        )
    )
    add(
        Case(
            "1 MB quoted key",
            "limits",
            lambda d: [
                "mission",
                "validate",
                str(write(d / "m.yaml", "role: mark\n'" + "k" * 1_000_000 + "': 1\n")),
            ],
        )
    )
    add(
        Case(
            "1 MB value",
            "limits",
            lambda d: [
                "mission",
                "validate",
                str(write(d / "m.yaml", "role: mark\ndescription: " + "v" * 1_000_000 + "\n")),
            ],
            needle="values are at most",
        )
    )
    for where, old in (("behavior", "behavior: Wander"), ("assemblage", "assemblage: FollowShill")):
        add(
            Case(
                f"50 kB unknown {where} name",
                "limits",
                lambda d, o=old, w=where: (
                    project(d),
                    edit(
                        d
                        / (
                            "assemblages/go_to_goal.yaml"
                            if w == "behavior"
                            else "assemblages/follow_shill.yaml"
                        ),
                        o,
                        o.split(":")[0] + ": " + "N" * 50_000,
                    ),
                    ["scenario", "validate", str(d / SCENARIO)],
                )[-1],
            )
        )
    add(
        Case(
            "50 kB unknown role",
            "limits",
            lambda d: _scen(d, "  shill:\n", "  " + "R" * 50_000 + ":\n"),
        )
    )
    add(
        Case(
            "50 kB unknown region",
            "limits",
            lambda d: _scen(
                d, "uniform_in: start}\n  pusher", "uniform_in: " + "G" * 50_000 + "}\n  pusher"
            ),
        )
    )
    add(
        Case(
            "50 kB unknown state",
            "limits",
            lambda d: (
                project(d),
                edit(d / "missions/pusher.yaml", "initial: Pause", "initial: " + "S" * 50_000),
                ["mission", "validate", str(d / "missions/pusher.yaml")],
            )[-1],
        )
    )
    for field_, old in (("seed", "seed: 1"), ("steps", "steps: 2000"), ("count", "count: 4")):
        add(
            Case(
                f"5000-digit {field_}",
                "limits",
                lambda d, o=old: _scen(d, o, o.split(":")[0] + ": " + "9" * 5000),
                needle="integer too large",
            )
        )
        add(
            Case(
                f"20-digit {field_}",
                "limits",
                lambda d, o=old: _scen(d, o, o.split(":")[0] + ": " + "9" * 20),
            )
        )
        add(
            Case(
                f"huge hex {field_}",
                "limits",
                lambda d, o=old: _scen(d, o, o.split(":")[0] + ": 0x" + "f" * 3000),
            )
        )
    add(
        Case(
            "5000-digit float",
            "limits",
            lambda d: _scen(d, "width: 240.0", "width: " + "9" * 5000 + ".0"),
        )
    )
    add(
        Case(
            "5000-digit trials",
            "limits",
            lambda d: [
                "experiment",
                "validate",
                str(
                    write(
                        d / "e.yaml",
                        "experiment: e\nscenario: s.yaml\ntrials: " + "9" * 5000 + "\n",
                    )
                ),
            ],
        )
    )
    add(
        Case(
            "5 MB file",
            "limits",
            lambda d: [
                "mission",
                "validate",
                str(write(d / "m.yaml", "# " + "x" * 5_000_000 + "\nrole: mark\n")),
            ],
            needle="at most 4.2 MB",
        )
    )
    add(
        Case(
            "20,000 unknown fields",
            "limits",
            lambda d: [
                "mission",
                "validate",
                str(
                    write(
                        d / "m.yaml",
                        "role: mark\ninitial: a\n" + "".join(f"f{i}: {i}\n" for i in range(20_000)),
                    )
                ),
            ],
            needle="more problems not shown",
        )
    )
    add(
        Case(
            "billion laughs",
            "limits",
            lambda d: [
                "mission",
                "validate",
                str(
                    write(
                        d / "m.yaml",
                        "role: mark\na: &a [x, x, x, x, x, x, x, x, x]\n"
                        + "".join(
                            f"{chr(98 + i)}: &{chr(98 + i)} ["
                            + ", ".join([f"*{chr(97 + i)}"] * 9)
                            + "]\n"
                            for i in range(9)
                        ),
                    )
                ),
            ],
        )
    )
    add(
        Case(
            "recursive alias",
            "limits",
            lambda d: ["mission", "validate", str(write(d / "m.yaml", "role: mark\na: &a [*a]\n"))],
        )
    )
    add(
        Case(
            "10,000 documents",
            "limits",
            lambda d: [
                "mission",
                "validate",
                str(write(d / "m.yaml", "---\nrole: mark\n" * 10_000)),
            ],
        )
    )
    add(
        Case(
            "one line of 3 MB",
            "limits",
            lambda d: [
                "mission",
                "validate",
                str(write(d / "m.yaml", "role: [" + "1, " * 1_000_000 + "1]\n")),
            ],
        )
    )
    add(
        Case(
            "deep JSON summary",
            "limits",
            lambda d: (
                write(d / "run/summary.json", "[" * 200_000 + "]" * 200_000),
                write(d / "run/trace.csv", "step,agent,role,x,y,state\n"),
                ["trace", "plot", str(d / "run"), "-o", str(d / "f.png")],
            )[-1],
            needle="nests too deeply",
        )
    )
    add(
        Case(
            "5000-digit JSON number",
            "limits",
            lambda d: (
                write(d / "run/summary.json", '{"world": ' + "9" * 5000 + "}"),
                write(d / "run/trace.csv", "step,agent,role,x,y,state\n"),
                ["trace", "plot", str(d / "run"), "-o", str(d / "f.png")],
            )[-1],
        )
    )
    add(
        Case(
            "1 MB argument", "limits", lambda d: ["mission", "run", MARK, "--seed", "x" * 1_000_000]
        )
    )
    add(
        Case(
            "5000-digit --seed", "limits", lambda d: ["mission", "run", MARK, "--seed", "9" * 5000]
        )
    )

    # Values that validate but would break the run.
    values = [
        ("gain 1e308", "assemblages/go_to_goal.yaml", "gain: ", "gain: 1e308 #"),
        ("gain -1e308", "assemblages/go_to_goal.yaml", "gain: ", "gain: -1e308 #"),
        ("gain .nan", "assemblages/go_to_goal.yaml", "gain: ", "gain: .nan #"),
        ("gain .inf", "assemblages/go_to_goal.yaml", "gain: ", "gain: .inf #"),
        ("NaN start point", SCENARIO, "[[10.0, 40.0]]", "[[.nan, 40.0]]"),
        ("inf start point", SCENARIO, "[[10.0, 40.0]]", "[[.inf, 40.0]]"),
        ("start point outside", SCENARIO, "[[10.0, 40.0]]", "[[-500.0, 40.0]]"),
        (
            "start point in an obstacle",
            SCENARIO,
            "obstacles: []",
            "obstacles: [{center: [10, 40], radius: 3}]",
        ),
        ("arena 1e308", SCENARIO, "width: 240.0", "width: 1e308"),
        ("arena 1e7", SCENARIO, "width: 240.0", "width: 1e7"),
        ("arena 1e-9 high", SCENARIO, "height: 60.0", "height: 1e-9"),
        ("arena NaN", SCENARIO, "width: 240.0", "width: .nan"),
        (
            "arena origin inf",
            SCENARIO,
            "arena: {width: 240.0, height: 60.0}",
            "arena: {width: 240.0, height: 60.0, origin: [.inf, 0]}",
        ),
        (
            "obstacle covers the arena",
            SCENARIO,
            "obstacles: []",
            "obstacles: [{center: [120, 30], radius: 1000}]",
        ),
        (
            "obstacle over the start",
            SCENARIO,
            "obstacles: []",
            "obstacles: [{center: [20, 40], radius: 12}]",
        ),
        (
            "obstacle over the goal",
            SCENARIO,
            "obstacles: []",
            "obstacles: [{center: [220, 40], radius: 12}]",
        ),
        (
            "obstacles wall off the goal",
            SCENARIO,
            "obstacles: []",
            "obstacles: [{center: [120, 0], radius: 25}, {center: [120, 50], radius: 28}]",
        ),
        (
            "obstacle radius NaN",
            SCENARIO,
            "obstacles: []",
            "obstacles: [{center: [120, 30], radius: .nan}]",
        ),
        (
            "obstacle centre 1e308",
            SCENARIO,
            "obstacles: []",
            "obstacles: [{center: [1e308, 30], radius: 3}]",
        ),
        ("goal outside the arena", SCENARIO, "[220.0, 40.0]", "[2200.0, 40.0]"),
        ("start outside the arena", SCENARIO, "[20.0, 40.0], radius", "[20.0, -400.0], radius"),
        ("region radius 1e308", SCENARIO, "radius: 10.0}\n  goal", "radius: 1e308}\n  goal"),
        (
            "NaN attribute",
            SCENARIO,
            "threshold: {blocks: [1, 2]}",
            "threshold: {blocks: [1, .nan]}",
        ),
        ("inf attribute", SCENARIO, "threshold: {blocks: [1, 2]}", "threshold: .inf"),
        ("speed 1e308", SCENARIO, "speed: 0.221", "speed: 1e308"),
        ("max_speed 1e308", SCENARIO, "max_speed: 0.265", "max_speed: 1e308"),
        ("max_speed across the arena", SCENARIO, "max_speed: 0.265", "max_speed: 900.0"),
        (
            "jitter 1e308",
            SCENARIO,
            "placement: {at: [[10.0, 40.0]]}",
            "placement: {at: [[10.0, 40.0]], jitter: 1e308}",
        ),
        ("negative count", SCENARIO, "count: 4", "count: -4"),
        ("steps 0", SCENARIO, "steps: 2000", "steps: 0"),
        ("trigger steps 1e18", "missions/pusher.yaml", "steps: 50", "steps: 1000000000000000000"),
        ("behaviour sphere NaN", "assemblages/follow_shill.yaml", "sphere:", "sphere: .nan #"),
    ]
    for name, file, old, new in values:

        def make(d, f=file, o=old, n=new):
            project(d)
            edit(d / f, o, n)
            return ["scenario", "validate", str(d / SCENARIO)]

        add(Case(name, "values", make))
    add(
        Case(
            "run with an obstacle through the wall",
            "values",
            lambda d: (
                project(d),
                edit(d / SCENARIO, "obstacles: []", "obstacles: [{center: [120, 10], radius: 15}]"),
                ["mission", "run", str(d / MARK), "--steps", "20", "--json"],
            )[-1],
            code=0,
        )
    )
    add(
        Case(
            "NaN in an experiment setting",
            "values",
            lambda d: (
                project(d),
                [
                    "experiment",
                    "validate",
                    str(
                        write(
                            d / "e.yaml",
                            "experiment: e\nscenario: scenarios/default.yaml\ntrials: 1\nset: {motion.speed: .nan}\n",
                        )
                    ),
                ],
            )[-1],
        )
    )
    add(
        Case(
            "1e308 gain in an experiment setting",
            "values",
            lambda d: (
                project(d),
                [
                    "experiment",
                    "validate",
                    str(
                        write(
                            d / "e.yaml",
                            "experiment: e\nscenario: scenarios/default.yaml\ntrials: 1\nset: {assemblages.FollowShill.behaviors.Wander.gain: 1e308}\n",
                        )
                    ),
                ],
            )[-1],
        )
    )

    # Resources.
    add(
        Case(
            "a million robots",
            "resources",
            lambda d: (
                project(d),
                edit(d / SCENARIO, "count: 4", "count: 1000000"),
                ["mission", "run", str(d / MARK)],
            )[-1],
            needle="needs about",
        )
    )
    add(
        Case(
            "ten million robots",
            "resources",
            lambda d: (
                project(d),
                edit(d / SCENARIO, "count: 4", "count: 10000000"),
                ["mission", "run", str(d / MARK), "--out", str(d / "o")],
            )[-1],
            needle="needs about",
        )
    )
    add(
        Case(
            "a billion trials",
            "resources",
            lambda d: (
                project(d),
                [
                    "experiment",
                    "run",
                    str(
                        write(
                            d / "e.yaml",
                            "experiment: e\nscenario: scenarios/default.yaml\ntrials: 1000000000\nsteps: 5\n",
                        )
                    ),
                    "--out",
                    str(d / "o"),
                    "-q",
                    "--workers",
                    "1",
                ],
            )[-1],
            needle="needs about",
        )
    )
    add(
        Case(
            "--trials 10^9",
            "resources",
            lambda d: (
                project(d),
                [
                    "experiment",
                    "run",
                    str(d / "experiments/sweep_wander.yaml"),
                    "--trials",
                    "1000000000",
                    "--out",
                    str(d / "o"),
                    "-q",
                    "--workers",
                    "1",
                ],
            )[-1],
            needle="needs about",
        )
    )
    add(
        Case(
            "10^12 recorded steps",
            "resources",
            lambda d: (
                project(d),
                [
                    "mission",
                    "run",
                    str(d / MARK),
                    "--steps",
                    "1000000000000",
                    "--out",
                    str(d / "o"),
                ],
            )[-1],
            needle="needs about",
        )
    )
    add(
        Case(
            "a million robots in an experiment",
            "resources",
            lambda d: (
                project(d),
                [
                    "experiment",
                    "run",
                    str(
                        write(
                            d / "e.yaml",
                            "experiment: e\nscenario: scenarios/default.yaml\ntrials: 2\nset: {team.mark.count: 1000000}\n",
                        )
                    ),
                    "--out",
                    str(d / "o"),
                    "-q",
                    "--workers",
                    "1",
                ],
            )[-1],
            needle="needs about",
        )
    )

    # Disclosure: files of someone else's, named where ours are expected.
    def secret_file(d: Path, name: str = "secret") -> Path:
        return write(d / name, _secret_mapping())

    add(
        Case(
            "mission: a secret file",
            "disclosure",
            lambda d: (
                project(d),
                edit(d / SCENARIO, "../missions/mark.yaml", str(secret_file(d))),
                ["scenario", "validate", str(d / SCENARIO)],
            )[-1],
            needle="not a mission file",
        )
    )
    add(
        Case(
            "mission validate a secret",
            "disclosure",
            lambda d: ["mission", "validate", str(secret_file(d))],
        )
    )
    add(
        Case(
            "scenario validate a secret",
            "disclosure",
            lambda d: ["scenario", "validate", str(secret_file(d))],
        )
    )
    add(
        Case(
            "experiment validate a secret",
            "disclosure",
            lambda d: ["experiment", "validate", str(secret_file(d))],
        )
    )
    add(
        Case(
            "experiment's scenario is a secret",
            "disclosure",
            lambda d: [
                "experiment",
                "validate",
                str(write(d / "e.yaml", f"experiment: e\nscenario: {secret_file(d)}\ntrials: 1\n")),
            ],
        )
    )
    add(
        Case(
            "style is a secret",
            "disclosure",
            lambda d: (
                project(d),
                [
                    "mission",
                    "run",
                    str(d / MARK),
                    "--steps",
                    "3",
                    "--animate",
                    str(d / "a.gif"),
                    "--style",
                    str(secret_file(d)),
                ],
            )[-1],
        )
    )
    add(
        Case(
            "assemblages folder of secrets",
            "disclosure",
            lambda d: (
                project(d),
                secret_file(d, "assemblages/zz.yaml"),
                ["scenario", "validate", str(d / SCENARIO)],
            )[-1],
        )
    )
    add(
        Case(
            "trace.csv is a secret",
            "disclosure",
            lambda d: (
                project(d),
                run_folder(d),
                write(d / "run/trace.csv", f"{SECRET},1,2\n"),
                ["trace", "plot", str(d / "run"), "-o", str(d / "f.png")],
            )[-1],
        )
    )
    add(
        Case(
            "summary.json is a secret",
            "disclosure",
            lambda d: (
                write(d / "run/summary.json", f'{{"{SECRET}": "{SECRET}"}}'),
                write(d / "run/trace.csv", "step,agent,role,x,y,state\n"),
                ["trace", "plot", str(d / "run"), "-o", str(d / "f.png")],
            )[-1],
        )
    )
    add(
        Case(
            "a secret in a YAML alias name",
            "disclosure",
            lambda d: ["mission", "validate", str(write(d / "m.yaml", f"role: *{SECRET}\n"))],
        )
    )
    add(
        Case(
            "a secret behind a bad character",
            "disclosure",
            lambda d: ["mission", "validate", str(write(d / "m.yaml", f"{SECRET}: @{SECRET}\n"))],
        )
    )
    add(
        Case(
            "a secret list",
            "disclosure",
            lambda d: [
                "mission",
                "validate",
                str(write(d / "m.yaml", f"- {SECRET}\n- {SECRET}\n")),
            ],
        )
    )
    add(
        Case(
            "a secret text",
            "disclosure",
            lambda d: ["scenario", "validate", str(write(d / "s.yaml", f"{SECRET} {SECRET}\n"))],
        )
    )
    add(
        Case(
            "a secret JSON mapping",
            "disclosure",
            lambda d: [
                "mission",
                "validate",
                str(write(d / "m.json", f'{{"user": "{SECRET}", "token": "{SECRET}"}}')),
            ],
        )
    )
    add(
        Case(
            "a secret run.json",
            "disclosure",
            lambda d: (
                write(d / "o/run.json", f'{{"{SECRET}": 1}}'),
                write(d / "o/trials.csv", "x\n"),
                ["experiment", "report", str(d / "o"), "-o", str(d / "r")],
            )[-1],
        )
    )
    add(
        Case(
            "a recording that is a secret",
            "disclosure",
            lambda d: [
                "trace",
                "plot",
                str(write(d / "r.mcap", _secret_mapping())),
                "-o",
                str(d / "f.png"),
            ],
        )
    )
    add(
        Case(
            "a recording that is a FIFO",
            "special",
            lambda d: ["trace", "plot", str(special(d / "r.mcap", "fifo")), "-o", str(d / "f.png")],
            needle="named pipe",
        )
    )
    add(
        Case(
            "binary file",
            "disclosure",
            lambda d: [
                "mission",
                "validate",
                str(write(d / "m.yaml", b"\x89PNG\r\n\x1a\n" + SECRET.encode() + b"\x00\xff")),
            ],
        )
    )

    # The experiment store.
    def damaged(
        how: Callable[[list[str]], list[str]], command: str = "report"
    ) -> Callable[[Path], list[str]]:
        def make(d: Path) -> list[str]:
            f = experiment_done(d)
            csv = d / "o/trials.csv"
            lines = csv.read_text().splitlines()
            csv.write_text("\n".join(how(lines)) + "\n")
            if command == "report":
                return ["experiment", "report", str(d / "o"), "-o", str(d / "r")]
            return ["experiment", "run", str(f), "--out", str(d / "o"), "-q", "--workers", "1"]

        return make

    damages = {
        "duplicate row": lambda ls: [*ls, ls[1]],
        "torn mid-file line": lambda ls: [ls[0], ls[1][:7], *ls[2:]],
        "unknown condition": lambda ls: [*ls, "7" + ls[1][1:]],
        "wrong seed": lambda ls: [ls[0], _field(ls[1], "seed", "1"), *ls[2:]],
        "unknown trial": lambda ls: [*ls, _field(ls[1], "trial", "99")],
        "garbage row": lambda ls: [*ls, "\x00\x01garbage"],
        "1 MB field": lambda ls: [*ls, "0," + "z" * 1_000_000],
        "negative steps": lambda ls: [ls[0], _field(ls[1], "steps_run", "-5"), *ls[2:]],
        "proportion 7": lambda ls: [ls[0], _field(ls[1], "proportion_in_goal", "7"), *ls[2:]],
        "a quote left open": lambda ls: [*ls[:2], '0,4,"open', *ls[2:]],
    }
    for name, how in damages.items():
        add(Case(f"report: {name}", "store", damaged(how), needle="not rows of this run"))
        add(Case(f"resume: {name}", "store", damaged(how, "run"), code=0, needle="repaired"))
    add(
        Case(
            "report: run.json not JSON",
            "store",
            lambda d: (
                experiment_done(d),
                write(d / "o/run.json", "{nope"),
                ["experiment", "report", str(d / "o"), "-o", str(d / "r")],
            )[-1],
        )
    )
    add(
        Case(
            "report: run.json a list",
            "store",
            lambda d: (
                experiment_done(d),
                write(d / "o/run.json", "[1, 2]"),
                ["experiment", "report", str(d / "o"), "-o", str(d / "r")],
            )[-1],
        )
    )
    add(
        Case(
            "report: run.json wrong types",
            "store",
            lambda d: (
                experiment_done(d),
                write(
                    d / "o/run.json", '{"format": 1, "trials": "x", "columns": 3, "conditions": {}}'
                ),
                ["experiment", "report", str(d / "o"), "-o", str(d / "r")],
            )[-1],
        )
    )
    add(
        Case(
            "report: trials.csv missing",
            "store",
            lambda d: (
                experiment_done(d),
                (d / "o/trials.csv").unlink(),
                ["experiment", "report", str(d / "o"), "-o", str(d / "r")],
            )[-1],
        )
    )
    add(
        Case(
            "report: header changed",
            "store",
            lambda d: (
                experiment_done(d),
                edit(d / "o/trials.csv", "condition,", "cond,"),
                ["experiment", "report", str(d / "o"), "-o", str(d / "r")],
            )[-1],
        )
    )
    add(
        Case(
            "report: a FIFO trials.csv",
            "store",
            lambda d: (
                experiment_done(d),
                (d / "o/trials.csv").unlink(),
                special(d / "o/trials.csv", "fifo"),
                ["experiment", "report", str(d / "o"), "-o", str(d / "r")],
            )[-1],
        )
    )
    add(
        Case(
            "report: an empty folder",
            "store",
            lambda d: (
                (d / "o").mkdir(),
                ["experiment", "report", str(d / "o"), "-o", str(d / "r")],
            )[-1],
        )
    )
    add(
        Case(
            "report: a file",
            "store",
            lambda d: (
                write(d / "o", "x"),
                ["experiment", "report", str(d / "o"), "-o", str(d / "r")],
            )[-1],
        )
    )
    add(Case("run into a locked folder", "store", locked, needle="another run is writing"))
    add(
        Case(
            "run into a folder of other files",
            "store",
            lambda d: (
                experiment_done(d),
                write(d / "o2/notes.txt", "mine"),
                ["experiment", "run", str(d / "e.yaml"), "--out", str(d / "o2"), "-q"],
            )[-1],
            needle="not empty",
        )
    )
    add(
        Case(
            "a 1 MB label",
            "store",
            lambda d: (
                project(d),
                [
                    "experiment",
                    "run",
                    str(
                        write(
                            d / "e.yaml",
                            "experiment: e\nscenario: scenarios/default.yaml\ntrials: 1\nfactors:\n  - name: f\n    levels:\n      - {label: "
                            + "L" * 60_000
                            + "}\n",
                        )
                    ),
                    "--out",
                    str(d / "o"),
                    "-q",
                ],
            )[-1],
        )
    )
    add(
        Case(
            "a label with a newline",
            "store",
            lambda d: (
                project(d),
                [
                    "experiment",
                    "validate",
                    str(
                        write(
                            d / "e.yaml",
                            'experiment: e\nscenario: scenarios/default.yaml\ntrials: 1\nfactors:\n  - name: f\n    levels:\n      - {label: "a\\nb"}\n',
                        )
                    ),
                ],
            )[-1],
        )
    )
    add(
        Case(
            "mission run --out over a run",
            "store",
            lambda d: (
                project(d),
                run_folder(d),
                ["mission", "run", str(d / MARK), "--steps", "3", "--out", str(d / "run")],
            )[-1],
            needle="--force",
        )
    )
    add(
        Case(
            "mission run --out a file",
            "store",
            lambda d: (
                project(d),
                write(d / "f", "x"),
                ["mission", "run", str(d / MARK), "--steps", "3", "--out", str(d / "f")],
            )[-1],
        )
    )

    # Messages.
    add(
        Case(
            "--animate without a suffix",
            "messages",
            lambda d: (
                project(d),
                ["mission", "run", str(d / MARK), "--steps", "3", "--animate", str(d / "movie")],
            )[-1],
            needle="name a file ending in",
        )
    )
    add(
        Case(
            "--animate a folder",
            "messages",
            lambda d: (
                project(d),
                (d / "dir").mkdir(),
                ["mission", "run", str(d / MARK), "--steps", "3", "--animate", str(d / "dir")],
            )[-1],
            needle="name a file ending in",
        )
    )
    add(
        Case(
            "--animate .",
            "messages",
            lambda d: (
                project(d),
                ["mission", "run", str(d / MARK), "--steps", "3", "--animate", "."],
            )[-1],
            needle="name a file ending in",
        )
    )
    add(
        Case(
            "--animate x.txt",
            "messages",
            lambda d: (
                project(d),
                ["mission", "run", str(d / MARK), "--steps", "3", "--animate", str(d / "x.txt")],
            )[-1],
        )
    )
    add(
        Case(
            "trace plot -o a folder",
            "messages",
            lambda d: (project(d), run_folder(d), ["trace", "plot", str(d / "run"), "-o", str(d)])[
                -1
            ],
        )
    )
    add(
        Case(
            "--fps 1000",
            "messages",
            lambda d: (
                project(d),
                [
                    "mission",
                    "run",
                    str(d / MARK),
                    "--steps",
                    "3",
                    "--animate",
                    str(d / "a.gif"),
                    "--fps",
                    "1000",
                ],
            )[-1],
        )
    )
    add(Case("--steps 0", "messages", lambda d: ["mission", "run", MARK, "--steps", "0"]))
    add(
        Case(
            "--workers 0",
            "messages",
            lambda d: [
                "experiment",
                "run",
                "experiments/paper.yaml",
                "--out",
                str(d / "o"),
                "--workers",
                "0",
            ],
        )
    )
    add(Case("no such mission", "messages", lambda d: ["mission", "run", str(d / "nope.yaml")]))
    add(
        Case("a name with a NUL", "messages", lambda d: ["mission", "validate", "bad\x00name.yaml"])
    )
    add(
        Case(
            "a 5000-character file name",
            "messages",
            lambda d: ["mission", "validate", "x" * 5000 + ".yaml"],
        )
    )

    # Byte-level mutations of the shipped files, from a fixed seed.
    rng = random.Random(13)
    shipped = [
        MARK,
        "missions/pusher.yaml",
        "missions/shill.yaml",
        SCENARIO,
        "assemblages/follow_shill.yaml",
        "experiments/sweep_wander.yaml",
    ]
    for i in range(36):
        file = shipped[i % len(shipped)]
        seed = rng.randrange(2**32)
        add(
            Case(
                f"mutated {file} #{i}",
                "mutations",
                lambda d, f=file, s=seed: mutated(d, f, s),
                code=(0, 2),
            )
        )
    return out


def _field(line: str, column: str, value: str) -> str:
    columns = [
        "condition",
        "marks",
        "shills",
        "pushers",
        "obstacle",
        "trial",
        "seed",
        "proportion_in_goal",
        "steps_to_all_in_goal",
        "steps_run",
        "in_goal",
        "measured",
    ]
    fields = line.split(",")
    fields[columns.index(column)] = value
    return ",".join(fields)


def run_folder(d: Path) -> Path:
    """A run folder written by mission run --out (copied from one made once)."""
    src = _once(
        "run",
        lambda tmp: (
            run_cli(
                [
                    "mission",
                    "run",
                    str(project(tmp) / MARK),
                    "--steps",
                    "10",
                    "--out",
                    str(tmp / "run"),
                    "--quiet",
                ]
            )
            and tmp / "run"
        ),
    )
    shutil.copytree(src, d / "run")
    return d / "run"


EXPERIMENT = "experiment: e\nscenario: scenarios/default.yaml\ntrials: 2\nsteps: 10\nseed: 2\nfactors:\n  - name: marks\n    levels:\n      - {label: 4, set: {team.mark.count: 4}}\n      - {label: 5, set: {team.mark.count: 5}}\n"


def experiment_done(d: Path) -> Path:
    """A finished tiny experiment in d/o, its file d/e.yaml (run where it lies: the folder's
    run.json names the experiment file, so a copy elsewhere would be another run)."""
    project(d)
    f = write(d / "e.yaml", EXPERIMENT)
    code, _, err, _ = run_cli(
        ["experiment", "run", str(f), "--out", str(d / "o"), "-q", "--workers", "1"]
    )
    if code != 0:
        raise AssertionError(f"the tiny experiment failed: {err[-500:]}")
    return f


def locked(d: Path) -> list[str]:
    from pushpull.experiment.runner import make_plan
    from pushpull.experiment.spec import load_experiment
    from pushpull.experiment.store import TrialStore

    f = experiment_done(d)
    _HELD.append(TrialStore.open(d / "o", make_plan(load_experiment(f)).manifest))
    return ["experiment", "run", str(f), "--out", str(d / "o"), "-q", "--workers", "1"]


_HELD: list = []
_ONCE: dict[str, Path] = {}
_BASE = Path(tempfile.mkdtemp(prefix="pushpull-hostile-"))


def _once(key: str, make: Callable[[Path], Path]) -> Path:
    if key not in _ONCE:
        tmp = _BASE / f"once-{key}"
        tmp.mkdir()
        _ONCE[key] = make(tmp)
    return _ONCE[key]


def mutated(d: Path, file: str, seed: int) -> list[str]:
    """A shipped file with a few random byte-level edits: flips, cuts, insertions, repeats."""
    project(d)
    path = d / file
    data = bytearray(path.read_bytes())
    rng = random.Random(seed)
    for _ in range(rng.randint(1, 4)):
        op = rng.choice(("flip", "cut", "insert", "repeat", "truncate", "nul"))
        k = rng.randrange(len(data)) if data else 0
        if op == "flip" and data:
            data[k] ^= 1 << rng.randrange(8)
        elif op == "cut":
            del data[k : k + rng.randint(1, 40)]
        elif op == "insert":
            data[k:k] = rng.choice(
                [
                    b"\t",
                    b":",
                    b"- ",
                    b"{",
                    b"]",
                    b"&a ",
                    b"*a",
                    b"!!python/object ",
                    b"\xff",
                    b"1e308",
                    b".nan",
                    b"\n  ",
                ]
            )
        elif op == "repeat":
            data[k:k] = data[k : k + rng.randint(1, 80)] * rng.randint(2, 50)
        elif op == "truncate":
            del data[k:]
        elif op == "nul":
            data[k:k] = b"\x00"
    path.write_bytes(bytes(data))
    kind = file.split("/")[0]
    if kind == "experiments":
        return ["experiment", "validate", str(path)]
    if kind == "missions":
        return ["mission", "validate", str(path)]
    return ["scenario", "validate", str(d / SCENARIO)]


def run_all(selected: list[Case] | None = None) -> list[Result]:
    """Run every case in a folder of its own; the results in order."""
    results = []
    cwd = os.getcwd()
    os.chdir(ROOT)  # relative names (MARK, experiments/...) are the project's
    try:
        for case in selected or cases():
            d = Path(tempfile.mkdtemp(prefix="case-", dir=_BASE))
            try:
                argv = case.make(d)
            except Exception as exc:  # a broken case is the corpus's bug: report it as such
                results.append(Result(case, None, "", "", 0.0, [f"could not build: {exc!r}"]))
                continue
            results.append(judge(case, *run_cli(argv)))
            while _HELD:
                _HELD.pop().close()
    finally:
        os.chdir(cwd)
    return results


def summary(results: list[Result]) -> str:
    good = sum(r.ok for r in results)
    lines = [f"hostile corpus: {len(results)} cases tried, {good} handled well"]
    by: dict[str, list[int]] = {}
    for r in results:
        t = by.setdefault(r.case.klass, [0, 0])
        t[0] += 1
        t[1] += r.ok
    lines += [f"  {k:<12} {n:>4} tried, {g:>4} handled well" for k, (n, g) in by.items()]
    slow = sorted(results, key=lambda r: -r.seconds)[:8]
    lines.append("  slowest: " + ", ".join(f"{r.case.name} {r.seconds:.1f} s" for r in slow))
    for r in results:
        if not r.ok:
            tail = (r.err.strip().splitlines() or [""])[-1][:300]
            lines.append(f"  FAILED {r.case.klass}/{r.case.name}: {'; '.join(r.problems)} | {tail}")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    t0 = time.perf_counter()
    results = run_all()
    print(summary(results))
    print(f"  in {time.perf_counter() - t0:.1f} s")
    shutil.rmtree(_BASE, ignore_errors=True)
    sys.exit(0 if all(r.ok for r in results) else 1)
