"""The file formats (pydantic models) and their loading into located, checked specs.

Assemblage, mission and scenario files are YAML. Loading one gives either a fully checked spec
or a `SpecError` listing every problem found, each at its file, line and column.
"""

from __future__ import annotations

import os
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from pushpull.errors import Problem, SpecError, did_you_mean
from pushpull.spec.fsa import Flat, flatten, mission_graph, reachable_states
from pushpull.spec.parammodels import from_model, params_model
from pushpull.spec.params import check_given, substitute
from pushpull.spec.reading import display_path, resolved
from pushpull.spec.registry import Registry, default_registry
from pushpull.spec.worldcheck import check_numbers, check_world
from pushpull.spec.yamlio import Located, load_document, required_fields
from pushpull.triggers import COMBINATORS

if TYPE_CHECKING:
    import networkx

_STRICT = ConfigDict(extra="forbid", strict=True, populate_by_name=True, defer_build=True)

#: A hook the loaders call on each file's document before validating it, as
#: `hook(doc, kind, problems)` with kind "scenario", "mission" or "assemblage". It returns the
#: document to validate: the same one, or one with values replaced (an experiment's settings);
#: it reports what it cannot do by adding to `problems`.
DocHook = Callable[[Located, str, list[Problem]], Located]


# --- assemblage files -------------------------------------------------------------------------
class BehaviorUse(BaseModel):
    """One behaviour in an assemblage, with its gain and parameters."""

    model_config = _STRICT
    behavior: str = Field(description="name of a registered behaviour")
    gain: float = Field(default=1.0, allow_inf_nan=False, description="weight in the sum")
    label: str | None = Field(default=None, description="how diagrams name this term")
    params: dict[str, Any] = Field(default_factory=dict, description="the behaviour's parameters")


class AssemblageSpec(BaseModel):
    """A named weighted sum of behaviours (a behavioural assemblage)."""

    model_config = _STRICT
    assemblage: str = Field(min_length=1, description="the assemblage's name")
    description: str = ""
    behaviors: list[BehaviorUse] = Field(default_factory=list)


# --- mission files ----------------------------------------------------------------------------
ParamValue = str | int | float | bool | list[str | int | float | bool]


class StateSpec(BaseModel):
    """One FSA state: the assemblage it runs (or a sub-mission), and whether agents in it urge."""

    model_config = _STRICT
    assemblage: str | None = Field(
        default=None, description="name of the assemblage run in this state"
    )
    mission: str | None = Field(
        default=None,
        description="a sub-mission run in this state (a mission file, relative to this one) "
        "in place of an assemblage",
    )
    params: dict[str, ParamValue] = Field(
        default_factory=dict, description="values for the sub-mission's params"
    )
    exits: dict[str, str] = Field(
        default_factory=dict,
        description="the sub-mission's final states that leave it, each to a state of this mission",
    )
    urges: bool = Field(default=False, description="agents in this state count as urging others")
    final: bool = Field(default=False, description="a terminal state: no transition leaves it")
    description: str = ""

    @model_validator(mode="after")
    def _assemblage_or_mission(self):
        if (self.assemblage is None) == (self.mission is None):
            raise ValueError("give exactly one of 'assemblage' and 'mission'")
        if self.mission is None and (self.params or self.exits):
            raise ValueError(
                "'params' and 'exits' go with 'mission' (a state running a sub-mission)"
            )
        if self.mission is not None and self.urges:
            raise ValueError("a state running a sub-mission urges through its own states' 'urges'")
        return self


class TransitionSpec(BaseModel):
    """A transition, taken when its trigger holds (the first matching one, in file order)."""

    model_config = _STRICT
    from_: str = Field(alias="from", description="source state")
    to: str = Field(description="target state")
    when: dict[str, Any] | str = Field(description="the trigger: {name: {params}} or a name")


class MissionSpec(BaseModel):
    """One robot role's mission: a finite-state acceptor over assemblages."""

    model_config = _STRICT
    role: str | None = Field(
        default=None,
        min_length=1,
        description="the role that flies this mission (mark, shill, ...); a sub-mission may "
        "leave it out",
    )
    description: str = ""
    params: dict[str, ParamValue] = Field(
        default_factory=dict,
        description="parameters with their defaults, used as ${name} anywhere in this file",
    )
    initial: str = Field(description="the state every agent starts in")
    states: dict[str, StateSpec] = Field(min_length=1)
    transitions: list[TransitionSpec] = Field(default_factory=list)
    assemblages: list[str] = Field(
        default_factory=lambda: ["../assemblages"],
        description="assemblage files or folders, relative to this file",
    )


