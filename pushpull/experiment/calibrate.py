"""`pushpull experiment calibrate`: fit an experiment's open parameters to the published means.

The experiment file declares the open parameters (`calibration.parameters`: each the settings it
gives a value, and the range or choices the paper allows), the training seeds the search fits
and the held-out seeds it never sees. Each evaluation writes the candidate as an experiment file
(the original with the candidate's values in its `set`), runs it on the training seeds with
`experiment run`'s machinery (local processes or a Dask cluster) and scores it by the verdict's
X2 over the 30 published means (verdict.py). The search is Optuna's TPE sampler when Optuna is
installed (`pip install 'pushpull[calibrate]'`), else scipy's differential evolution.

Everything lands in the output folder as it is made: `history.csv` (one row per evaluation),
`evaluations/NNNN/` (its experiment file and results), `best.yaml` (the best settings as an
experiment file `experiment run` takes) and, after the search, `test/seed-N/` and `report/`
(the verdict on the held-out seeds). Run the same command again to resume: finished evaluations
are read back, not run again, and an evaluation cut off continues where its trials stopped.
"""

from __future__ import annotations

import contextlib
import copy
import csv
import io
import json
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import yaml

from pushpull.errors import PushpullError
from pushpull.escaping import csv_cell
from pushpull.experiment.analysis import analyse, read_run
from pushpull.experiment.published import published
from pushpull.experiment.runner import make_plan, run
from pushpull.experiment.spec import (
    CalibrationSpec,
    Experiment,
    OpenParameter,
    admits,
    load_experiment,
)
from pushpull.experiment.store import StoreError
from pushpull.experiment.verdict import Verdict, verdict
from pushpull.outputs.files import write_atomic

MANIFEST = "calibration.json"
HISTORY = "history.csv"
BEST = "best.yaml"
OPTIMIZERS = ("optuna", "differential-evolution")
#: X2 of a candidate whose trials give no published cell (it cannot be scored).
WORST = 1e9

Params = dict[str, Any]


class CalibrationError(PushpullError):
    """The calibration cannot go on as asked; the message says why and what to do."""

    exit_code = 2


@dataclass
class Evaluation:
    """One candidate and how it scored on the training seeds."""

    index: int
    params: Params
    x2: float
    holm_cells: int
    findings_missed: int
    seconds: float


@dataclass
class Outcome:
    """What a calibration did and found."""

    folder: Path
    evaluations: list[Evaluation]
    best: Evaluation | None
    best_file: Path | None
    test: Verdict | None = None
    report: Path | None = None
    ran: int = 0  # evaluations run now (the others were read back)


def optimizer_available(name: str) -> bool:
    """Whether the optimiser's library is installed."""
    if name == "optuna":
        try:
            import optuna  # noqa: F401
        except ImportError:
            return False
    return True


def default_optimizer() -> str:
    """Optuna where it is installed, else scipy's differential evolution."""
    return "optuna" if optimizer_available("optuna") else "differential-evolution"


# --- candidates as experiment files -----------------------------------------------------------
Levels = dict[str, list[str]]  # factor -> the labels of the levels kept


def _calibration(exp: Experiment) -> CalibrationSpec:
    """The experiment's calibration section (`calibrate` refuses an experiment without one)."""
    cal = exp.spec.calibration
    assert cal is not None, "the experiment declares no open parameters"
    return cal


def _range(prm: OpenParameter) -> tuple[float, float]:
    """[low, high] of a parameter without choices (the experiment file gives it a range)."""
    assert prm.range is not None, f"open parameter '{prm.name}' has neither range nor choices"
    low, high = prm.range
    return low, high


def candidate_yaml(
    exp: Experiment,
    params: Params,
    folder: Path,
    trials: int | None,
    levels: Levels | None = None,
) -> str:
    """The experiment file with the candidate's values in its `set` and no calibration.

    Open parameters missing from `params` keep the experiment's own values; `levels` keeps only
    some levels of some factors (a condition's trials do not depend on the others).
    """
    data = copy.deepcopy(exp.doc.data)
    data.pop("calibration", None)
    for f in data.get("factors") or []:
        keep = (levels or {}).get(f["name"])
        if keep is not None:
            f["levels"] = [lv for lv in f["levels"] if str(lv["label"]) in keep]
    scenario = (exp.file.parent / exp.spec.scenario).resolve()
    data["scenario"] = Path(os.path.relpath(scenario, folder.resolve())).as_posix()
    settings = dict(data.get("set") or {})
    for prm in _calibration(exp).parameters:
        for path in prm.paths:
            if prm.name in params:
                settings[path] = params[prm.name]
    data["set"] = settings
    if trials is not None:
        data["trials"] = trials
    head = (
        f"# {exp.spec.experiment} with the open parameters of {exp.file.name} set: "
        + ", ".join(f"{k} = {v}" for k, v in params.items())
        + "\n"
    )
    return head + yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


