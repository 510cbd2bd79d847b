"""The `pushpull` command.

What it prints for people is safe to print: every name and path from a user's files or
arguments is shown through `pushpull.escaping.printable` (control characters, bidirectional
controls and invisible characters escaped as `repr` would), and `--json` output is ASCII
(`json.dumps` escapes every other character). An argument holding a NUL byte, which no file
name can hold, is refused before any command runs.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from collections.abc import Callable
from pathlib import Path

from pushpull.cli.args import (
    Parser,
    add_force,
    number_list,
    print_problems,
    robot_list,
    whole_number,
)
from pushpull.errors import Problem, PushpullError, SpecError, UsageError
from pushpull.escaping import printable


def cmd_validate(args: argparse.Namespace) -> int:
    from pushpull.spec.models import load_mission, load_scenario

    if args.kind == "scenario" or getattr(args, "scenario", None):
        from pushpull.spec.compile import compile_team

    bad = 0
    seen: set = set()
    scenario = getattr(args, "scenario", None)
    for f in args.files:
        try:
            if args.kind == "mission" and scenario:
                from pushpull.targets.simulate import scenario_with_mission

                # Flown in the scenario: every region, role and attribute it names is checked.
                compile_team(scenario_with_mission(Path(f), Path(scenario)))
            elif args.kind == "mission":
                load_mission(f)
            else:
                compile_team(load_scenario(f))  # binding checks every name a scenario uses
        except SpecError as exc:
            print_problems(exc, seen)
            bad += 1
        else:
            if not args.quiet:
                print(f"{printable(f)}: ok")
    return 2 if bad else 0


def _format_summary(s: dict) -> str:
    """The summary for people; every name in it (from the user's files) shown `printable`."""
    p = printable
    lines = [
        f"scenario   {p(s['scenario'])} ({p(s['scenario_file'])})",
        f"mission    {p(s['mission'])} (role {p(s['role'])})",
        "team       " + ", ".join(f"{n} {p(r)}" for r, n in s["team"].items()),
        f"seed       {s['seed']}",
        f"steps run  {s['steps']} of {s['step_limit']}",
        f"{p(s['measure_role'])}s in {p(s['measure_region'])}: {s['marks_in_goal']} of {s['marks']}",
        "all in     "
        + (f"at step {s['all_in_goal_step']}" if s["all_in_goal_step"] is not None else "never"),
        "time in each state (agent-steps, share of the role's time):",
    ]
    for role, states in s["time_in_state"].items():
        total = sum(states.values()) or 1
        for state, v in states.items():
            lines.append(f"  {p(role):<8} {p(state):<16} {v:>7}  {100 * v / total:5.1f}%")
    return "\n".join(lines)


def cmd_run(args: argparse.Namespace) -> int:
    from pushpull.outputs.files import check_new_files
    from pushpull.outputs.runfolder import check_run_folder, write_run
    from pushpull.targets.simulate import scenario_with_mission, simulate, summarize

    scenario = scenario_with_mission(
        Path(args.mission), Path(args.scenario) if args.scenario else None
    )
    if args.show and args.target != "robotarium":
        raise UsageError("--show shows the Robotarium's figure: add --target robotarium")
    from pushpull.outputs.progress import Progress
    from pushpull.views.animate import check_options

    # Fail before the run, not after it, when the results cannot be written.
    style = check_options(args.animate, args.style, args.fps) if args.animate else None
    if args.record is not None:
        from pushpull.outputs.mcap import check_mcap_path

        check_mcap_path(args.record)
    check_new_files([args.animate] if args.animate else [], args.force, "--animate")
    check_new_files([args.record] if args.record else [], args.force, "--record")
    if args.out is not None:
        check_run_folder(Path(args.out), args.force)
        try:
            Path(args.out).mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UsageError(f"cannot create --out {args.out}: {exc.strerror}") from exc
    team = target = None
    if args.target == "robotarium":
        from pushpull.targets.robotarium.target import robotarium_target

        team, target = robotarium_target(scenario, seed=args.seed, show=args.show)
    record = args.out is not None or args.animate is not None or args.record is not None
    kept = (
        args.out is not None
        or Path(args.animate or "").suffix.lower() == ".html"
        or args.record is not None
        or args.foxglove
    )
    vectors = _vectors_to_record(args, scenario, kept)
    live = None
    if args.foxglove:
        from pushpull.outputs.live import start_live_view
        from pushpull.spec.compile import compile_team

        team = team or compile_team(scenario)
        live = start_live_view(team, vectors, args)
    limit = args.steps or scenario.spec.steps
    # With --json, stdout is the summary alone: what the run's code prints goes to stderr.
    printed = contextlib.redirect_stdout(sys.stderr) if args.json else contextlib.nullcontext()
    try:
        with (
            printed,
            Progress(limit, label="running", detail="1 trial", quiet=args.quiet) as progress,
        ):
            team, result = simulate(
                scenario,
                seed=args.seed,
                steps=args.steps,
                record=record,
                on_step=lambda t, active: progress.update(),
                team=team,
                target=target,
                vectors=vectors,
                stop=not args.no_stop,
                watch=None if live is None else live.watch,
            )
    finally:
        if live is not None:
            live.close()
    summary = summarize(
        team, result, mission=str(args.mission), role=_role_of(scenario, args.mission)
    )
    if target is not None:
        summary["robotarium"] = target.report()
    if args.out is not None:
        write_run(Path(args.out), summary, team, result)
    frames = None
    if args.animate is not None:
        from pushpull.outputs.trace import Trace

        frames = _animate(Trace.from_run(team, result), args.animate, args, style)
    if args.record is not None:
        from pushpull.outputs.mcap import write_mcap
        from pushpull.outputs.trace import Trace
        from pushpull.views.style import load_style

        write_mcap(Trace.from_run(team, result), args.record, style or load_style(args.style))
    if args.json:
        print(json.dumps(summary))
    else:
        print(_format_summary(summary))
        if target is not None:
            from pushpull.targets.robotarium.target import format_report

            print(format_report(summary["robotarium"]))
        if args.out is not None:
            extra = ", vectors.npz" if vectors else ""
            print(
                f"wrote      {printable(args.out)}/summary.json, trace.csv, trajectories.png{extra}"
            )
        if frames is not None:
            print(f"wrote      {printable(args.animate)} ({frames} frames)")
        if args.record is not None:
            assert result.trace_pos is not None  # the run was recorded (`record`)
            steps = result.trace_pos.shape[0]
            print(f"wrote      {printable(args.record)} ({steps} steps, for Foxglove)")
    return 0


def _vectors_to_record(args: argparse.Namespace, scenario, record: bool):
    """The robots whose vectors `mission run` records: None for none (UsageError for a bad choice).

    `record`: whether anything keeps them (the run folder, or a replay page).
    """
    from pushpull.outputs.vectors import DEFAULT_ROBOTS, check_robots

    n = sum(rs.count for rs in scenario.spec.team.values())
    if args.vectors is not None and not record:
        raise UsageError(
            "--vectors records into the run's files or its replay page: add "
            "--out DIR or --animate FILE.html (or --record FILE.mcap, or --foxglove)"
        )
    if not record:
        return None
    if args.vectors is None and n > DEFAULT_ROBOTS:
        if not args.quiet:
            print(
                f"pushpull: note: a team of {n} robots records no behaviour vectors unless "
                "asked: --vectors 0,3 (or all)",
                file=sys.stderr,
            )
        return None
    robots = list(range(n)) if args.vectors in (None, "all") else args.vectors
    try:
        check_robots(robots, n)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    return robots or None


def cmd_trace_plot(args: argparse.Namespace) -> int:
    from pushpull.outputs.files import check_new_files
    from pushpull.outputs.trace import Trace
    from pushpull.views.style import load_style
    from pushpull.views.traceplot import check_figure_path, write_plot

    check_figure_path(args.output)
    check_new_files([args.output], args.force, "--output")
    if args.steps is not None and args.vectors is None:
        raise UsageError("--steps chooses the steps of --vectors ROBOT")
    style = load_style(args.style)
    trace = Trace.load(args.trace)
    if args.vectors is not None:
        from pushpull.views.vectorplot import write_vector_plot

        write_vector_plot(trace, args.vectors, args.output, args.steps, style, where=args.trace)
    else:
        write_plot(trace, args.output, style)
    print(f"wrote {printable(args.output)}")
    return 0


def cmd_trace_animate(args: argparse.Namespace) -> int:
    from pushpull.outputs.files import check_new_files
    from pushpull.outputs.trace import Trace
    from pushpull.views.animate import check_options

    style = check_options(args.output, args.style, args.fps)
    check_new_files([args.output], args.force, "--output")
    frames = _animate(Trace.load(args.trace), args.output, args, style)
    print(f"wrote {printable(args.output)} ({frames} frames)")
    return 0


def _animate(trace, out: str, args: argparse.Namespace, style) -> int:
    """Write `trace` to `out` with the options of _watch_options; the number of frames."""
    from pushpull.views.animate import write_animation

    return write_animation(
        trace,
        out,
        every=args.every,
        trails=args.trails,
        style=style,
        fps=args.fps,
        quiet=args.quiet,
    )


def _watch_options(p: argparse.ArgumentParser) -> None:
    """The options shared by every command that animates a run (see docs/watching.md)."""
    p.add_argument(
        "--every", type=whole_number(1), default=1, help="one frame every N steps (default: 1)"
    )
    p.add_argument("--trails", action="store_true", help="draw each robot's path so far")
    p.add_argument(
        "--fps",
        type=whole_number(1),
        help="frames a second of a GIF (at most 50) or MP4 (at most 120); default 30",
    )
    p.add_argument("--style", help="YAML file of colours by role and state, and markers by role")
    p.add_argument("--quiet", action="store_true", help="no progress display on stderr")


def _role_of(scenario, mission_file: str) -> str:
    target = Path(mission_file).resolve()
    for role, m in scenario.missions.items():
        if Path(m.file).resolve() == target:
            return role
    return "?"


def cmd_schema(args: argparse.Namespace) -> int:
    from pushpull.spec.schema import json_schema

    print(json.dumps(json_schema(args.kind), indent=2))
    return 0


def cmd_diagram(args: argparse.Namespace) -> int:
    from pushpull.cli.diagram import run

    return run(args)


def _diagram_parser(sub, kind: str) -> None:
    from pushpull.cli.diagram import add_arguments

    what = "the mission's FSA" if kind == "mission" else "every role's FSA, side by side"
    p = sub.add_parser("diagram", help=f"draw {what}: .svg .pdf .png .dot .tex .mmd")
    add_arguments(p, kind)
    p.set_defaults(func=cmd_diagram, kind=kind)


def _validate_parser(sub, kind: str, help: str) -> None:
    val = sub.add_parser("validate", help=help)
    val.add_argument("files", nargs="+")
    val.add_argument("-q", "--quiet", action="store_true", help="print only problems")
    if kind == "mission":
        val.add_argument(
            "--scenario",
            metavar="FILE",
            help="also check each mission flying its role in this scenario: the regions, "
            "roles, states and attributes its triggers and behaviours name",
        )
    val.set_defaults(func=cmd_validate, kind=kind)


def _mission_command(mission: argparse.ArgumentParser) -> None:
    msub = mission.add_subparsers(dest="action", required=True)
    run = msub.add_parser("run", help="run a role's mission inside a scenario")
    run.add_argument("mission", help="the mission file (its role must be in the scenario's team)")
    run.add_argument("--scenario", help="scenario file (default: scenarios/default.yaml)")
    run.add_argument("--seed", type=whole_number(0), help="random seed (default: the scenario's)")
    run.add_argument("--steps", type=whole_number(1), help="step limit (default: the scenario's)")
    run.add_argument(
        "--no-stop",
        action="store_true",
        help="run the full step limit, whatever the scenario's stop_when says",
    )
    run.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    run.add_argument("--out", help="folder for summary.json, trace.csv and trajectories.png")
    run.add_argument(
        "--force",
        action="store_true",
        help="replace the files an earlier run left: in --out, and --animate's and --record's",
    )
    run.add_argument(
        "--target",
        choices=["sim", "robotarium"],
        default="sim",
        help="what moves the robots: pushpull's simulator, or the Robotarium's library rps",
    )
    run.add_argument("--show", action="store_true", help="show the Robotarium's figure")
    run.add_argument(
        "--vectors",
        type=robot_list,
        metavar="ROBOTS",
        help="whose behaviour vectors to record with --out/--animate: all (the default up to "
        "50 robots), none, or robot numbers like 0,3",
    )
    run.add_argument("--animate", metavar="FILE", help="watch the run: FILE.gif, .mp4 or .html")
    run.add_argument(
        "--record",
        metavar="FILE.mcap",
        help="record the run as MCAP, for Foxglove (docs/watching.md)",
    )
    run.add_argument(
        "--foxglove",
        action="store_true",
        help="serve the run live to Foxglove on ws://127.0.0.1:PORT (needs the foxglove extra)",
    )
    run.add_argument(
        "--foxglove-port",
        type=whole_number(0),
        default=8765,
        metavar="PORT",
        help="port of the live view on 127.0.0.1 (default 8765; 0: any free port)",
    )
    run.add_argument(
        "--foxglove-rate",
        type=whole_number(0),
        default=30,
        metavar="STEPS",
        help="steps a second the live view sends at most (default 30; 0: as fast as they run)",
    )
    run.add_argument(
        "--foxglove-origin",
        action="append",
        metavar="ORIGIN",
        help="also let web pages of ORIGIN (scheme://host[:port], or null) connect to the live "
        "view; pages on this machine, https://app.foxglove.dev and file:// always may "
        "(repeatable)",
    )
    _watch_options(run)
    run.set_defaults(func=cmd_run)
    _validate_parser(msub, "mission", "check mission files and the assemblages they use")
    _diagram_parser(msub, "mission")


def _scenario_command(scenario: argparse.ArgumentParser) -> None:
    ssub = scenario.add_subparsers(dest="action", required=True)
    _validate_parser(ssub, "scenario", "check scenarios, their missions and assemblages")
    _diagram_parser(ssub, "scenario")


def _trace_command(trace: argparse.ArgumentParser) -> None:
    tsub = trace.add_subparsers(dest="action", required=True)
    where = (
        "a run folder written by 'mission run --out DIR', its trace.csv, or a recording "
        "written by 'mission run --record FILE.mcap'"
    )
    tplot = tsub.add_parser("plot", help="paths over the arena and each robot's state over time")
    tplot.add_argument("trace", help=where)
    tplot.add_argument("-o", "--output", required=True, help="the figure: FILE.png, .svg or .pdf")
    tplot.add_argument("--style", help="YAML file of colours by role and state, markers by role")
    tplot.add_argument(
        "--vectors",
        type=whole_number(0),
        metavar="ROBOT",
        help="instead: why robot ROBOT moved, its behaviours' vectors over the run and at a few "
        "steps",
    )
    tplot.add_argument(
        "--steps", type=number_list, help="with --vectors: the steps to draw, like 100,400 (1 to 6)"
    )
    add_force(tplot, "the figure")
    tplot.set_defaults(func=cmd_trace_plot)
    tanim = tsub.add_parser("animate", help="animate a recorded run: GIF, MP4 or replay page")
    tanim.add_argument("trace", help=where)
    tanim.add_argument("-o", "--output", required=True, help="FILE.gif, .mp4 or .html")
    _watch_options(tanim)
    add_force(tanim, "the animation")
    tanim.set_defaults(func=cmd_trace_animate)

    from pushpull.cli.tracecompare import add_parser as add_trace_compare

    add_trace_compare(tsub)


def _schema_command(schema: argparse.ArgumentParser) -> None:
    schema.add_argument("kind", choices=["mission", "assemblage", "scenario", "experiment"])
    schema.set_defaults(func=cmd_schema)


def _robotarium_command(p: argparse.ArgumentParser) -> None:
    from pushpull.cli.robotarium import add_commands

    add_commands(p)


def _behaviors_command(p: argparse.ArgumentParser) -> None:
    from pushpull.cli.plugins import add_commands

    add_commands(p)


def _experiment_command(p: argparse.ArgumentParser) -> None:
    from pushpull.cli.experiment import add_commands

    add_commands(p)


#: Each command: its line in `pushpull --help`, and what adds its arguments.
COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None]]] = {
    "mission": ("run or check mission files", _mission_command),
    "scenario": ("check scenario files", _scenario_command),
    "trace": ("figures and animations of a run written by --out", _trace_command),
    "schema": ("print the JSON Schema of a file format", _schema_command),
    "robotarium": ("the Georgia Tech Robotarium: export a submission", _robotarium_command),
    "behaviors": ("list installed behaviours and triggers, or show one", _behaviors_command),
    "experiment": ("run factor-grid experiments and report on them", _experiment_command),
}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The `pushpull` parser. With `only`, every command is listed but only that one gets its
    arguments, so that a command starts without building (and importing) the others'."""
    parser = Parser(prog="pushpull", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (line, add) in COMMANDS.items():
        p = sub.add_parser(name, help=line)
        if only is None or name == only:
            add(p)
    return parser


def print_error(exc: PushpullError) -> int:
    """Print `exc` on stderr, the one place a command's error is printed; its exit code.

    A SpecError prints its problems, one a line (`FILE:LINE:COL: error: ...`); any other
    error one `pushpull: error: MESSAGE`.
    """
    if isinstance(exc, SpecError):
        print_problems(exc)  # each problem shown printable (`Problem.__str__`)
    else:
        # A KeyError's str() is the repr of its message: print the message itself.
        message = exc.args[0] if isinstance(exc, KeyError) and len(exc.args) == 1 else exc
        # Line by line: a message of several lines keeps them; what is in a line is escaped.
        shown = "\n".join(printable(line) for line in str(message).split("\n"))
        print(f"pushpull: error: {shown}", file=sys.stderr)
    return exc.exit_code


def _nul_argument(argv: list[str]) -> SpecError | None:
    """An argument holding a NUL byte, refused: no file name (nor any other argument) can
    hold one, and the operating system would refuse it with a ValueError deep in a command.
    (No shell can pass one; a caller of `main` from Python can.)"""
    for arg in argv:
        if "\x00" in arg:
            return SpecError(
                [Problem(arg, 0, 0, "the argument holds a NUL byte; no file name can hold one")]
            )
    return None


def main(argv: list[str] | None = None) -> int:
    """The `pushpull` command; what it prints is safe for a terminal (`cli.terminal`)."""
    from pushpull.cli.terminal import safe_streams

    with safe_streams():
        return _main(sys.argv[1:] if argv is None else list(argv))


def _main(argv: list[str]) -> int:
    nul = _nul_argument(argv)
    if nul is not None:
        return print_error(nul)
    command = next((a for a in argv if not a.startswith("-")), "")
    args = build_parser(only=command).parse_args(argv)
    try:
        if args.command in ("mission", "scenario"):
            from pushpull.cli.plugins import warn_problems

            warn_problems()
        return args.func(args)
    except PushpullError as exc:
        return print_error(exc)
    except ImportError as exc:
        # drive.py stands alone (numpy only), so its RpsMissing is a plain ImportError.
        drive = sys.modules.get("pushpull.targets.robotarium.drive")
        if drive is None or not isinstance(exc, drive.RpsMissing):
            raise
        print(f"pushpull: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pushpull: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1
    except OSError as exc:
        where = f" {printable(exc.filename)}" if exc.filename else ""
        what = printable(exc.strerror or str(exc))
        print(f"pushpull: error: cannot access{where}: {what}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
