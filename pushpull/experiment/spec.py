"""The experiment file format and its loading into checked conditions.

An experiment names a base scenario, settings common to every condition, and factors: each a
list of levels, each level a label and the settings it makes. The conditions are the grid of
one level per factor; each runs `trials` trials of at most `steps` steps.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, StringConstraints

from pushpull.errors import Problem, SpecError
from pushpull.experiment.grid import Condition, Level, condition_seed, expand
from pushpull.experiment.overrides import Setting, SettingsHook, parse_setting
from pushpull.spec.compile import compile_team
from pushpull.spec.models import Origin, Scenario, load_scenario, validate
from pushpull.spec.reading import resolved
from pushpull.spec.registry import Registry, default_registry
from pushpull.spec.yamlio import Located, load_document, required_fields

_STRICT = ConfigDict(extra="forbid", strict=True)

#: Columns of trials.csv that a factor may not be named after.
RESULT_COLUMNS = (
    "trial",
    "seed",
    "proportion_in_goal",
    "steps_to_all_in_goal",
    "steps_run",
    "in_goal",
    "measured",
)
RESERVED = ("condition", *RESULT_COLUMNS)

Settings = dict[str, Any]
_SET_DOC = (
    "dotted paths and the values put there: team.mark.count, obstacles, motion.speed, "
    "missions.ROLE.FIELD..., assemblages.NAME.behaviors.LABEL.gain, ..."
)


#: A level's label: a short single-line name, since it is written in every row of trials.csv.
Label = Annotated[
    str, StringConstraints(min_length=1, max_length=100, pattern=r"^[^\x00-\x1f\x7f]*$")
]


class LevelSpec(BaseModel):
    """One level of a factor: the label written in the results, and what it sets."""

    model_config = _STRICT
    label: Label | int = Field(description="how the results name this level (e.g. none, 1P2S, 4)")
    description: str = ""
    set: Settings = Field(default_factory=dict, description=_SET_DOC)


class FactorSpec(BaseModel):
    """A factor of the grid: a name (a column of trials.csv) and its levels."""

    model_config = _STRICT
    name: str = Field(
        pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", description="the factor's column in trials.csv"
    )
    description: str = ""
    levels: list[LevelSpec] = Field(min_length=1)


class OpenParameter(BaseModel):
    """A quantity the paper leaves open, and the range of values it allows."""

    model_config = _STRICT
    name: str = Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", description="how results name it")
    set: str | list[str] = Field(description="the setting(s) it gives its value, as in `set`")
    range: list[float] | None = Field(
        default=None, min_length=2, max_length=2, description="[low, high] for a number"
    )
    integer: bool = Field(default=False, description="whole numbers only (with `range`)")
    log: bool = Field(default=False, description="searched on a log scale (with `range`)")
    choices: list[str | int | float | bool] | None = Field(
        default=None, min_length=2, description="the values it may take, instead of a range"
    )
    why: str = Field(min_length=1, description="what the paper says, and why this range")
    start: str | int | float | bool | None = Field(
        default=None, description="where the search starts (the value shipped), if given"
    )

    @property
    def paths(self) -> list[str]:
        return [self.set] if isinstance(self.set, str) else list(self.set)


class CalibrationSpec(BaseModel):
    """What `experiment calibrate` fits, on which seeds, and with how many trials."""

    model_config = _STRICT
    parameters: list[OpenParameter] = Field(min_length=1)
    train_seeds: list[int] = Field(min_length=1, description="the seeds the search fits")
    test_seeds: list[int] = Field(
        min_length=1, description="held-out seeds: the verdict on the best settings, never fitted"
    )
    trials: int | None = Field(
        default=None, ge=1, description="trials per condition and training seed in the search"
    )
    evaluations: int = Field(default=60, ge=1, description="settings tried in the search")


class ExperimentSpec(BaseModel):
    """A grid of conditions over a base scenario, and how many trials each gets."""

    model_config = _STRICT
    experiment: str = Field(min_length=1, description="the experiment's name")
    description: str = ""
    scenario: str = Field(description="the base scenario file, relative to this file")
    set: Settings = Field(default_factory=dict, description="settings for every condition")
    factors: list[FactorSpec] = Field(default_factory=list)
    trials: int = Field(ge=1, description="trials per condition")
    steps: int | None = Field(
        default=None, ge=1, description="step limit per trial (default: the scenario's)"
    )
    seed: int = Field(default=0, ge=0, description="the experiment's seed")
    calibration: CalibrationSpec | None = Field(
        default=None, description="open parameters and how to fit them (experiment calibrate)"
    )


@dataclass
class Experiment:
    """A checked experiment file and its conditions."""

    spec: ExperimentSpec
    file: Path
    doc: Located
    scenario_file: Path
    conditions: list[Condition]

    @property
    def factors(self) -> list[str]:
        return [f.name for f in self.spec.factors]

    def seed_of(self, condition: Condition, seed: int | None = None) -> int:
        """The seed of a condition's trials (see `condition_seed`)."""
        return condition_seed(self.spec.seed if seed is None else seed, condition.seed_key)

    def load(
        self, condition: Condition, registry: Registry | None = None
    ) -> tuple[Scenario, SettingsHook]:
        """The condition's scenario, its settings applied; raise SpecError if it is invalid."""
        registry = registry or default_registry()
        hook = SettingsHook(list(condition.settings), registry)
        problems: list[Problem] = []
        try:
            scenario = load_scenario(self.scenario_file, registry, overrides=hook)
        except SpecError as exc:
            problems.extend(exc.problems)
            scenario = None
        problems.extend(hook.unused())
        if scenario is not None:
            problems.extend(self._count_labels(condition, scenario))
        if problems:
            raise SpecError(problems)
        assert scenario is not None
        return scenario, hook

    def _count_labels(self, condition: Condition, scenario: Scenario) -> list[Problem]:
        """A factor named like a count column ('marks') must be labelled with that count."""
        out = []
        for fi, f in enumerate(self.spec.factors):
            for role, rs in scenario.spec.team.items():
                if f.name != f"{role}s":
                    continue
                label = condition.labels[f.name]
                if label != str(rs.count):
                    li = [str(lv.label) for lv in f.levels].index(label)
                    out.append(
                        self.doc.problem(
                            ("factors", fi, "levels", li, "label"),
                            f"the column '{f.name}' holds the number of {role}s, and this level "
                            f"has {rs.count}: label it {rs.count}, or give the factor another "
                            "name",
                        )
                    )
        return out


