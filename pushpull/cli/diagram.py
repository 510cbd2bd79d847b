"""`pushpull mission diagram` and `pushpull scenario diagram`: options and the command itself."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pushpull.cli.args import add_force
from pushpull.errors import UsageError
from pushpull.views.diagram.options import DIRECTIONS, FORMATS, LAYOUTS, SHAPES, Options, format_of


def add_arguments(p: argparse.ArgumentParser, kind: str) -> None:
    """The diagram command's arguments; `kind` is 'mission' or 'scenario'."""
    p.add_argument("file", help=f"the {kind} file")
    p.add_argument(
        "-o",
        "--out",
        required=True,
        help="the figure to write; its suffix picks the format: " + " ".join(FORMATS),
    )
    p.add_argument("--detail", action="store_true", help="list each state's behaviours and gains")
    p.add_argument(
        "--layout", choices=LAYOUTS, default="layered", help="how states are placed (layered)"
    )
    p.add_argument(
        "--direction",
        choices=DIRECTIONS,
        help="layered layout: ranks left to right or top to bottom "
        f"(default {'LR' if kind == 'mission' else 'TB, roles side by side'})",
    )
    p.add_argument("--title", help="a title above the diagram (none by default: papers caption)")
    p.add_argument("--grayscale", action="store_true", help="black, white and grey only")
    p.add_argument(
        "--colors",
        action="store_true",
        help="fill states in the colours robots have in that state in the replay, animations "
        "and trace figures (hue by role, shade by state)",
    )
    p.add_argument("--style", help="with --colors: a style file of role and state colours")
    p.add_argument(
        "--shape", choices=SHAPES, default="ellipse", help="outline of a state (ellipse)"
    )
    p.add_argument(
        "--font-size",
        type=float,
        default=9.0,
        help="size of state names in pt, as printed; labels are 1 pt smaller (9)",
    )
    p.add_argument(
        "--font",
        default="DejaVu Sans",
        help="font family for SVG, PDF and PNG, e.g. 'DejaVu Serif' or 'STIXGeneral' (a "
        "Times-like face shipped with matplotlib); TikZ uses the document's font (DejaVu Sans)",
    )
    p.add_argument("--dpi", type=int, default=300, help="resolution of PNG output (300)")
    add_force(p, "the figure")
    if kind == "mission":
        p.add_argument(
            "--scenario",
            help="also check the mission against this scenario (its regions, roles and "
            "attributes) and label transitions with the compiled triggers",
        )


def run(args: argparse.Namespace) -> int:
    """Draw the mission or scenario named by `args`; a SpecError or UsageError propagates (exit
    2 in the CLI)."""
    from pushpull.outputs.files import check_new_files
    from pushpull.spec.models import load_mission, load_scenario
    from pushpull.views.diagram.api import write_diagram
    from pushpull.views.diagram.graph import mission_graph, team_graph

    out = Path(args.out)
    try:
        format_of(out)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if not 4.0 <= args.font_size <= 72.0:
        raise UsageError(f"--font-size must be between 4 and 72 pt (got {args.font_size:g})")
    if not 30 <= args.dpi <= 2400:
        raise UsageError(f"--dpi must be between 30 and 2400 (got {args.dpi})")
    problem = _font_problem(args.font)
    if problem:
        raise UsageError(problem)
    if args.style and not args.colors:
        raise UsageError("--style sets the colours of --colors: add --colors")
    check_new_files([out], args.force, "--out")
    from pushpull.views.style import load_style

    look = load_style(args.style) if args.colors else None
    if args.kind == "mission":
        if args.scenario:
            from pushpull.spec.compile import compile_team
            from pushpull.targets.simulate import scenario_with_mission

            scenario = scenario_with_mission(Path(args.file), Path(args.scenario))
            team = compile_team(scenario)
            role = next(r for r in team.roles if r.name == load_mission(args.file).role)
            g = mission_graph(role.mission, triggers=role.bound)
        else:
            g = mission_graph(load_mission(args.file))
    else:
        g = team_graph(load_scenario(args.file))
    options = Options(
        detail=args.detail,
        layout=args.layout,
        direction=args.direction,
        title=args.title,
        grayscale=args.grayscale,
        shape=args.shape,
        font_size=args.font_size,
        font=args.font,
        dpi=args.dpi,
        colors=args.colors,
        look=look,
    )
    d = write_diagram(g, out, options)
    if d is None:
        print(f"wrote {out} ({_states(len(g))})")
        return 0
    x0, y0, x1, y1 = d.bounds()
    w, h = x1 - x0, y1 - y0
    print(
        f"wrote {out} ({_states(len(d.nodes))}, {w:.0f} x {h:.0f} pt = "
        f"{w / 72 * 2.54:.1f} x {h / 72 * 2.54:.1f} cm at {options.font_size:g} pt text)"
    )
    for problem in d.problems():
        print(f"pushpull: warning: {problem}", file=sys.stderr)
    return 0


def _font_problem(name: str) -> str | None:
    """Why matplotlib cannot use the font family `name`, or None when it can."""
    from matplotlib import font_manager

    try:
        font_manager.findfont(font_manager.FontProperties(family=name), fallback_to_default=False)
    except ValueError:
        known = sorted({f.name for f in font_manager.fontManager.ttflist})
        from pushpull.errors import did_you_mean

        return f"no font family '{name}' is installed{did_you_mean(name, known)}"
    return None


def _states(n: int) -> str:
    return f"{n} state" if n == 1 else f"{n} states"
