"""The FSA of a mission as a graph: what validation checks and what diagrams draw.

This module sits below both the file formats (`pushpull.spec.models`) and the diagrams
(`pushpull.views.diagram`): it reads loaded missions without importing the module that loads them.

- `reachable_states` follows the transitions from the initial state: validation reports the
  states it does not reach (a plain search, so that validating needs no networkx).
- `flatten` turns a mission whose states run sub-missions into the one flat machine the runtime
  executes: a state `Patrol` running `patrol.yaml` becomes the states `Patrol/GoA`,
  `Patrol/GoB`, ... Entering `Patrol` enters the sub-mission's initial state; a transition from
  `Patrol` leaves from every state inside it, and is tried before the sub-mission's own; a
  transition into a sub-mission's exit state (one of its final states named in the parent's
  `exits`) goes to the parent state that `exits` maps it to.
- `mission_graph` is the labelled graph diagrams draw: one node per state (a state running a
  sub-mission is a node too, with the sub-mission's states in a cluster named after it).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pushpull.parameters import given
from pushpull.spec.registry import Registry, default_registry
from pushpull.triggers import Combined, Trigger

if TYPE_CHECKING:
    import networkx as nx

    from pushpull.spec.models import Mission, TriggerNode

SEP = "/"  # between a state running a sub-mission and the sub-mission's states


def reachable_states(start: str, edges: Iterable[tuple[str, str]]) -> set[str]:
    """The states reachable from `start` (itself included) along (source, target) `edges`."""
    after: dict[str, list[str]] = {}
    for u, v in edges:
        after.setdefault(u, []).append(v)
    seen, todo = {start}, [start]
    while todo:
        for v in after.get(todo.pop(), ()):
            if v not in seen:
                seen.add(v)
                todo.append(v)
    return seen


# --- flattening --------------------------------------------------------------------------------
@dataclass
class FlatState:
    """A state of the flat machine."""

    name: str  # "Patrol/GoA"
    mission: Mission  # the mission file that defines it (its assemblage library)
    local: str  # its name in that file ("GoA")
    cluster: tuple[str, ...]  # the states running sub-missions it lies in (("Patrol",))


@dataclass
class FlatTransition:
    """A transition of the flat machine, from one of the file's transitions."""

    source: str
    target: str
    node: TriggerNode  # the parsed trigger (shared by every expansion of one transition)
    depth: int  # 0 for the top mission's transitions; outer ones are tried first
    scope: tuple[str, ...]  # flat states whose time counts for `after` (empty: the source's)


@dataclass
class Flat:
    states: dict[str, FlatState]
    initial: str
    transitions: list[FlatTransition]
    groups: dict[str, list[str]]  # a state running a sub-mission -> the flat states inside it


def flatten(mission: Mission) -> Flat:
    """The flat machine of a mission (the mission itself when no state runs a sub-mission)."""
    states: dict[str, FlatState] = {}
    transitions: list[FlatTransition] = []
    groups: dict[str, list[str]] = {}

    def entry(m: Mission, prefix: str, state: str) -> str:
        sub = m.subs.get(state)
        if sub is None:
            return prefix + state
        return entry(sub, f"{prefix}{state}{SEP}", sub.spec.initial)

    def walk(m: Mission, prefix: str, cluster: tuple[str, ...], redirect: dict[str, str]) -> None:
        depth = len(cluster)

        def target(state: str) -> str:
            return redirect[state] if state in redirect else entry(m, prefix, state)

        for name, st in m.spec.states.items():
            sub = m.subs.get(name)
            if sub is None:
                if name not in redirect:
                    states[prefix + name] = FlatState(prefix + name, m, name, cluster)
                continue
            inner = f"{prefix}{name}{SEP}"
            exits = {e: target(to) for e, to in st.exits.items()}
            before = set(states)
            walk(sub, inner, (*cluster, prefix + name), exits)
            groups[prefix + name] = [s for s in states if s not in before]
        for t, node in zip(m.spec.transitions, m.triggers, strict=True):
            if t.from_ in redirect:
                continue  # an exit state is left at once: its transitions never fire
            to = target(t.to)
            if t.from_ in m.subs:
                inside = groups[prefix + t.from_]
                for s in inside:
                    transitions.append(FlatTransition(s, to, node, depth, tuple(inside)))
            else:
                transitions.append(FlatTransition(prefix + t.from_, to, node, depth, ()))

    walk(mission, "", (), {})
    transitions.sort(key=lambda t: t.depth)  # stable: file order within each depth
    return Flat(states, entry(mission, "", mission.spec.initial), transitions, groups)