def _unique(items: list[str], what: str, doc: Located, paths: list[tuple]) -> list[Problem]:
    out: list[Problem] = []
    seen: dict[str, int] = {}  # name -> the line it is first given at
    for name, path in zip(items, paths, strict=True):
        if name in seen:
            out.append(
                doc.problem(path, f"{what} '{name}' is given twice (first at line {seen[name]})")
            )
        else:
            seen[name] = doc.where(path)[0]
    return out


def _settings(
    data: Settings, doc: Located, at: tuple, problems: list[Problem]
) -> tuple[Setting, ...]:
    out = []
    for text, value in data.items():
        s = parse_setting(text, value, Origin(doc, (*at, text)), problems)
        if s is not None:
            out.append(s)
    return tuple(out)


def _overlap(a: Setting, b: Setting) -> bool:
    if (a.kind, a.name) != (b.kind, b.name):
        return False
    n = min(len(a.path), len(b.path))
    return a.path[:n] == b.path[:n]


def load_experiment(path: str | Path) -> Experiment:
    """Load and check an experiment file's shape; raise SpecError with every problem found.

    The conditions' scenarios are loaded by `check_experiment` (and by each run).
    """
    path = Path(path)
    doc = load_document(path, "experiment", required_fields(ExperimentSpec))
    problems: list[Problem] = []
    spec = validate(ExperimentSpec, doc.data, Origin(doc, ()), problems)
    if spec is None:
        raise SpecError(problems)
    scenario_file = resolved(path.parent / spec.scenario)
    if not os.path.lexists(scenario_file):
        problems.append(
            doc.problem(
                ("scenario",), f"no scenario file '{spec.scenario}' (looked in {scenario_file})"
            )
        )
    problems += _unique(
        [f.name for f in spec.factors],
        "factor",
        doc,
        [("factors", i, "name") for i in range(len(spec.factors))],
    )
    common = _settings(spec.set, doc, ("set",), problems)
    levels: list[list[Level]] = []
    owner: list[tuple[Setting, str]] = []  # settings made by factors, and which factor
    for fi, f in enumerate(spec.factors):
        if f.name in RESERVED:
            problems.append(
                doc.problem(
                    ("factors", fi, "name"),
                    f"'{f.name}' is a column of the results; name the factor otherwise",
                )
            )
        labels = [str(lv.label) for lv in f.levels]
        problems += _unique(
            labels,
            "label",
            doc,
            [("factors", fi, "levels", li, "label") for li in range(len(f.levels))],
        )
        for li, label in enumerate(labels):
            if not label.strip() or "\n" in label:
                problems.append(
                    doc.problem(
                        ("factors", fi, "levels", li, "label"),
                        "a label is a non-empty name on one line",
                    )
                )
        row = []
        mine: list[Setting] = []
        for li, lv in enumerate(f.levels):
            ss = _settings(lv.set, doc, ("factors", fi, "levels", li, "set"), problems)
            for s in ss:
                for other, name in owner:
                    if _overlap(s, other):
                        line = other.origin.doc.where(other.origin.path, key=True)[0]
                        problems.append(
                            s.problem(
                                f"factor '{name}' also sets '{other.text}' (line {line}); a "
                                "value may be set by one factor only"
                            )
                        )
                        break
            mine.extend(ss)
            row.append(Level(f.name, labels[li], ss))
        owner.extend((s, f.name) for s in mine)
        levels.append(row)
    if spec.calibration is not None:
        problems += _calibration_problems(spec.calibration, doc, owner)
    if problems:
        raise SpecError(problems)
    return Experiment(spec, path, doc, scenario_file, expand(common, levels))