# --- scenario files ---------------------------------------------------------------------------
Point = typing.Annotated[list[float], Field(min_length=2, max_length=2)]


class Circle(BaseModel):
    model_config = _STRICT
    center: Point
    radius: float = Field(gt=0, allow_inf_nan=False)


class Arena(BaseModel):
    """A rectangle: x from origin[0] to origin[0] + width, y from origin[1] to origin[1] + height."""

    model_config = _STRICT
    width: float = Field(gt=0, allow_inf_nan=False)
    height: float = Field(gt=0, allow_inf_nan=False)
    origin: Point = Field(
        default_factory=lambda: [0.0, 0.0],
        description="the lower-left corner (m); [0, 0] when omitted",
    )


class Placement(BaseModel):
    """Where a role's agents start: uniformly in a region, or at given points."""

    model_config = _STRICT
    uniform_in: str | None = Field(default=None, description="a region to scatter the agents in")
    at: list[Point] | None = Field(
        default=None, description="one point per agent, or one point for all"
    )
    jitter: float = Field(default=0.0, ge=0, description="uniform noise added to 'at' points (m)")

    @model_validator(mode="after")
    def _one_way(self):
        if (self.uniform_in is None) == (self.at is None):
            raise ValueError("give exactly one of 'uniform_in' and 'at'")
        return self


class Blocks(BaseModel):
    """Attribute values split among a role's agents in equal consecutive blocks."""

    model_config = _STRICT
    blocks: list[float] = Field(min_length=1)


class RoleSpec(BaseModel):
    model_config = _STRICT
    mission: str = Field(description="the role's mission file, relative to this file")
    count: int = Field(ge=0, description="number of agents")
    placement: Placement
    params: dict[str, ParamValue] = Field(
        default_factory=dict, description="values for the mission's params"
    )
    attributes: dict[str, float | list[float] | Blocks] = Field(
        default_factory=dict,
        description="per-agent values: one for all, a list with one per agent, or {blocks: [...]}",
    )


class Motion(BaseModel):
    """How an assemblage's summed vector becomes a displacement per step."""

    model_config = _STRICT
    speed: float = Field(default=0.2, gt=0, description="metres per step per unit of vector")
    max_speed: float = Field(default=0.2, gt=0, description="largest displacement per step (m)")
    mode: Literal["clip", "normalize"] = Field(
        default="clip", description="clip: scale down when too long; normalize: always max_speed"
    )
    edges: Literal["clamp"] = Field(default="clamp", description="arena walls stop robots")
    step_seconds: float = Field(
        default=1.0,
        gt=0,
        le=3600,
        description="seconds one step stands for: the time axis of MCAP recordings and the "
        "live view (the model itself counts steps)",
    )
    updates: Literal["synchronous", "asynchronous"] = Field(
        default="synchronous",
        description="synchronous: every robot senses, then all step and move at once; "
        "asynchronous: one at a time in a random order each step, each sensing the moves "
        "before it (as MissionLab's robots, each its own process)",
    )


class Measure(BaseModel):
    """What a run reports as its outcome: how many agents of a role are in a region."""

    model_config = _STRICT
    role: str = "mark"
    region: str = "goal"


class ScenarioSpec(BaseModel):
    """A world and a team: arena, regions, obstacles, who flies which mission, and for how long."""

    model_config = _STRICT
    name: str = Field(min_length=1)
    description: str = ""
    arena: Arena
    regions: dict[str, Circle]
    obstacles: list[Circle] = Field(default_factory=list)
    team: dict[str, RoleSpec] = Field(min_length=1)
    motion: Motion = Field(default_factory=Motion)
    steps: int = Field(default=2000, ge=1)
    seed: int = Field(default=0, ge=0)
    stop_when: dict[str, Any] | str | None = Field(
        default=None, description="a trigger; a trial stops once it holds for every agent"
    )
    measure: Measure = Field(default_factory=Measure)
    assemblages: list[str] = Field(
        default_factory=list,
        description="assemblage files or folders, relative to this file, that take the place of "
        "same-named assemblages in every mission's library (a world at another scale supplies "
        "its scaled assemblages)",
    )


