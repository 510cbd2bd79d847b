"""The `pushpull robotarium` commands."""

from __future__ import annotations

import argparse
from pathlib import Path

from pushpull.cli.args import add_force
from pushpull.errors import UsageError


def cmd_export(args: argparse.Namespace) -> int:
    """Write main.py and README.md for the Robotarium into args.out."""
    from pushpull.outputs.files import check_new_files
    from pushpull.spec.models import load_scenario
    from pushpull.targets.robotarium.export import EXPORT_FILES, export

    for flag, value in (("--seed", args.seed), ("--steps", args.steps)):
        if value is not None and value < (1 if flag == "--steps" else 0):
            least = 1 if flag == "--steps" else 0
            raise UsageError(f"{flag} must be at least {least}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"{out} exists and is not a folder")
    check_new_files([out / name for name in EXPORT_FILES], args.force, "--out")
    written = export(load_scenario(args.scenario), out, seed=args.seed, steps=args.steps)
    for path in written:
        print(f"wrote {path}")
    print(
        f"try it:  python {out / 'main.py'} --headless   (needs the Robotarium's simulator: "
        "pip install git+https://github.com/robotarium/robotarium_python_simulator)"
    )
    print(f"submit:  see {out / 'README.md'}")
    return 0


def add_commands(rob: argparse.ArgumentParser) -> None:
    """Add `export` to the `pushpull robotarium` command's parser."""
    rsub = rob.add_subparsers(dest="action", required=True)
    exp = rsub.add_parser(
        "export", help="write a self-contained main.py (and README.md) to submit to the Robotarium"
    )
    exp.add_argument("--scenario", required=True, help="the scenario file")
    exp.add_argument("-o", "--out", required=True, help="folder to write main.py and README.md in")
    exp.add_argument("--seed", type=int, help="random seed (default: the scenario's)")
    exp.add_argument("--steps", type=int, help="iteration limit (default: the scenario's steps)")
    add_force(exp, "an earlier export's main.py and README.md in --out")
    exp.set_defaults(func=cmd_export)