def admits(prm: OpenParameter, value: str | int | float | bool) -> bool:
    """Whether `value` is one the open parameter may take."""
    if prm.choices is not None:
        return value in prm.choices
    if prm.range is None or isinstance(value, (bool, str)):
        return False
    low, high = prm.range
    return low <= value <= high and (not prm.integer or value == int(value))


def _calibration_problems(
    cal: CalibrationSpec, doc: Located, owner: list[tuple[Setting, str]]
) -> list[Problem]:
    """An open parameter sets something, with a range or choices, and no factor sets it."""
    out: list[Problem] = []
    at = ("calibration", "parameters")
    out += _unique(
        [p.name for p in cal.parameters],
        "open parameter",
        doc,
        [(*at, i, "name") for i in range(len(cal.parameters))],
    )
    for i, prm in enumerate(cal.parameters):
        if (prm.range is None) == (prm.choices is None):
            out.append(
                doc.problem((*at, i), f"open parameter '{prm.name}': give either range or choices")
            )
        elif prm.range is not None:
            low, high = prm.range
            if not low < high:
                out.append(doc.problem((*at, i, "range"), "range is [low, high] with low < high"))
            elif not (math.isfinite(low) and math.isfinite(high)):
                out.append(doc.problem((*at, i, "range"), "a range has finite ends"))
            elif prm.log and low <= 0:
                out.append(doc.problem((*at, i, "range"), "a log scale needs low > 0"))
            elif prm.integer and (low != int(low) or high != int(high)):
                out.append(doc.problem((*at, i, "range"), "an integer range has whole ends"))
        elif prm.integer or prm.log:
            out.append(doc.problem((*at, i), "integer and log go with range, not choices"))
        if prm.start is not None and not admits(prm, prm.start):
            out.append(doc.problem((*at, i, "start"), "start lies outside the range or choices"))
        place = (*at, i, "set") if isinstance(prm.set, str) else None
        for j, text in enumerate(prm.paths):
            where = place or (*at, i, "set", j)
            s = parse_setting(text, None, Origin(doc, where), out)
            if s is None:
                continue
            for other, name in owner:
                if _overlap(s, other):
                    out.append(
                        s.problem(
                            f"factor '{name}' sets this (the design of the experiment); an "
                            "open parameter may not"
                        )
                    )
                    break
    overlap = sorted(set(cal.train_seeds) & set(cal.test_seeds))
    if overlap:
        out.append(
            doc.problem(
                ("calibration", "test_seeds"),
                f"seed {overlap[0]} is also a training seed; held-out seeds are never fitted",
            )
        )
    return out


def check_experiment(
    exp: Experiment, registry: Registry | None = None
) -> list[tuple[Scenario, SettingsHook]]:
    """Load and compile every condition's scenario; raise SpecError listing every problem."""
    registry = registry or default_registry()
    problems: list[Problem] = []
    out = []
    for cond in exp.conditions:
        try:
            scenario, hook = exp.load(cond, registry)
            compile_team(scenario, registry)
        except SpecError as exc:
            problems.extend(p for p in exc.problems if p not in problems)
            continue
        out.append((scenario, hook))
    if problems:
        raise SpecError(problems)
    return out