# --- loaded, checked specs ----------------------------------------------------------------------
@dataclass
class Origin:
    """Where a piece of a spec was written."""

    doc: Located
    path: tuple

    def problem(self, message: str, sub: tuple = (), key: bool = False) -> Problem:
        return self.doc.problem(self.path + sub, message, key=key)


@dataclass
class TriggerNode:
    """A parsed trigger expression: a registered trigger with params, or a combinator."""

    name: str
    origin: Origin
    params: BaseModel | None = None
    children: list[TriggerNode] = field(default_factory=list)


@dataclass
class BehaviorTerm:
    use: BehaviorUse
    params: BaseModel
    origin: Origin


@dataclass
class Assemblage:
    spec: AssemblageSpec
    terms: list[BehaviorTerm]
    origin: Origin


@dataclass
class Mission:
    """A checked mission with its assemblages resolved and its triggers parsed."""

    spec: MissionSpec
    file: Path
    doc: Located
    assemblages: dict[str, Assemblage]
    triggers: list[TriggerNode]  # one per transition
    subs: dict[str, Mission] = field(default_factory=dict)  # state -> the sub-mission it runs
    params: dict[str, Any] = field(default_factory=dict)  # the values ${name} was replaced by

    @property
    def role(self) -> str | None:
        return self.spec.role

    def graph(self) -> networkx.DiGraph:
        """The mission's FSA: states as nodes, transitions as edges labelled with their trigger
        (see `pushpull.spec.fsa.mission_graph`)."""
        return mission_graph(self)

    def flat(self) -> Flat:
        """The one flat machine the runtime executes (see `pushpull.spec.fsa.flatten`)."""
        return flatten(self)


# --- pydantic errors -> located problems --------------------------------------------------------
def _unwrap(tp: Any) -> Any:
    origin = typing.get_origin(tp)
    if origin is typing.Annotated:
        return _unwrap(typing.get_args(tp)[0])
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        models = [a for a in args if isinstance(a, type) and issubclass(a, BaseModel)]
        return models[0] if models else (args[0] if len(args) == 1 else tp)
    return tp


def _model_at(model: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    """The pydantic model class found by walking `loc` from `model`, if any."""
    tp: Any = model
    for part in loc:
        tp = _unwrap(tp)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            fields = {(f.alias or n): f for n, f in tp.model_fields.items()}
            fields.update(tp.model_fields)
            if part not in fields:
                return None
            tp = fields[part].annotation
        elif typing.get_origin(tp) is list and isinstance(part, int):
            tp = typing.get_args(tp)[0]
        elif typing.get_origin(tp) is dict and isinstance(part, str):
            tp = typing.get_args(tp)[1]
        else:
            return None
    tp = _unwrap(tp)
    return tp if isinstance(tp, type) and issubclass(tp, BaseModel) else None


def _field_names(model: type[BaseModel] | None) -> list[str]:
    if model is None:
        return []
    return [f.alias or n for n, f in model.model_fields.items()]


#: The most schema problems reported for one document.
MAX_ERRORS = 100


def validate(model: type[BaseModel], data: Any, origin: Origin, problems: list[Problem]):
    """Validate `data` into `model`; on failure add located problems and return None."""
    try:
        return model.model_validate(data, strict=True)
    except ValidationError as exc:
        errors = exc.errors()
        if len(errors) > MAX_ERRORS:  # a file of thousands of mistakes: the first ones, a count
            problems.append(
                origin.problem(f"{len(errors) - MAX_ERRORS:,} more problems in this document")
            )
        for err in errors[:MAX_ERRORS]:
            loc = tuple(
                p for p in err["loc"] if not (isinstance(p, str) and p.startswith("function-"))
            )
            # pydantic names union branches in loc (e.g. 'list[float]'); keep data keys only.
            loc = _data_loc(data, loc)
            where = ".".join(str(p) for p in loc) or "(top level)"
            kind = err["type"]
            if kind == "extra_forbidden":
                name = str(loc[-1])
                known = _field_names(_model_at(model, loc[:-1]))
                problems.append(
                    origin.problem(
                        f"unknown field '{name}'{did_you_mean(name, known)}", loc, key=True
                    )
                )
            elif kind == "missing":
                problems.append(origin.problem(f"missing required field '{loc[-1]}'", loc[:-1]))
            else:
                msg = err["msg"]
                if kind == "bool_type":
                    msg = "expected true or false"
                if kind == "value_error":
                    msg = msg.removeprefix("Value error, ")
                got = err.get("input")
                shown = (
                    ""
                    if isinstance(got, dict | list) or kind == "value_error"
                    else f" (got {got!r})"
                )
                problems.append(origin.problem(f"{where}: {msg}{shown}", loc))
        return None


def _data_loc(data: Any, loc: tuple) -> tuple:
    """Keep the parts of a pydantic error path that are keys or indices of the data.

    Pydantic inserts the names of union branches ('list[float]', 'Blocks') into error paths;
    those are dropped. A last part absent from the data (a missing field) is kept.
    """
    out = []
    node = data
    for i, part in enumerate(loc):
        if (isinstance(node, dict) and part in node) or (
            isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node)
        ):
            node = node[part]
            out.append(part)
        elif i == len(loc) - 1 and isinstance(node, dict):
            out.append(part)
    return tuple(out)


