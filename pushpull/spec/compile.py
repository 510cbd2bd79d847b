"""Compile a checked scenario into arrays and bound behaviour/trigger objects."""

from __future__ import annotations

import numpy as np

from pushpull.behaviors.base import BindError
from pushpull.errors import Problem, SpecError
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


def _bind(cls, params, world, agents, origin: Origin, problems: list[Problem], *extra):
    try:
        return cls(params, world, agents, *extra)
    except BindError as exc:
        sub = tuple(int(p) if p.isdigit() else p for p in exc.field.split("."))
        problems.append(origin.problem(str(exc), sub))
        return None


def compile_trigger(
    node: TriggerNode,
    world: World,
    agents: slice,
    states: StateTable,
    registry: Registry,
    problems: list[Problem],
) -> Trigger | None:
    if node.params is None:
        kids = [
            compile_trigger(c, world, agents, states, registry, problems) for c in node.children
        ]
        bound = [k for k in kids if k is not None]
        if len(bound) < len(kids):
            return None
        return Combined(node.name, bound, agents.stop - agents.start)
    cls = registry.get("trigger", node.name).obj
    where = Origin(node.origin.doc, (*node.origin.path, node.name))
    return _bind(cls, node.params, world, agents, where, problems, states)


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
            for term in a.terms:
                cls = registry.get("behavior", term.use.behavior).obj
                where = Origin(term.origin.doc, (*term.origin.path, "params"))
                b = _bind(cls, term.params, world, agents, where, problems)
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
            if key not in bound:
                bound[key] = compile_trigger(ft.node, world, agents, table, registry, problems)
            trig = bound[key]
            if trig is None:
                continue  # its problem is recorded, and no team is built
            if ft.scope:
                # `after` and the like count the time since the sub-mission's state was entered.
                scope = np.array([ids[role][s] for s in ft.scope])
                trig = scoped.setdefault((key, ft.scope), InScope(trig, scope, agents))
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
        stop = compile_trigger(scenario.stop_when, world, slice(0, n), table, registry, problems)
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
    # Each random trigger gets its own columns of the step's uniform numbers.
    leaves = {id(t): t for expr in team.triggers() for t in expr.leaves()}
    for trig in leaves.values():
        if trig.draws:
            trig.first_draw = team.draws
            team.draws += trig.draws
    return team


def _assemblage(fs) -> str:
    name = fs.mission.spec.states[fs.local].assemblage
    assert name is not None  # a flat state never runs a sub-mission
    return name
