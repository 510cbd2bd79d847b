"""`pushpull experiment validate | run | report | calibrate`."""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
from collections.abc import Iterator
from pathlib import Path

from pushpull.cli.args import add_force, print_problems, whole_number
from pushpull.errors import SpecError


def cmd_validate(args: argparse.Namespace) -> int:
    from pushpull.experiment.spec import check_experiment, load_experiment

    bad = 0
    seen: set = set()
    for f in args.files:
        try:
            exp = load_experiment(f)
            check_experiment(exp)
        except SpecError as exc:
            print_problems(exc, seen)
            bad += 1
            continue
        if not args.quiet:
            n, k = len(exp.conditions), exp.spec.trials
            print(f"{f}: ok ({n} conditions x {k} trials = {n * k} trials)")
    return 2 if bad else 0


def _interrupt(signum, frame):
    raise KeyboardInterrupt


@contextlib.contextmanager
def _sigterm_as_ctrl_c() -> Iterator[None]:
    """Within it SIGTERM raises KeyboardInterrupt as Ctrl-C does; the old handler is put back."""
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def cmd_run(args: argparse.Namespace) -> int:
    # SIGTERM ends a run as Ctrl-C does, from the start: the rows saved are kept and counted.
    with _sigterm_as_ctrl_c():
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    from pushpull.experiment.cluster import ENV
    from pushpull.experiment.runner import make_plan, run, warm_up
    from pushpull.experiment.spec import load_experiment
    from pushpull.experiment.store import StoreError, read_rows

    exp = load_experiment(args.experiment)
    scheduler = args.scheduler or os.environ.get(ENV) or None
    if args.workers != 1 and not scheduler:
        warm_up()
    plan = make_plan(exp, seed=args.seed, trials=args.trials, steps=args.steps)
    out = Path(args.out)
    n = len(exp.conditions)
    steps = plan.steps if plan.steps is not None else "the scenario's"
    if not args.quiet:
        print(
            f"experiment {exp.spec.experiment}: {n} conditions x {plan.trials} trials, "
            f"seed {plan.seed}, step limit {steps}",
            file=sys.stderr,
        )
    # A StoreError or ClusterError (exit 2), or ConditionFailed (exit 1), is printed by main.
    try:
        outcome = run(plan, out, workers=args.workers, quiet=args.quiet, scheduler=scheduler)
    except KeyboardInterrupt:
        try:
            saved = len(read_rows(out))
        except (OSError, StoreError):
            saved = 0
        print(
            f"pushpull: interrupted: {saved} of {n * plan.trials} trials are saved in "
            f"{out / 'trials.csv'}; run the same command again to finish the rest",
            file=sys.stderr,
        )
        return 130
    if outcome.ran == 0:
        print(f"nothing to run: all {outcome.total} trials are in {out / 'trials.csv'}")
        return _record_trials(plan, out, args)
    rate = outcome.ran / outcome.wall_s if outcome.wall_s > 0 else float("inf")
    print(
        f"ran {outcome.ran} trials ({outcome.conditions} conditions) in {outcome.wall_s:.1f} s "
        f"wall, {outcome.cpu_s:.1f} s CPU, {outcome.workers} worker"
        f"{'s' if outcome.workers > 1 else ''}: {rate:.1f} trials/s"
        + (f" ({outcome.before} were already done)" if outcome.before else "")
    )
    print(f"wrote {out / 'trials.csv'}")
    return _record_trials(plan, out, args)


def _record_trials(plan, out: Path, args: argparse.Namespace) -> int:
    """With --record-trials K: the first K trials of each condition as MCAP recordings."""
    if not args.record_trials:
        return 0
    from pushpull.experiment.recordings import record_trials

    folder = out / "recordings"
    written, kept = record_trials(plan, folder, args.record_trials, quiet=args.quiet)
    also = f"; kept {len(kept)} already there" if kept else ""
    plural = "" if len(written) == 1 else "s"
    print(f"wrote {len(written)} recording{plural} in {folder} (MCAP, for Foxglove){also}")
    return 0


def _verdict_line(v) -> str:
    """'does not match (X2 = 141.4, limit 43.77; 5 Holm-significant cells; seeds 2019, 7)'."""
    word = {True: "matches", False: "does not match", None: "not judged"}[v.matches]
    return (
        f"{word} (X2 = {v.test.x2:.1f}, limit {v.test.critical:.2f}; {len(v.holm_cells)} "
        f"Holm-significant cells; seeds {', '.join(map(str, v.seeds))})"
    )


def cmd_report(args: argparse.Namespace) -> int:
    from pushpull.experiment.report import write_report
    from pushpull.outputs.files import check_new_files

    check_new_files([Path(args.output) / "report.md"], args.force, "--output")
    outcome = write_report([Path(f) for f in args.folders], Path(args.output))
    met = sum(c.met is True for c in outcome.checks)
    missed = sum(c.met is False for c in outcome.checks)
    unchecked = sum(c.met is None for c in outcome.checks)
    print(f"wrote {outcome.report} and {len(outcome.figures)} figure files")
    v = outcome.verdict
    if v is not None and v.test is not None:
        print(f"verdict: {_verdict_line(v)}")
        for criterion, ok, here in v.criteria:
            status = "met" if ok else ("MISSED" if ok is False else "not judged")
            print(f"  {status:<11} {criterion}: {here}")
    if outcome.checks:
        print(f"checks: {met} met, {missed} missed, {unchecked} not checked")
        for c in outcome.checks:
            status = "met" if c.met else ("MISSED" if c.met is False else "not checked")
            print(f"  {status:<11} {c.key}: {c.here}")
    return 0