# --- parsing triggers and behaviours ---------------------------------------------------------
def parse_trigger(data: Any, origin: Origin, registry: Registry, problems: list[Problem]):
    """A trigger expression ({name: params}, a bare name, or a combinator) -> TriggerNode."""
    if isinstance(data, str):
        data = {data: None}
    if not isinstance(data, dict) or len(data) != 1:
        problems.append(
            origin.problem("a trigger is a mapping with one key, its name: {urged: {threshold: 1}}")
        )
        return None
    ((name, value),) = data.items()
    sub = Origin(origin.doc, (*origin.path, name))
    if name in COMBINATORS:
        items = [value] if name == "not" else value
        if not isinstance(items, list) or not items or (name == "not" and isinstance(value, list)):
            shape = "one trigger" if name == "not" else "a non-empty list of triggers"
            problems.append(sub.problem(f"'{name}' takes {shape}"))
            return None
        children = []
        for i, item in enumerate(items):
            child_origin = sub if name == "not" else Origin(sub.doc, (*sub.path, i))
            children.append(parse_trigger(item, child_origin, registry, problems))
        if any(c is None for c in children):
            return None
        return TriggerNode(name, origin, None, children)
    try:
        entry = registry.get("trigger", name, also_known=COMBINATORS)
    except KeyError as exc:
        problems.append(origin.problem(str(exc.args[0]), (name,), key=True))
        return None
    params = validate(params_model(entry.obj.Params), {} if value is None else value, sub, problems)
    if params is None:
        return None
    return TriggerNode(name, origin, from_model(entry.obj.Params, params))


def _bad_numbers(doc: Located, problems: list[Problem]) -> bool:
    """Add a problem for each number of `doc` a run cannot use (see `check_numbers`)."""
    bad = check_numbers(doc)
    problems.extend(bad)
    return bool(bad)


def load_assemblage(
    path: Path, registry: Registry, problems: list[Problem], overrides: DocHook | None = None
) -> Assemblage | None:
    try:
        doc = load_document(path, "assemblage", required_fields(AssemblageSpec))
    except SpecError as exc:
        problems.extend(exc.problems)
        return None
    if overrides is not None:
        doc = overrides(doc, "assemblage", problems)
    origin = Origin(doc, ())
    if _bad_numbers(doc, problems):
        return None
    spec = validate(AssemblageSpec, doc.data, origin, problems)
    if spec is None:
        return None
    terms = []
    ok = True
    for i, use in enumerate(spec.behaviors):
        at = Origin(doc, ("behaviors", i))
        try:
            entry = registry.get("behavior", use.behavior)
        except KeyError as exc:
            problems.append(at.problem(str(exc.args[0]), ("behavior",)))
            ok = False
            continue
        declared = entry.obj.Params
        at_params = Origin(doc, ("behaviors", i, "params"))
        params = validate(params_model(declared), use.params, at_params, problems)
        if params is None:
            ok = False
            continue
        terms.append(BehaviorTerm(use, from_model(declared, params), at))
    return Assemblage(spec, terms, origin) if ok else None