# --- labelled graphs for diagrams --------------------------------------------------------------
class _Parameters(Trigger):
    """Stands in for a trigger whose `describe()` needs a world: shows `name(param=value)`."""

    def __init__(self, name: str, params: Any):
        self.name = name
        self.params = params

    def describe(self) -> str:
        shown = given(self.params)
        if not shown:
            return self.name
        return f"{self.name}({', '.join(f'{k}={v}' for k, v in shown.items())})"


def unbound_trigger(node: TriggerNode, registry: Registry | None = None) -> Trigger:
    """A trigger object for a parsed trigger, good for `describe()` and `watches()` only.

    Built-in triggers describe themselves from their parameters alone, so an instance that holds
    the parameters but was never bound to a world gives the same text as the compiled trigger.
    A trigger whose `describe()` needs more (or is not written) is shown as `name(params)`.
    """
    registry = registry or default_registry()
    if node.params is None:
        kids = [unbound_trigger(c, registry) for c in node.children]
        return Combined(node.name, kids, 0)
    try:
        cls = registry.get("trigger", node.name).obj
    except KeyError:  # parsed with another registry than the one at hand
        return _Parameters(node.name, node.params)
    if cls.describe is Trigger.describe:
        return _Parameters(node.name, node.params)
    try:  # a plugin's class may fail in any way here: it is then shown by its parameters
        trig = cls.__new__(cls)
        trig.params = node.params
        if not isinstance(trig.describe(), str):
            return _Parameters(node.name, node.params)
        trig.watches()
    except KeyboardInterrupt:
        raise
    except BaseException:  # (a plugin's sys.exit included)
        return _Parameters(node.name, node.params)
    return trig


def describe_trigger(node: TriggerNode, registry: Registry | None = None) -> str:
    """Readable text of a parsed trigger: `urged >= threshold`, `after 50 steps`, ...

    Combinators read as `a or b`, `a and b`, `not (a)`, with parentheses around compound parts:
    `pusher: PushToGoal or (no pusher and after 50 steps)`.
    """
    return unbound_trigger(node, registry).describe()