def _fixed(text: str) -> tuple[str, str]:
    """NAME=VALUE, for --fix."""
    name, sep, value = text.partition("=")
    if not sep or not name or not value:
        raise argparse.ArgumentTypeError(f"'{text}' is not NAME=VALUE")
    return name, value


def cmd_calibrate(args: argparse.Namespace) -> int:
    from pushpull.experiment.calibrate import calibrate
    from pushpull.experiment.cluster import ENV

    scheduler = args.scheduler or os.environ.get(ENV) or None
    with _sigterm_as_ctrl_c():
        # A CalibrationError, StoreError or ClusterError (exit 2), or ConditionFailed (exit 1),
        # is printed by main.
        try:
            outcome = calibrate(
                args.experiment,
                Path(args.out),
                optimizer=args.optimizer,
                evaluations=args.evaluations,
                trials=args.trials,
                fixed=dict(args.fix or []),
                levels={name: value.split(",") for name, value in args.levels or []},
                workers=args.workers,
                scheduler=scheduler,
                stream=None if args.quiet else sys.stderr,
            )
        except KeyboardInterrupt:
            print(
                "pushpull: interrupted: the evaluations made are in "
                f"{Path(args.out) / 'history.csv'}; run the same command again to go on",
                file=sys.stderr,
            )
            return 130
    print(f"{len(outcome.evaluations)} evaluations ({outcome.ran} now) in {outcome.folder}")
    if outcome.best is not None:
        print(f"best on the training seeds: X2 = {outcome.best.x2:.1f}, {outcome.best.params}")
        print(f"wrote {outcome.best_file}")
    v = outcome.test
    if v is not None and v.test is not None:
        print(f"held-out: {_verdict_line(v)}; report in {outcome.report}")
    return 0


def add_commands(exp: argparse.ArgumentParser) -> None:
    """Add `validate`, `run`, `report` and `calibrate` to the `pushpull experiment` parser."""
    esub = exp.add_subparsers(dest="action", required=True)

    val = esub.add_parser("validate", help="check experiment files and every condition")
    val.add_argument("files", nargs="+")
    val.add_argument("-q", "--quiet", action="store_true", help="print only problems")
    val.set_defaults(func=cmd_validate)

    run = esub.add_parser(
        "run",
        help="run every trial not yet in --out (an interrupted run continues where it stopped)",
    )
    run.add_argument("experiment", help="the experiment file")
    run.add_argument("--out", required=True, help="results folder (trials.csv, run.json)")
    run.add_argument(
        "--workers",
        type=whole_number(1),
        help="processes to spread conditions over (default: all cores)",
    )
    run.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="run the trials on this Dask scheduler's cluster (default: $PUSHPULL_SCHEDULER; "
        "without either, local processes)",
    )
    run.add_argument(
        "--seed", type=whole_number(0), help="the experiment's seed (default: the file's)"
    )
    run.add_argument(
        "--trials", type=whole_number(1), help="trials per condition (default: the file's)"
    )
    run.add_argument(
        "--steps", type=whole_number(1), help="step limit per trial (default: the file's)"
    )
    run.add_argument(
        "--record-trials",
        type=whole_number(0),
        default=0,
        metavar="K",
        help="also record the first K trials of each condition as MCAP files in "
        "OUT/recordings, for Foxglove (default 0: none)",
    )
    run.add_argument("-q", "--quiet", action="store_true", help="no progress display")
    run.set_defaults(func=cmd_run)

    rep = esub.add_parser("report", help="report.md and figures from a results folder")
    rep.add_argument(
        "folders",
        nargs="+",
        metavar="DIR",
        help="results folder; more folders (the same experiment, other seeds) are checked too",
    )
    rep.add_argument("-o", "--output", required=True, help="folder for report.md and figures")
    add_force(rep, "an earlier report in --output")
    rep.set_defaults(func=cmd_report)

    cal = esub.add_parser(
        "calibrate",
        help="fit the experiment's open parameters to the published means (X2), then judge the "
        "best on held-out seeds; run again to resume",
    )
    cal.add_argument("experiment", help="an experiment file with a calibration section")
    cal.add_argument("--out", required=True, help="folder for the search and its results")
    cal.add_argument(
        "--optimizer",
        choices=("optuna", "differential-evolution"),
        help="default: optuna where installed (pip install 'pushpull[calibrate]'), else scipy's "
        "differential evolution",
    )
    cal.add_argument(
        "--evaluations", type=whole_number(1), help="settings to try (default: the file's)"
    )
    cal.add_argument(
        "--trials",
        type=whole_number(1),
        help="trials per condition and training seed in the search (default: the file's)",
    )
    cal.add_argument(
        "--fix",
        type=_fixed,
        action="append",
        metavar="NAME=VALUE",
        help="hold an open parameter at a value in this search (repeatable)",
    )
    cal.add_argument(
        "--levels",
        type=_fixed,
        action="append",
        metavar="FACTOR=LABEL,...",
        help="search on these levels of a factor only (repeatable); the held-out verdict runs all",
    )
    cal.add_argument(
        "--workers", type=whole_number(1), help="processes per evaluation (default: all cores)"
    )
    cal.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="run the trials on this Dask scheduler's cluster (default: $PUSHPULL_SCHEDULER)",
    )
    cal.add_argument("-q", "--quiet", action="store_true", help="no line per evaluation")
    cal.set_defaults(func=cmd_calibrate)