def _assemblage_files(
    mission_file: Path, entries: list[str], origin: Origin, problems
) -> list[Path]:
    files: list[Path] = []
    for i, entry in enumerate(entries):
        p = resolved(mission_file.parent / entry)
        if p.is_dir():
            files.extend(sorted([*p.glob("*.yaml"), *p.glob("*.yml")]))
        elif os.path.lexists(p):  # a file, or something the reading layer will name
            files.append(p)
        else:
            problems.append(
                origin.problem(
                    f"no assemblage file or folder '{entry}' (looked in {p})", ("assemblages", i)
                )
            )
    return files


def load_library(
    files: list[Path],
    registry: Registry,
    problems: list[Problem],
    overrides: DocHook | None = None,
) -> dict[str, Assemblage]:
    """Load assemblage files; a name defined twice is an error at the second definition."""
    out: dict[str, Assemblage] = {}
    for f in files:
        asm = load_assemblage(f, registry, problems, overrides)
        if asm is None:
            continue
        name = asm.spec.assemblage
        if name in out:
            first = out[name].origin
            line = first.doc.where(("assemblage",))[0]
            problems.append(
                asm.origin.problem(
                    f"assemblage '{name}' is already defined in {first.doc.file}:{line}",
                    ("assemblage",),
                )
            )
            continue
        out[name] = asm
    return out


def _check_fsa(spec: MissionSpec, origin: Origin, problems: list[Problem]) -> None:
    states = spec.states
    if spec.initial not in states:
        problems.append(
            origin.problem(
                f"initial state '{spec.initial}' is not a state{did_you_mean(spec.initial, states)}",
                ("initial",),
            )
        )
    for i, t in enumerate(spec.transitions):
        for end, key in ((t.from_, "from"), (t.to, "to")):
            if end not in states:
                problems.append(
                    origin.problem(
                        f"unknown state '{end}'{did_you_mean(end, states)}", ("transitions", i, key)
                    )
                )
        if t.from_ in states and states[t.from_].final:
            problems.append(
                origin.problem(
                    f"state '{t.from_}' is final, so no transition may leave it",
                    ("transitions", i, "from"),
                )
            )
    exits = []  # a state running a sub-mission, left through its exits
    for name, st in states.items():
        for inner, to in st.exits.items():
            if to not in states:
                problems.append(
                    origin.problem(
                        f"unknown state '{to}'{did_you_mean(to, states)}",
                        ("states", name, "exits", inner),
                    )
                )
            else:
                exits.append((name, to))
    if spec.initial not in states:
        return
    edges = [(t.from_, t.to) for t in spec.transitions if t.from_ in states and t.to in states]
    reachable = reachable_states(spec.initial, edges + exits)
    leaving = {u for u, _ in edges + exits}
    for name, st in states.items():
        if name not in reachable:
            problems.append(
                origin.problem(
                    f"state '{name}' is unreachable from the initial state '{spec.initial}'",
                    ("states", name),
                    key=True,
                )
            )
        if not st.final and name not in leaving:
            problems.append(
                origin.problem(
                    f"state '{name}' has no way out (a trap state): add a transition from it, "
                    "or mark it 'final: true'",
                    ("states", name),
                    key=True,
                )
            )