def mission_graph(
    mission: Mission,
    registry: Registry | None = None,
    triggers: dict[int, Trigger] | list[Trigger] | None = None,
) -> nx.DiGraph:
    """The mission's FSA: states as nodes, transitions as edges labelled with their trigger.

    `triggers` are the mission's compiled triggers (from a compiled team: `CompiledRole.bound`,
    keyed by `id()` of each parsed trigger, or a list with one per top-level transition);
    without them the labels and watches come from the parsed trigger tree.

    A state running a sub-mission is a node (attribute `runs`: the sub-mission's file) that the
    transitions into and out of that state meet, with an unlabelled `enter` edge to the
    sub-mission's initial state; the sub-mission's states are nodes named "State/Inner" whose
    attribute `cluster` names the state they lie in ("" at the top level). A transition into an
    exit state is drawn to the parent state it leads to.

    Graph attributes: kind ("mission"), role, initial, description, file, clusters ({state:
    its sub-mission's file}).
    Node attributes: state, assemblage, description, urges, final, initial, behaviors (a list of
    (label, gain) in assemblage order), cluster, runs, path (the node's name in this graph).
    Edge attributes: triggers (texts, file order), transitions (indices into the transitions of
    the file that holds them), priorities (1 = tried first among the source state's
    transitions), label (the lines drawn on the edge), watches ((role, state) pairs the triggers
    depend on), kind ("transition" or "enter").
    """
    import networkx as nx  # only diagrams and the run's FSA record need it: not validation

    registry = registry or default_registry()
    if isinstance(triggers, list):
        triggers = {id(n): t for n, t in zip(mission.triggers, triggers, strict=True)}
    bound = triggers or {}

    def text_of(node: TriggerNode) -> Trigger:
        return bound.get(id(node)) or unbound_trigger(node, registry)

    spec = mission.spec
    g: nx.DiGraph[str] = nx.DiGraph(
        kind="mission",
        role=spec.role,
        initial=spec.initial,
        description=spec.description,
        file=str(mission.file),
        clusters={},
    )
    _add_mission(g, mission, "", "", {}, text_of)
    g.graph["initial"] = spec.initial
    for u, _, e in g.edges(data=True):
        if e["kind"] == "enter":
            e["label"] = ""
            continue
        numbered = g.nodes[u].get("leaving", 1) > 1
        e["label"] = "\n".join(
            f"({p}) {s}" if numbered else s
            for p, s in zip(e["priorities"], e["triggers"], strict=True)
        )
    for _, data in g.nodes(data=True):
        data.pop("leaving", None)
    return g


def _add_mission(
    g: nx.DiGraph,
    m: Mission,
    prefix: str,
    cluster: str,
    redirect: dict[str, str],
    text_of,
) -> None:
    """Add the states and transitions of `m` (a sub-mission when `prefix` is not empty)."""
    spec = m.spec
    for name, st in spec.states.items():
        if name in redirect:
            continue
        sub = m.subs.get(name)
        node = prefix + name
        common: dict[str, Any] = {
            "state": name,
            "urges": st.urges,
            "final": st.final,
            "initial": name == spec.initial and not prefix,
            "cluster": cluster,
            "path": node,
            "leaving": 0,
        }
        if sub is None:
            assert st.assemblage is not None  # a state runs an assemblage or a sub-mission
            asm = m.assemblages[st.assemblage]
            g.add_node(
                node,
                assemblage=st.assemblage,
                description=st.description or asm.spec.description,
                behaviors=[(t.use.label or t.use.behavior, t.use.gain) for t in asm.terms],
                runs=None,
                **common,
            )
            continue
        g.add_node(
            node,
            assemblage=None,
            description=st.description or sub.spec.description,
            behaviors=[],
            runs=st.mission,
            **common,
        )
        g.graph["clusters"][node] = st.mission
        inner = f"{node}{SEP}"
        exits = {e: _entry_node(m, prefix, to, redirect) for e, to in st.exits.items()}
        _add_mission(g, sub, inner, node, exits, text_of)
        g.add_edge(
            node,
            inner + sub.spec.initial,
            kind="enter",
            triggers=[],
            transitions=[],
            priorities=[],
            watches=[],
        )
    rank: dict[str, int] = {}
    for i, (t, tnode) in enumerate(zip(spec.transitions, m.triggers, strict=True)):
        if t.from_ in redirect:
            continue
        src = prefix + t.from_
        dst = _entry_node(m, prefix, t.to, redirect)
        rank[src] = rank.get(src, 0) + 1
        g.nodes[src]["leaving"] += 1
        trig = text_of(tnode)
        if not g.has_edge(src, dst):
            g.add_edge(
                src, dst, kind="transition", triggers=[], transitions=[], priorities=[], watches=[]
            )
        e = g.edges[src, dst]
        e["triggers"].append(trig.describe())
        e["transitions"].append(i)
        e["priorities"].append(rank[src])
        e["watches"].extend(w for w in trig.watches() if w not in e["watches"])


def _entry_node(m: Mission, prefix: str, state: str, redirect: dict[str, str]) -> str:
    """The node a transition to `state` of `m` is drawn to (a state running a sub-mission is
    a node of its own)."""
    return redirect.get(state, prefix + state)
