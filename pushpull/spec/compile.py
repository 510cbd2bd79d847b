"""Compile a checked scenario into arrays and bound behaviour/trigger objects.

Binding runs each class's code (its `__init__`, and a trigger's `describe()`, which is checked
here so that the run's files can be written): what that raises, other than a `BindError` (a
parameter naming something the scenario lacks, reported at its line), is a `PluginFailure`
naming the class, its distribution, where the file uses it and the cause.
"""

from __future__ import annotations

import numpy as np

from pushpull.behaviors.base import BindError
from pushpull.errors import Problem, SpecError
from pushpull.escaping import printable
from pushpull.runtime.failures import (
    PluginFailure,
    a_class,
    culprit,
    failure,
    guarded,
    leaves,
    raised,
)
from pushpull.runtime.team import (
    CompiledAssemblage,
    CompiledRole,
    CompiledTransition,
    Motion,
    Team,
)
from pushpull.spec.models import Blocks, Origin, Scenario, ScenarioSpec, TriggerNode
from pushpull.spec.registry import Registry, default_registry
from pushpull.triggers import Combined, InScope, StateTable, Trigger
from pushpull.world import Region, World

#: When a failure in a class's code happened, while binding (for messages).
COMPILING = "when the team was compiled"


def obstacles_of(spec: ScenarioSpec) -> tuple[np.ndarray, np.ndarray]:
    """A scenario's obstacle centres [K, 2] and radii [K], as its world holds them (also for
    an experiment's batch, which reads them without compiling a team per condition)."""
    centers = np.array([o.center for o in spec.obstacles], float).reshape(-1, 2)
    return centers, np.array([o.radius for o in spec.obstacles], float)


def _attributes(scenario: Scenario, roles: dict[str, slice], n: int) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for role, rs in scenario.spec.team.items():
        sl = roles[role]
        for name, value in rs.attributes.items():
            arr = out.setdefault(name, np.full(n, np.nan))
            if isinstance(value, Blocks):
                k = len(value.blocks)
                idx = (np.arange(rs.count) * k) // max(rs.count, 1)
                arr[sl] = np.asarray(value.blocks)[idx]
            else:
                arr[sl] = value
    return out


def _bind(cls, params, world, agents, origin: Origin, problems: list[Problem], place: str, *extra):
    """An instance of `cls` bound to the world, or None with its problem recorded.

    `place`: where the team uses it (' in assemblage A (role mark)'), for a PluginFailure.
    """
    try:
        return cls(params, world, agents, *extra)
    except BindError as exc:
        sub = tuple(int(p) if p.isdigit() else p for p in exc.field.split("."))
        problems.append(origin.problem(str(exc), sub))
        return None
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # the class's own code failed: name it and where it is used
        at = origin.problem("")
        when = f"when bound to the scenario ({printable(at.file)}:{at.line}:{at.col})"
        raise failure(cls, place, when, f"__init__ raised {raised(exc)}") from exc


def _described(trig: Trigger, place: str) -> None:
    """Check that a bound trigger describes itself and says which states it watches
    (diagrams and the run's files show both)."""
    when = "when asked to describe itself"
    try:
        text, watched = trig.describe(), trig.watches()
    except (KeyboardInterrupt, PluginFailure):
        raise
    except BaseException as exc:
        found = culprit([trig], exc)  # describe, watches, or a method they call
        action = found[1] if found is not None else "describe"
        raise failure(trig, place, when, f"{action} raised {raised(exc)}") from exc
    if type(text) is not str or not text:
        shown = "an empty string" if type(text) is str else a_class(text)
        raise failure(trig, place, when, f"describe() returned {shown}; it must return a label")
    if type(watched) is not list or not all(
        type(w) is tuple and len(w) == 2 and all(type(x) is str for x in w) for w in watched
    ):
        raise failure(
            trig, place, when, "watches() must return a list of (role, state) pairs of strings"
        )


def compile_trigger(
    node: TriggerNode,
    world: World,
    agents: slice,
    states: StateTable,
    registry: Registry,
    problems: list[Problem],
    place: str = "",
) -> Trigger | None:
    if node.params is None:
        kids = [
            compile_trigger(c, world, agents, states, registry, problems, place)
            for c in node.children
        ]
        bound = [k for k in kids if k is not None]
        if len(bound) < len(kids):
            return None
        n = agents.stop - agents.start
        combined: Trigger = guarded(None, bound, COMPILING, Combined, node.name, bound, n)
        return combined
    cls = registry.get("trigger", node.name).obj
    where = Origin(node.origin.doc, (*node.origin.path, node.name))
    trig = _bind(cls, node.params, world, agents, where, problems, place, states)
    if trig is not None:
        _described(trig, place)
    return trig  # type: ignore[no-any-return]


