"""Admission control: the memory a run would need, estimated before anything is allocated.

A run that cannot fit is refused at once, with the estimate and the memory this machine has
free, rather than dying of MemoryError a minute in. The estimate is a model, not a
measurement: robots x trials x the working state of a step, the neighbour pairs (dense
[B, N, N] arrays for small teams, KD-tree pair lists for large ones, whose size follows from
how densely the robots start and how far the behaviours look), the recorded trace, the
trace.csv text, the history that stateful triggers and behaviours keep (`moved_less` keeps its
robots' positions over its window of steps), and for an experiment the rows it sorts and
reports. Its constants err on the large side; `HEADROOM` leaves the rest of the machine some
room.

Reading a run back (`trace plot|animate|compare`) is admitted the same way: the arrays a trace,
its vectors and its figures need are estimated from the sizes the files hold
(`estimate_trace`) before any is allocated. What those files claim is checked here too, before
it sizes anything: the `world` block by one schema (`check_world`), every string and number read
(`check_values`); see pushpull/outputs/trace.py for the rest.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    StrictFloat,
    StrictInt,
    StrictStr,
    ValidationError,
)

from pushpull.errors import Problem, SpecError, clip
from pushpull.escaping import printable, text_problem
from pushpull.parameters import as_dict
from pushpull.runtime.neighbors import choose
from pushpull.spec.reading import size_text

#: Bytes per robot per trial of a step's working arrays: positions, velocities, states,
#: noise, each behaviour's output and the percepts' per-robot parts.
PER_ROBOT = 2048
#: Bytes per entry of the dense [B, N, N] neighbour arrays (offsets, distances, sight, and
#: the temporaries that build them).
DENSE_ENTRY = 64
#: Bytes per neighbour pair in the KD-tree form's lists (indices, offsets, distances).
PAIR = 64
#: Bytes per robot per recorded step per trial (position and state).
TRACE_ENTRY = 24
#: Bytes per robot per step of trace.csv, held whole as text and then as bytes.
CSV_ENTRY = 120
#: Bytes per trial of an experiment's rows when they are sorted and reported.
ROW = 2048
#: The share of free memory a run may plan to use.
HEADROOM = 0.8
#: Parameter names that are how far a behaviour or trigger looks (m).
REACH = ("sphere", "radius", "range", "distance")
#: Integer parameter names of a stateful trigger or behaviour that are a window of steps it
#: keeps a history over (as `moved_less.steps`).
WINDOW = ("steps", "window", "history")
#: Bytes per step of such a window per robot per trial (a position: two float64) ...
HISTORY_ENTRY = 16
#: ... and per step of the window whatever the team (the step each slot holds).
HISTORY_SLOT = 8
#: Bytes per robot per step of a trace read back and drawn: positions, states, the reader's
#: bookkeeping, and the colour of every robot at every step that the figures and animations
#: hold (as names and as RGBA).
TRACE_READ_ENTRY = 160
#: Bytes per recorded robot per step per term of vectors read back (read as float32, kept as
#: float64).
VECTOR_READ_ENTRY = 48
#: Bytes per line, patch or legend entry a figure or animation draws (a matplotlib Line2D with
#: its path measures about 11 kB).
ARTIST = 12_000


class TooBig(SpecError):
    """A run that would not fit in memory; the message gives the estimate and what is free."""


@dataclass
class Estimate:
    """The memory a run needs, in bytes, in parts.

    `where` locates a part in the user's files (the parameter that sizes it) and `hints` says
    how to make it smaller; `admit` names the location and hint of the largest part that has
    them.
    """

    parts: dict[str, int] = field(default_factory=dict)
    where: dict[str, Problem] = field(default_factory=dict)
    hints: dict[str, str] = field(default_factory=dict)

    @property
    def total(self) -> int:
        return sum(self.parts.values())

    def text(self) -> str:
        parts = ", ".join(f"{k} {size_text(v)}" for k, v in self.parts.items() if v)
        return f"about {size_text(self.total)} ({parts})"


def free_memory() -> int | None:
    """The memory this process may still use: MemAvailable, or less under a cgroup limit or
    an address-space limit (`ulimit -v`)."""
    free: int | None = None
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    free = int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        try:
            free = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            free = None
    for limit_file, used_file in (
        ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
        (
            "/sys/fs/cgroup/memory/memory.limit_in_bytes",
            "/sys/fs/cgroup/memory/memory.usage_in_bytes",
        ),
    ):
        try:
            limit = Path(limit_file).read_text().strip()
            used = int(Path(used_file).read_text().strip())
        except (OSError, ValueError):
            continue
        if limit.isdigit() and int(limit) < 2**60:
            room = max(int(limit) - used, 0)
            free = room if free is None else min(free, room)
        break
    space = _address_room()
    if space is not None:
        free = space if free is None else min(free, space)
    return free


def _address_room() -> int | None:
    """The address space this process may still map under its RLIMIT_AS (`ulimit -v`), or
    None without such a limit."""
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft == resource.RLIM_INFINITY or soft < 0:
            return None
        with open("/proc/self/statm") as fh:
            mapped = int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (ImportError, OSError, ValueError, IndexError, AttributeError):
        return None
    return max(int(soft) - mapped, 0)


def _reach(scenario) -> float:
    """The farthest any of the team's behaviours or triggers looks (m); the arena's diagonal
    when one looks without limit."""
    a = scenario.spec.arena
    diagonal = math.hypot(a.width, a.height)
    far = 0.0
    for mission in scenario.missions.values():
        for asm in mission.assemblages.values():
            for term in asm.terms:
                for name, value in as_dict(term.params).items():
                    if name in REACH and isinstance(value, int | float):
                        far = max(far, float(value))
    return min(far, diagonal) if far > 0 else diagonal


def _crowding(scenario) -> float:
    """Robots per square metre where they start most densely (at least one per arena)."""
    spec = scenario.spec
    area = spec.arena.width * spec.arena.height
    n = sum(rs.count for rs in spec.team.values())
    densest = n / area
    per_region: dict[str, int] = {}
    for rs in spec.team.values():
        if rs.placement.uniform_in in spec.regions:
            per_region[rs.placement.uniform_in] = (
                per_region.get(rs.placement.uniform_in, 0) + rs.count
            )
        elif rs.placement.at is not None and len(rs.placement.at) == 1 and rs.count > 1:
            spread = math.pi * max(rs.placement.jitter, 0.5) ** 2
            densest = max(densest, rs.count / spread)
    for name, count in per_region.items():
        r = spec.regions[name].radius
        densest = max(densest, count / (math.pi * r * r))
    return densest


def estimate_run(
    scenario, batch: int, steps: int, record: bool = False, csv: bool = False
) -> Estimate:
    """The memory of `batch` trials of `scenario` run together for `steps` steps."""
    n = sum(rs.count for rs in scenario.spec.team.values())
    est = Estimate()
    est.parts["robots"] = PER_ROBOT * n * batch
    if choose(n, batch) == "dense":
        est.parts["neighbours"] = DENSE_ENTRY * batch * n * n
    else:
        reach = _reach(scenario)
        near = min(n, max(16.0, _crowding(scenario) * math.pi * reach * reach))
        est.parts["neighbour pairs"] = int(PAIR * batch * n * near)
    if record:
        est.parts["trace"] = TRACE_ENTRY * (steps + 1) * n * batch
    if csv:
        est.parts["trace.csv"] = CSV_ENTRY * (steps + 1) * n
    for name, size, where in _histories(scenario, batch):
        part = f"{name} history"
        if size > est.parts.get(part, -1):
            est.where[part] = where
            est.hints[part] = f"A shorter window ({name}) keeps less"
        est.parts[part] = est.parts.get(part, 0) + size
    return est


def _histories(scenario, batch: int) -> list[tuple[str, int, Problem]]:
    """(what, bytes, the parameter's location) of every window of steps that a stateful
    trigger or behaviour of the team keeps: `WINDOW` steps of its robots' positions in every
    trial (HISTORY_ENTRY each), and a slot index per step (HISTORY_SLOT)."""
    from pushpull.spec.models import Origin
    from pushpull.spec.registry import default_registry

    registry = default_registry()
    out: list[tuple[str, int, Problem]] = []

    def windows(kind: str, name: str, params, robots: int, origin: Origin) -> None:
        try:
            cls = registry.get(kind, name).obj
        except (LookupError, SpecError, AttributeError):
            return  # validation names what is unknown
        if getattr(cls, "stateful", False) is not True or params is None:
            return
        for key, value in as_dict(params).items():
            if key in WINDOW and isinstance(value, int) and not isinstance(value, bool):
                size = max(value, 0) * (HISTORY_ENTRY * batch * robots + HISTORY_SLOT)
                where = origin.problem("", (key,))
                out.append((f"{name}.{key}", size, where))

    def triggers(node, robots: int, seen: set[int]) -> None:
        if id(node) in seen:
            return
        seen.add(id(node))
        if node.params is None:
            for child in node.children:
                triggers(child, robots, seen)
            return
        where = Origin(node.origin.doc, (*node.origin.path, node.name))
        windows("trigger", node.name, node.params, robots, where)

    spec = scenario.spec
    for role, rs in spec.team.items():
        mission = scenario.missions.get(role)
        if mission is None:
            continue
        flat = mission.flat()
        seen: set[int] = set()
        for ft in flat.transitions:
            triggers(ft.node, rs.count, seen)
        assemblages = {}
        for fs in flat.states.values():
            name = fs.mission.spec.states[fs.local].assemblage
            if name is not None and name in fs.mission.assemblages:
                asm = fs.mission.assemblages[name]
                assemblages[id(asm)] = asm
        for asm in assemblages.values():
            for term in asm.terms:
                where = Origin(term.origin.doc, (*term.origin.path, "params"))
                windows("behavior", term.use.behavior, term.params, rs.count, where)
    stop = getattr(scenario, "stop_when", None)
    if stop is not None:
        triggers(stop, sum(rs.count for rs in spec.team.values()), set())
    return out


def estimate_trace(
    entries: int, text_bytes: int = 0, vector_entries: int = 0, lines: int = 0
) -> Estimate:
    """The memory of a trace read back and drawn: `entries` robot-steps, the file's text held
    while it is read, `vector_entries` recorded robot-steps-terms, and `lines` drawn paths."""
    est = Estimate()
    est.parts["file"] = text_bytes
    est.parts["trace"] = TRACE_READ_ENTRY * entries
    if vector_entries:
        est.parts["vectors"] = VECTOR_READ_ENTRY * vector_entries
    if lines:
        est.parts["lines drawn"] = ARTIST * lines
    return est


def figure_lines(trace, paths: bool = True) -> int:
    """The artists a figure of `trace` draws: a line per stretch of a robot in one state
    (`paths`), a start and an end marker and a timeline row per robot, a legend entry per
    state, a patch and a label per region, a patch per obstacle."""
    world = trace.world
    states = sum(len(v) for v in world["states"].values())
    fixed = states + 2 * len(world["regions"]) + len(world["obstacles"])
    return fixed + (trace.stretches() + 3 * trace.n_agents if paths else 0)


def admit_figure(trace, out, paths: bool = True) -> None:
    """Refuse (TooBig, at the figure's file) a figure of more artists than memory holds."""
    lines = figure_lines(trace, paths)
    admit(
        estimate_trace(0, lines=lines),
        Problem(str(out), 0, 0, ""),
        f"drawing {lines:,} lines and patches",
        "Leave out --trails, or draw a shorter or smaller run.",
    )


def admit(est: Estimate, where: Problem, what: str, hint: str, free: int | None = None) -> None:
    """Refuse (TooBig, located at `where`) a run whose estimate does not fit in free memory."""
    free = free_memory() if free is None else free
    if free is None or est.total <= HEADROOM * free:
        return
    largest = max(est.parts, key=lambda k: est.parts[k], default="")
    if largest in est.where:  # the parameter that sizes the largest part
        where = est.where[largest]
        hint = f"{est.hints[largest]}. {hint}" if largest in est.hints else hint
    raise TooBig(
        [
            Problem(
                where.file,
                where.line,
                where.col,
                f"{what} needs {est.text()} of memory; this machine has {size_text(free)} free. "
                + hint,
            )
        ]
    )


# --- what a run's files may claim ----------------------------------------------------------------
# `trace plot|animate|compare` read files a user was sent: nothing they claim is taken on trust.
# The `world` block of summary.json, of an MCAP recording and of an exported script's
# pushpull_run.json is checked whole by one schema (`check_world`); every string of what is
# read by `escaping.text_problem` and every number for being finite (`check_values`).

#: The farthest from the origin (m) a coordinate, a size or a radius in a run's files may be:
#: far beyond any arena, and small enough that every view's arithmetic stays finite.
COORD_LIMIT = 1e9
#: The seconds a step may stand for (as the scenario's `motion.step_seconds`).
MAX_STEP_SECONDS = 3600.0
#: What to do about a file that is not as a run writes it.
REWRITE = "write the run again with this version of 'pushpull mission run --out DIR'"


def refused(file: str, message: str, line: int = 1, col: int | None = None) -> SpecError:
    """The one located error of a file that claims what it cannot hold (at `line`, or 0 where
    the file has no lines to speak of, as a binary file)."""
    return SpecError([Problem(file, line, (1 if line else 0) if col is None else col, message)])


def json_path(parts: tuple | list) -> str:
    """`world.roles.mark[1]`: where a value lies in a JSON document, fit to print."""
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            name = clip(printable(str(p)), 40)
            out += name if not out else f".{name}"
    return out or "the document"


def check_values(value: Any, file: str, where: tuple = (), line: int = 1) -> None:
    """Refuse (one located error naming the value's path) any string or key of `value` that
    `text_problem` refuses, and any number that is not finite; `value` is JSON data."""
    stack: list[tuple[tuple, Any]] = [(where, value)]
    while stack:
        path, v = stack.pop()
        if isinstance(v, str):
            why = text_problem(v)
            if why:
                raise refused(file, f"{json_path(path)} {why}", line)
        elif isinstance(v, float):
            if not math.isfinite(v):
                raise refused(file, f"{json_path(path)} is {v}, not a finite number", line)
        elif isinstance(v, dict):
            for k, item in v.items():
                why = text_problem(k) if isinstance(k, str) else "is not text"
                if why:
                    raise refused(file, f"a key of {json_path(path)} {why}", line)
                stack.append(((*path, k), item))
        elif isinstance(v, list | tuple):
            stack.extend(((*path, k), item) for k, item in enumerate(v))


def parse_json(text: str | bytes, file: str, what: str, line: int = 0) -> Any:
    """JSON text held inside a file (an MCAP record, an .npz array), refused as `load_json`
    refuses a file; at `line` 0, the text having no line of the file's own."""
    try:
        return json.loads(text)
    except RecursionError:
        raise refused(file, f"{what} is not JSON we can read: it nests too deeply", line) from None
    except (ValueError, TypeError) as exc:  # JSONDecodeError, a number too long, bad UTF-8
        raise refused(file, f"{what} is not JSON ({clip(str(exc), 120)})", line) from None


Num = StrictFloat  # an int or a float, never a bool (finite: allow_inf_nan=False)
Coord = Annotated[StrictFloat, Field(ge=-COORD_LIMIT, le=COORD_LIMIT)]
Count = Annotated[StrictInt, Field(ge=0)]


class _Schema(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class _Circle(_Schema):
    center: tuple[Coord, Coord]
    radius: Annotated[StrictFloat, Field(ge=0, le=COORD_LIMIT)]


class _Transition(_Schema):
    from_: StrictStr = Field(alias="from")
    to: StrictStr
    trigger: StrictStr


class _Graph(_Schema):
    kind: Literal["mission"]
    role: StrictStr
    initial: StrictStr
    description: StrictStr | None = None
    file: StrictStr = ""
    clusters: dict[StrictStr, StrictStr | None] = {}


class _Node(_Schema):
    id: StrictStr
    assemblage: StrictStr | None
    description: StrictStr | None
    behaviors: list[tuple[StrictStr, Num]]
    runs: StrictStr | None
    state: StrictStr
    urges: StrictBool
    final: StrictBool
    initial: StrictBool
    cluster: StrictStr
    path: StrictStr


class _Edge(_Schema):
    source: StrictStr
    target: StrictStr
    kind: Literal["transition", "enter"]
    triggers: list[StrictStr]
    transitions: list[Count]
    priorities: list[Count]
    watches: list[tuple[StrictStr, StrictStr]]
    label: StrictStr


class _Fsa(_Schema):
    graph: _Graph
    nodes: list[_Node]
    edges: list[_Edge]


class _World(_Schema):
    bounds: tuple[Coord, Coord, Coord, Coord]
    regions: dict[StrictStr, _Circle]
    obstacles: list[_Circle]
    roles: dict[StrictStr, tuple[Count, Count]]
    states: dict[StrictStr, Annotated[list[StrictStr], Field(min_length=1)]]
    fsa: dict[StrictStr, _Fsa] | None = None
    step_seconds: Annotated[StrictFloat, Field(gt=0, le=MAX_STEP_SECONDS)] | None = None
    transitions: dict[StrictStr, list[_Transition]] | None = None


def schema_error(exc: ValidationError, where: tuple) -> str:
    """The first of a schema's errors, at its path below `where`."""
    first = exc.errors(include_url=False)[0]
    loc = (*where, *first["loc"])
    more = exc.error_count() - 1
    return f"{json_path(loc)}: {first['msg']}" + (f" (and {more:,} more)" if more > 0 else "")


def check_world(world: Any, file: str, where: tuple = ("world",), line: int = 1) -> dict:
    """The `world` block of a run's files, checked whole (see the module's docstring); one
    located error for anything it does not hold as a run writes it."""
    if not isinstance(world, dict):
        raise refused(
            file,
            "no 'world' block with bounds, regions, obstacles, roles, states; " + REWRITE,
            line,
        )
    need = ("bounds", "regions", "obstacles", "roles", "states")
    missing = [k for k in need if k not in world]
    if missing:
        raise refused(
            file, f"no 'world' block with {', '.join(need)} (no {missing[0]}); {REWRITE}", line
        )
    check_values(world, file, where, line)
    try:
        m = _World.model_validate(world)
    except ValidationError as exc:
        raise refused(file, f"{schema_error(exc, where)}; {REWRITE}", line) from None

    def bad(message: str) -> SpecError:
        return refused(file, f"{json_path(where)}.{message}", line)

    x0, y0, x1, y1 = m.bounds
    if not (x0 < x1 and y0 < y1):
        raise bad("bounds must be x0, y0, x1, y1 with x0 < x1 and y0 < y1")
    end = 0
    for role, (a, b) in m.roles.items():
        if a != end or b < a:
            raise bad(
                f"roles.{json_path([role])} is [{a}, {b}]: each role's robots are "
                f"[start, stop] from where the role before it stops ({end})"
            )
        end = b
    if not end:
        raise bad("roles has no robots")
    if list(m.states) != list(m.roles):
        raise bad("states must name the roles of 'roles', in their order")
    for role, names in m.states.items():
        if len(set(names)) != len(names):
            raise bad(f"states.{json_path([role])} names a state twice")
    for role, table in (m.transitions or {}).items():
        if role not in m.roles:
            raise bad(f"transitions names the role '{json_path([role])}', not one of 'roles'")
        for k, t in enumerate(table):
            if t.from_ not in m.states[role] or t.to not in m.states[role]:
                raise bad(f"transitions.{json_path([role, k])} is not between states of {role}")
    for role, fsa in (m.fsa or {}).items():
        _check_fsa(role, fsa, m, bad)
    return {k: world[k] for k in _World.model_fields if k in world}


def _check_fsa(role: str, fsa: _Fsa, m: _World, bad) -> None:
    """Every node an edge, a cluster or the initial state names is a node of the graph."""
    at = f"fsa.{json_path([role])}"
    if role not in m.roles:
        raise bad(f"{at} is the diagram of a role not in 'roles'")
    ids = [n.id for n in fsa.nodes]
    known = set(ids)
    if len(known) != len(ids):
        raise bad(f"{at}.nodes holds a node twice")
    if fsa.graph.initial not in known:
        raise bad(f"{at}.graph.initial is not one of its nodes")
    if not set(fsa.graph.clusters) <= known or any(
        n.cluster and n.cluster not in known for n in fsa.nodes
    ):
        raise bad(f"{at} names a cluster that is not one of its nodes")
    for k, e in enumerate(fsa.edges):
        if e.source not in known or e.target not in known:
            raise bad(f"{at}.edges[{k}] joins a node that is not one of its nodes")
        if not len(e.triggers) == len(e.transitions) == len(e.priorities):
            raise bad(f"{at}.edges[{k}] must list as many transitions and priorities as triggers")


def n_agents(world: dict[str, Any]) -> int:
    """The robots of a checked world: where its last role stops."""
    return max((b for _, b in world["roles"].values()), default=0)


def agent_roles(world: dict[str, Any]) -> list[str]:
    """The role of each robot of a checked world, by robot index."""
    roles = [""] * n_agents(world)
    for role, (a, b) in world["roles"].items():
        roles[a:b] = [role] * (b - a)
    return roles


__all__ = [
    "COORD_LIMIT",
    "Estimate",
    "TooBig",
    "admit",
    "admit_figure",
    "agent_roles",
    "check_values",
    "check_world",
    "estimate_run",
    "estimate_trace",
    "free_memory",
    "json_path",
    "n_agents",
    "parse_json",
    "refused",
    "schema_error",
]