def load_mission(
    path: str | Path,
    registry: Registry | None = None,
    overrides: DocHook | None = None,
    replacing: dict[str, Assemblage] | None = None,
    params: dict[str, Any] | None = None,
    given_at: Origin | None = None,
    _running: tuple[Path, ...] = (),
    _loaded: dict | None = None,
) -> Mission:
    """Load and check a mission file, its sub-missions and the assemblages they use; raise
    SpecError if invalid.

    `overrides` is called on the mission's and each assemblage's document before validation.
    `replacing` assemblages take the place of the same-named ones of the mission's library.
    `params` give values to the mission's `params:` (written at `given_at`, for messages).
    """
    registry = registry or default_registry()
    problems: list[Problem] = []
    path = Path(path)
    doc = load_document(path, "mission", required_fields(MissionSpec))
    if overrides is not None:
        doc = overrides(doc, "mission", problems)
    declared = doc.data.get("params", {})
    given = params or {}
    if given:
        check_given(given, declared, given_at or Origin(doc, ()), problems, display_path(path))
    values = {**declared, **given} if isinstance(declared, dict) else {}
    known = len(problems)
    doc = substitute(doc, values, problems)
    if len(problems) > known:  # what the unknown ${name} stood for cannot be checked
        raise SpecError(problems)
    origin = Origin(doc, ())
    if _bad_numbers(doc, problems):
        raise SpecError(problems)
    spec = validate(MissionSpec, doc.data, origin, problems)
    if spec is None:
        raise SpecError(problems)
    if spec.role is None and not _running:  # only a sub-mission takes its parent's role
        problems.append(
            origin.problem(
                "missing required field 'role' (only a sub-mission, which another mission's "
                "state runs, may leave it out: check that file through the mission running it)"
            )
        )
    _check_fsa(spec, origin, problems)
    triggers = []
    for i, t in enumerate(spec.transitions):
        triggers.append(
            parse_trigger(t.when, Origin(doc, ("transitions", i, "when")), registry, problems)
        )
    loaded = {} if _loaded is None else _loaded  # one load per file and params, shared
    subs = _load_subs(spec, path, doc, registry, overrides, replacing, problems, _running, loaded)
    library = {}
    if any(st.assemblage is not None for st in spec.states.values()):
        library = load_library(
            _assemblage_files(path, spec.assemblages, origin, problems),
            registry,
            problems,
            overrides,
        )
        library.update(replacing or {})
    for name, st in spec.states.items():
        if st.assemblage is not None and st.assemblage not in library:
            problems.append(
                origin.problem(
                    f"unknown assemblage '{st.assemblage}'{did_you_mean(st.assemblage, library)}",
                    ("states", name, "assemblage"),
                )
            )
    if problems:
        raise SpecError(problems)
    used = {st.assemblage for st in spec.states.values()}
    return Mission(
        spec,
        path,
        doc,
        {k: v for k, v in library.items() if k in used},
        triggers,
        subs,
        values,
    )


MAX_NESTING = 16  # sub-missions of sub-missions ..., at most this deep
MAX_FLAT_STATES = 10_000  # states of one mission once its sub-missions are flattened


def _load_subs(
    spec: MissionSpec,
    path: Path,
    doc: Located,
    registry: Registry,
    overrides: DocHook | None,
    replacing: dict[str, Assemblage] | None,
    problems: list[Problem],
    running: tuple[Path, ...],
    loaded: dict,
) -> dict[str, Mission]:
    """The sub-missions the states of `spec` run; their problems are located in their files."""
    subs: dict[str, Mission] = {}
    size = 0  # the states the sub-missions so far flatten to
    here = resolved(path)
    for name, st in spec.states.items():
        if st.mission is None:
            continue
        at = Origin(doc, ("states", name))
        file = resolved(path.parent / st.mission)
        if len(running) >= MAX_NESTING:
            problems.append(
                at.problem(f"sub-missions nest more than {MAX_NESTING} deep", ("mission",))
            )
            continue
        if file in (*running, here):
            chain = " -> ".join(display_path(p) for p in (*running, here, file))
            problems.append(
                at.problem(f"the missions run each other in a circle: {chain}", ("mission",))
            )
            continue
        if not os.path.lexists(file):
            problems.append(
                at.problem(f"no mission file '{st.mission}' (looked in {file})", ("mission",))
            )
            continue
        key = (file, repr(sorted(st.params.items())))
        try:
            sub = loaded.get(key)
            if sub is None:
                sub = loaded[key] = load_mission(
                    file,
                    registry,
                    overrides,
                    replacing,
                    st.params,
                    Origin(doc, ("states", name, "params")),
                    (*running, here),
                    loaded,
                )
        except SpecError as exc:
            problems.extend(exc.problems)
            continue
        if sub.role is not None and spec.role is not None and sub.role != spec.role:
            problems.append(
                at.problem(
                    f"the sub-mission {display_path(file)} is for role '{sub.role}', not "
                    f"'{spec.role}'",
                    ("mission",),
                )
            )
        finals = [s for s, ss in sub.spec.states.items() if ss.final]
        for inner in st.exits:
            if inner not in finals:
                what = f"a final state of {display_path(file)}{did_you_mean(inner, finals)}"
                problems.append(
                    at.problem(f"exit '{inner}' is not {what}", ("exits", inner), key=True)
                )
        subs[name] = sub
        size += _size(sub)
        if size > MAX_FLAT_STATES:
            problems.append(
                at.problem(
                    f"the sub-missions make more than {MAX_FLAT_STATES} states once flattened",
                    ("mission",),
                )
            )
            break
    return subs