def compile_team(scenario: Scenario, registry: Registry | None = None) -> Team:
    """Bind every role's mission to the scenario's world; raise SpecError on a bad reference."""
    registry = registry or default_registry()
    spec = scenario.spec
    roles: dict[str, slice] = {}
    start = 0
    for role, rs in spec.team.items():
        roles[role] = slice(start, start + rs.count)
        start += rs.count
    n = start
    x0, y0 = (float(v) for v in spec.arena.origin)
    centers, radii = obstacles_of(spec)
    world = World(
        bounds=(x0, y0, x0 + spec.arena.width, y0 + spec.arena.height),
        regions={k: Region(np.asarray(c.center, float), c.radius) for k, c in spec.regions.items()},
        obstacle_centers=centers,
        obstacle_radii=radii,
        roles=roles,
        attributes=_attributes(scenario, roles, n),
    )
    ids: dict[str, dict[str, int]] = {}
    groups: dict[str, dict[str, list[int]]] = {}
    names: list[str] = []
    urges: list[bool] = []
    flats = {role: scenario.missions[role].flat() for role in spec.team}
    for role, flat in flats.items():
        ids[role] = {}
        for s, fs in flat.states.items():
            ids[role][s] = len(names)
            names.append(f"{role}.{s}")
            urges.append(fs.mission.spec.states[fs.local].urges)
        groups[role] = {g: [ids[role][s] for s in inside] for g, inside in flat.groups.items()}
    table = StateTable(ids, groups)
    problems: list[Problem] = []
    compiled: list[CompiledRole] = []
    for role in spec.team:
        m, flat = scenario.missions[role], flats[role]
        agents = roles[role]
        # Assemblages by the object loaded: a sub-mission's library may reuse a parent's name.
        asm_of = [fs.mission.assemblages[_assemblage(fs)] for fs in flat.states.values()]
        distinct = list({id(a): a for a in asm_of}.values())
        distinct.sort(key=lambda a: a.spec.assemblage)
        assemblages = []
        for a in distinct:
            behaviors, gains, labels = [], [], []
            place = f" in assemblage {printable(a.spec.assemblage)} (role {printable(role)})"
            for term in a.terms:
                cls = registry.get("behavior", term.use.behavior).obj
                where = Origin(term.origin.doc, (*term.origin.path, "params"))
                b = _bind(cls, term.params, world, agents, where, problems, place)
                behaviors.append(b)
                gains.append(term.use.gain)
                labels.append(term.use.label or term.use.behavior)
            assemblages.append(CompiledAssemblage(a.spec.assemblage, gains, behaviors, labels))
        position = {id(a): i for i, a in enumerate(distinct)}
        of_state = np.array([position[id(a)] for a in asm_of], dtype=np.int64)
        bound: dict[int, Trigger | None] = {}  # by id() of the parsed trigger
        scoped: dict[tuple, Trigger] = {}
        transitions = []
        for ft in flat.transitions:
            key = id(ft.node)
            place = (
                f" on the transition {printable(ft.source)} -> {printable(ft.target)} "
                f"(role {printable(role)})"
            )
            if key not in bound:
                bound[key] = compile_trigger(
                    ft.node, world, agents, table, registry, problems, place
                )
            trig = bound[key]
            if trig is None:
                continue  # its problem is recorded, and no team is built
            if ft.scope:
                # `after` and the like count the time since the sub-mission's state was entered.
                scope = np.array([ids[role][s] for s in ft.scope])
                if (key, ft.scope) not in scoped:  # (InScope resets the trigger it wraps)
                    scoped[(key, ft.scope)] = guarded(
                        None,
                        leaves(trig),
                        COMPILING,
                        InScope,
                        trig,
                        scope,
                        agents,
                    )
                trig = scoped[(key, ft.scope)]
            transitions.append(CompiledTransition(ids[role][ft.source], ids[role][ft.target], trig))
        compiled.append(
            CompiledRole(
                name=role,
                agents=agents,
                mission=m,
                state_names=list(flat.states),
                first_state=ids[role][next(iter(flat.states))],
                initial=ids[role][flat.initial],
                assemblages=assemblages,
                assemblage_of_state=of_state,
                transitions=transitions,
                bound={k: t for k, t in bound.items() if t is not None},
            )
        )
    stop = None
    if scenario.stop_when is not None:
        stop = compile_trigger(
            scenario.stop_when,
            world,
            slice(0, n),
            table,
            registry,
            problems,
            " in the scenario's stop_when",
        )
    if problems:
        raise SpecError(problems)
    team = Team(
        world=world,
        roles=compiled,
        state_names=names,
        urges=np.array(urges, dtype=bool),
        stop_when=stop,
        measure_agents=roles[spec.measure.role],
        measure_region=world.regions[spec.measure.region],
        motion=Motion(
            speed=spec.motion.speed,
            max_speed=spec.motion.max_speed,
            mode=spec.motion.mode,
            updates=spec.motion.updates,
        ),
        scenario=scenario,
        states=table,
    )
    # Each random trigger gets its own columns of the step's uniform numbers (a trigger inside
    # a sub-mission's scope too).
    found = {id(t): t for expr in team.triggers() for t in leaves(expr)}
    guarded(team, found.values(), COMPILING, _draws, team, found)
    return team


def _draws(team: Team, triggers: dict[int, Trigger]) -> None:
    for trig in triggers.values():
        if trig.draws:
            trig.first_draw = team.draws
            team.draws += trig.draws


def _assemblage(fs) -> str:
    name = fs.mission.spec.states[fs.local].assemblage
    assert name is not None  # a flat state never runs a sub-mission
    return name