def _value(prm: OpenParameter, x: Any) -> Any:
    """A value as the settings take it (whole numbers as int, choices as written)."""
    if prm.choices is not None:
        return x
    return round(x) if prm.integer else float(x)


def check_candidates(exp: Experiment) -> None:
    """Load the conditions with each open parameter at each end of its range (each choice).

    Raises SpecError located at the parameter in the experiment file, naming the value.
    """
    import tempfile

    from pushpull.errors import SpecError
    from pushpull.experiment.spec import check_experiment

    problems = []
    with tempfile.TemporaryDirectory(prefix="pushpull-calibrate-") as tmp:
        for i, prm in enumerate(_calibration(exp).parameters):
            values: list[Any] | None = prm.range if prm.range is not None else prm.choices
            assert values is not None  # an open parameter has a range or choices
            for j, v in enumerate(values):
                value = _value(prm, v)
                f = Path(tmp) / f"check-{i}-{j}.yaml"
                f.write_text(candidate_yaml(exp, {prm.name: value}, Path(tmp), None), "utf-8")
                try:
                    cand = load_experiment(f)
                    if i == j == 0:
                        check_experiment(cand)
                    else:
                        cand.load(cand.conditions[0])
                except SpecError as exc:
                    where = ("calibration", "parameters", i, "range" if prm.range else "choices")
                    problems += [
                        exp.doc.problem(
                            where, f"open parameter '{prm.name}' at {value!r}: {p.message}"
                        )
                        for p in exc.problems
                    ]
                    break
    if problems:
        raise SpecError(problems)


# --- the folder ---------------------------------------------------------------------------------
def _manifest(
    exp: Experiment,
    optimizer: str,
    trials: int,
    evaluations: int,
    fixed: Params,
    levels: Levels | None,
):
    cal = _calibration(exp)
    return {
        "levels": levels,
        "experiment": str(exp.file.resolve()),
        "calibration": cal.model_dump(mode="json"),
        "optimizer": optimizer,
        "trials": trials,
        "fixed": fixed,
        "evaluations": evaluations,
    }


_IDENTITY = ("experiment", "calibration", "optimizer", "trials", "fixed", "levels")


def _open_folder(out: Path, manifest: dict[str, Any]) -> None:
    path = out / MANIFEST
    if path.is_file():
        old = json.loads(path.read_text())
        changed = [k for k in _IDENTITY if old.get(k) != manifest.get(k)]
        if changed:
            raise CalibrationError(
                f"{out} holds a calibration made with other {', '.join(changed)}; give another "
                "--out, or delete the folder to start again"
            )
    elif out.exists() and any(out.iterdir()):
        raise CalibrationError(f"{out} is not empty and holds no calibration; give another --out")
    write_atomic(path, json.dumps(manifest, indent=2).encode("utf-8"))


def _columns(names: list[str]) -> list[str]:
    return ["evaluation", *names, "x2", "holm_cells", "findings_missed", "seconds"]


def _cell(value: Any) -> str:
    """A value as history.csv writes it: text through `escaping.csv_cell` (no formula for a
    spreadsheet; a reader compares cells with this), numbers and booleans as JSON."""
    return str(csv_cell(value)) if isinstance(value, str) else json.dumps(value)


def _read_cell(prm: OpenParameter, text: str) -> Any:
    if prm.choices is not None:
        return next((c for c in prm.choices if _cell(c) == text), text)
    return _value(prm, json.loads(text))