def _size(m: Mission) -> int:
    """The number of states `m` flattens to."""
    return sum(_size(m.subs[s]) if s in m.subs else 1 for s in m.spec.states)


@dataclass
class Scenario:
    """A checked scenario with each role's mission loaded."""

    spec: ScenarioSpec
    file: Path
    doc: Located
    missions: dict[str, Mission]
    stop_when: TriggerNode | None


def load_scenario(
    path: str | Path,
    registry: Registry | None = None,
    override: dict[str, Path] | None = None,
    overrides: DocHook | None = None,
) -> Scenario:
    """Load a scenario and its missions; `override` replaces a role's mission file.

    `overrides` is called on the scenario's, each mission's and each assemblage's document
    before validation (see `DocHook`).
    """
    registry = registry or default_registry()
    path = Path(path)
    problems: list[Problem] = []
    doc = load_document(path, "scenario", required_fields(ScenarioSpec))
    if overrides is not None:
        doc = overrides(doc, "scenario", problems)
    origin = Origin(doc, ())
    if _bad_numbers(doc, problems):
        raise SpecError(problems)
    spec = validate(ScenarioSpec, doc.data, origin, problems)
    if spec is None:
        raise SpecError(problems)
    replacing = load_library(
        _assemblage_files(path, spec.assemblages, origin, problems), registry, problems, overrides
    )
    missions: dict[str, Mission] = {}
    for role, rs in spec.team.items():
        file = resolved((override or {}).get(role) or (path.parent / rs.mission))
        if not os.path.lexists(file):
            problems.append(
                origin.problem(
                    f"no mission file '{rs.mission}' (looked in {file})",
                    ("team", role, "mission"),
                )
            )
            continue
        try:
            m = load_mission(
                file,
                registry,
                overrides,
                replacing,
                rs.params,
                Origin(doc, ("team", role, "params")),
            )
        except SpecError as exc:
            problems.extend(exc.problems)
            continue
        if m.role != role:
            what = f"is for role '{m.role}'" if m.role else "names no role (a sub-mission may)"
            problems.append(
                origin.problem(
                    f"the mission in {file} {what}, not '{role}'", ("team", role, "mission")
                )
            )
        missions[role] = m
        if rs.placement.uniform_in is not None and rs.placement.uniform_in not in spec.regions:
            name = rs.placement.uniform_in
            problems.append(
                origin.problem(
                    f"no region '{name}'{did_you_mean(name, spec.regions)}",
                    ("team", role, "placement", "uniform_in"),
                )
            )
        at = rs.placement.at
        if at is not None and len(at) not in (1, rs.count):
            problems.append(
                origin.problem(
                    f"'at' gives {len(at)} points for {rs.count} agents; give 1 or {rs.count}",
                    ("team", role, "placement", "at"),
                )
            )
        for attr, value in rs.attributes.items():
            if isinstance(value, list) and len(value) != rs.count:
                problems.append(
                    origin.problem(
                        f"attribute '{attr}' lists {len(value)} values for {rs.count} agents",
                        ("team", role, "attributes", attr),
                    )
                )
    for name in (spec.measure.role,):
        if name not in spec.team:
            problems.append(
                origin.problem(
                    f"no role '{name}' in the team{did_you_mean(name, spec.team)}",
                    ("measure", "role"),
                )
            )
    if spec.measure.region not in spec.regions:
        problems.append(
            origin.problem(
                f"no region '{spec.measure.region}'{did_you_mean(spec.measure.region, spec.regions)}",
                ("measure", "region"),
            )
        )
    if not problems:  # the world's checks assume names that resolve
        problems.extend(check_world(spec, doc))
    stop = None
    if spec.stop_when is not None:
        stop = parse_trigger(spec.stop_when, Origin(doc, ("stop_when",)), registry, problems)
    if problems:
        raise SpecError(problems)
    return Scenario(spec, path, doc, missions, stop)