def read_history(out: Path, open_params: list[OpenParameter]) -> list[Evaluation]:
    """The evaluations already in history.csv."""
    path = out / HISTORY
    if not path.is_file():
        return []
    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    out_rows = []
    for r in rows:
        params = {p.name: _read_cell(p, r[p.name]) for p in open_params}
        out_rows.append(
            Evaluation(
                int(r["evaluation"]),
                params,
                float(r["x2"]),
                int(r["holm_cells"]),
                int(r["findings_missed"]),
                float(r["seconds"]),
            )
        )
    return out_rows


def _write_history(out: Path, names: list[str], history: list[Evaluation]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(_columns(names))
    for e in history:
        w.writerow(
            [
                e.index,
                *(_cell(e.params[n]) for n in names),
                repr(e.x2),
                e.holm_cells,
                e.findings_missed,
                f"{e.seconds:.1f}",
            ]
        )
    write_atomic(out / HISTORY, buf.getvalue().encode("utf-8"))


# --- running candidates -------------------------------------------------------------------------
@dataclass
class Runner:
    """Runs candidates of one experiment on some seeds, where `experiment run` would."""

    exp: Experiment
    workers: int | None
    scheduler: str | None

    def results(
        self,
        params: Params,
        folder: Path,
        seeds: list[int],
        trials: int | None,
        levels: Levels | None = None,
    ) -> list[Path]:
        """Write the candidate's experiment file in `folder` and run it on each seed."""
        folder.mkdir(parents=True, exist_ok=True)
        f = folder / "experiment.yaml"
        text = candidate_yaml(self.exp, params, folder, trials, levels)
        if not f.is_file() or f.read_text(encoding="utf-8") != text:
            write_atomic(f, text.encode("utf-8"))
        cand = load_experiment(f)
        out = []
        for seed in seeds:
            results = folder / f"seed-{seed}"
            plan = make_plan(cand, seed=seed)
            run(plan, results, workers=self.workers, quiet=True, scheduler=self.scheduler)
            out.append(results)
        return out


def score(folders: list[Path]) -> Verdict:
    """The verdict over the runs in `folders`, pooled."""
    pub = published()
    return verdict([analyse(read_run(f), pub) for f in folders], pub)


# --- the search ---------------------------------------------------------------------------------
class _Budget(Exception):
    """The search has made all the evaluations it was given."""


Search = Callable[
    [
        list[OpenParameter],
        list[tuple[Params, float]],
        Callable[[Params], float],
        Callable[[], bool],
        int,
    ],
    None,
]


def _search_optuna(
    params: list[OpenParameter],
    known: list[tuple[Params, float]],
    evaluate: Callable[[Params], float],
    done: Callable[[], bool],
    seed: int,
) -> None:
    """Optuna's TPE sampler (multivariate), told every evaluation already made."""
    import optuna
    from optuna.distributions import (
        BaseDistribution,
        CategoricalDistribution,
        FloatDistribution,
        IntDistribution,
    )

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    dists: dict[str, BaseDistribution] = {}
    for p in params:
        if p.choices is not None:
            dists[p.name] = CategoricalDistribution(p.choices)
        elif p.integer:
            low, high = _range(p)
            dists[p.name] = IntDistribution(int(low), int(high), log=p.log)
        else:
            low, high = _range(p)
            dists[p.name] = FloatDistribution(low, high, log=p.log)
    sampler = optuna.samplers.TPESampler(seed=seed + len(known), multivariate=True)
    study = optuna.create_study(direction="minimize", sampler=sampler)
    for values, x2 in known:
        study.add_trial(optuna.trial.create_trial(params=values, distributions=dists, value=x2))
    start = {p.name: _value(p, p.start) for p in params if p.start is not None}
    if start and not known:
        study.enqueue_trial(start)  # the values shipped, first
    while not done():
        trial = study.ask(dists)
        value = evaluate(dict(trial.params))
        study.tell(trial, value)


def _search_de(
    params: list[OpenParameter],
    known: list[tuple[Params, float]],
    evaluate: Callable[[Params], float],
    done: Callable[[], bool],
    seed: int,
) -> None:
    """scipy's differential evolution; choices are searched as whole-number indices.

    Resuming replays the same proposals (same seed), answered from the history.
    """
    from scipy.optimize import differential_evolution

    bounds: list[tuple[float, float]] = []
    integrality: list[bool] = []
    for p in params:
        if p.choices is not None:
            bounds.append((0, len(p.choices) - 1))
            integrality.append(True)
        elif p.log:
            low, high = _range(p)
            bounds.append((math.log(low), math.log(high)))
            integrality.append(False)
        else:
            bounds.append(_range(p))
            integrality.append(p.integer)
    seen = {json.dumps(values, sort_keys=True): x2 for values, x2 in known}

    def decode(x) -> Params:
        out = {}
        for p, v in zip(params, x, strict=True):
            if p.choices is not None:
                out[p.name] = p.choices[round(v)]
            elif p.log:
                out[p.name] = _value(p, math.exp(v))
            else:
                out[p.name] = _value(p, v)
        return out

    def f(x) -> float:
        cand = decode(x)
        key = json.dumps(cand, sort_keys=True)
        if key in seen:
            return seen[key]
        if done():
            raise _Budget
        seen[key] = evaluate(cand)
        return seen[key]

    def start_x(p: OpenParameter) -> float:
        """The parameter's start as a coordinate of the search."""
        start = p.start
        assert start is not None
        if p.choices is not None:
            return p.choices.index(start)
        assert isinstance(start, (int, float))  # a value in the range (the file is checked)
        return math.log(start) if p.log else start

    x0 = None
    if all(p.start is not None for p in params):
        x0 = [start_x(p) for p in params]
    with contextlib.suppress(_Budget):
        differential_evolution(
            f,
            # (min, max) per parameter, as scipy documents; scipy-stubs before 1.18 type only
            # (mins, maxes) or Bounds (scipy/scipy-stubs#2172)
            bounds,  # type: ignore[arg-type]
            integrality=integrality,
            popsize=3,  # x the number of parameters, per generation
            maxiter=10_000,  # done() ends the search first
            seed=seed,
            polish=False,
            x0=x0,  # the values shipped, in the first population
        )


def _say(stream: TextIO | None, text: str) -> None:
    if stream is not None:
        print(text, file=stream, flush=True)


def calibrate(
    experiment_file: str | Path,
    out: Path,
    optimizer: str | None = None,
    evaluations: int | None = None,
    trials: int | None = None,
    fixed: Params | None = None,
    levels: Levels | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    stream: TextIO | None = sys.stderr,
    search_seed: int = 0,
) -> Outcome:
    """Fit the open parameters on the training seeds, then judge the best on the held-out ones.

    `fixed` holds some open parameters at a value for this search (a subspace); `levels` runs
    the search on some levels of some factors only (the held-out verdict runs all). Raises
    SpecError for a bad experiment file, CalibrationError when it cannot go on.
    """
    exp = load_experiment(experiment_file)
    cal = exp.spec.calibration
    if cal is None:
        raise CalibrationError(
            f"{experiment_file} declares no open parameters: add a `calibration` section "
            "(parameters, train_seeds, test_seeds; see docs/experiments.md)"
        )
    optimizer = optimizer or default_optimizer()
    if optimizer not in OPTIMIZERS:
        raise CalibrationError(f"no optimiser '{optimizer}' (known: {', '.join(OPTIMIZERS)})")
    if not optimizer_available(optimizer):
        raise CalibrationError(
            "the optuna optimiser needs Optuna: pip install 'pushpull[calibrate]', or use "
            "--optimizer differential-evolution"
        )
    fixed = dict(fixed or {})
    names = [p.name for p in cal.parameters]
    for k in fixed:
        if k not in names:
            raise CalibrationError(
                f"--fix {k}: no open parameter '{k}' (known: {', '.join(names)})"
            )
    by_name = {p.name: p for p in cal.parameters}
    for k, v in fixed.items():
        fixed[k] = _fixed_value(by_name[k], v)
    free = [p for p in cal.parameters if p.name not in fixed]
    levels = _check_levels(exp, levels)
    check_candidates(exp)
    budget = evaluations or cal.evaluations
    search_trials = trials or cal.trials or exp.spec.trials
    out = Path(out)
    _open_folder(out, _manifest(exp, optimizer, search_trials, budget, fixed, levels))
    runner = Runner(exp, workers, scheduler)
    history = read_history(out, cal.parameters)
    result = Outcome(out, history, None, None)

    def evaluate(free_params: Params) -> float:
        params = {n: (fixed[n] if n in fixed else free_params[n]) for n in names}
        index = len(history)
        t0 = time.perf_counter()
        folder = out / "evaluations" / f"{index:04d}"
        folder.mkdir(parents=True, exist_ok=True)
        write_atomic(folder / "params.json", json.dumps(params).encode("utf-8"))
        folders = runner.results(params, folder, cal.train_seeds, search_trials, levels)
        v = score(folders)
        x2 = v.test.x2 if v.test is not None else WORST
        e = Evaluation(
            index,
            params,
            x2,
            len(v.holm_cells),
            len(v.findings_missed()),
            time.perf_counter() - t0,
        )
        history.append(e)
        _write_history(out, names, history)
        result.ran += 1
        best = min(history, key=lambda h: h.x2)
        shown = ", ".join(f"{k}={v!r}" for k, v in params.items() if k not in fixed)
        _say(
            stream,
            f"evaluation {index + 1}/{budget}: X2 = {x2:.1f}, {e.holm_cells} Holm cells "
            f"({e.seconds:.0f} s; best {best.x2:.1f} at {best.index + 1}) {shown}",
        )
        return x2

    # An evaluation cut off before it was recorded is finished first, with its own values.
    pending = out / "evaluations" / f"{len(history):04d}" / "params.json"
    if len(history) < budget and pending.is_file():
        params = json.loads(pending.read_text())
        if set(params) == set(names):
            evaluate({k: v for k, v in params.items() if k not in fixed})
    if len(history) < budget:
        # The searcher is told the evaluations of this subspace (the fixed values alike).
        known = [
            ({k: v for k, v in e.params.items() if k not in fixed}, e.x2)
            for e in history
            if all(e.params[k] == v for k, v in fixed.items())
        ]
        search: Search = _search_optuna if optimizer == "optuna" else _search_de
        search(free, known, evaluate, lambda: len(history) >= budget, search_seed)
    result.evaluations = history
    if not history:
        return result
    best = min(history, key=lambda h: h.x2)
    result.best = best
    best_file = out / BEST
    write_atomic(best_file, candidate_yaml(exp, best.params, out, None).encode("utf-8"))
    result.best_file = best_file
    # The verdict on seeds the search never saw, at the experiment's own number of trials.
    from pushpull.experiment.report import write_report

    _say(
        stream,
        f"best: X2 = {best.x2:.1f} (evaluation {best.index + 1}); held-out seeds "
        f"{', '.join(map(str, cal.test_seeds))} at {exp.spec.trials} trials per condition",
    )
    folders = runner.results(best.params, out / "test", cal.test_seeds, None)
    report = write_report(folders, out / "report")
    result.test = report.verdict
    result.report = report.report
    return result


def _check_levels(exp: Experiment, levels: Levels | None) -> Levels | None:
    """`levels` with every factor and label known (CalibrationError if one is not)."""
    if not levels:
        return None
    known = {f.name: [str(lv.label) for lv in f.levels] for f in exp.spec.factors}
    for name, labels in levels.items():
        if name not in known:
            raise CalibrationError(
                f"--levels {name}=...: no factor '{name}' (known: {', '.join(known)})"
            )
        bad = [lb for lb in labels if lb not in known[name]]
        if bad or not labels:
            raise CalibrationError(
                f"--levels {name}={','.join(labels)}: factor '{name}' has the levels "
                f"{', '.join(known[name])}"
            )
    return {k: list(v) for k, v in levels.items()}


def _fixed_value(prm: OpenParameter, text: Any) -> Any:
    """A --fix value, checked against the parameter's range or choices."""
    if prm.choices is not None:
        for c in prm.choices:
            if str(c) == str(text):
                return c
        raise CalibrationError(
            f"--fix {prm.name}={text}: not one of its choices "
            f"({', '.join(str(c) for c in prm.choices)})"
        )
    try:
        number = float(text)
        # An infinity is no whole number to round to; the range check below refuses it.
        value = number if math.isinf(number) else _value(prm, number)
    except ValueError:
        raise CalibrationError(f"--fix {prm.name}={text}: not a number") from None
    if not admits(prm, value):
        low, high = _range(prm)
        raise CalibrationError(f"--fix {prm.name}={text}: outside its range [{low:g}, {high:g}]")
    return value


__all__ = ["CalibrationError", "Outcome", "StoreError", "calibrate"]
