"""The FSA of a mission, or of a whole team, as a networkx graph with readable trigger labels.

A mission graph has one node per state (with its assemblage, behaviours and gains) and one edge
per pair of states joined by a transition, labelled with the trigger in the words of
`Trigger.describe()`. Several transitions between the same two states share one edge: their
triggers are listed on it, one per line. Where a state has more than one way out, the first
matching transition in file order wins, so each line is prefixed with its priority, "(1) ...".

A team graph joins every role's mission graph (nodes named "role.state") and adds "watch" edges
from another role's watched state to the source state of each transition whose trigger watches it
(`Trigger.watches()`, e.g. a shill's `role_state` trigger on the pusher's PushToGoal).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import networkx as nx
from pydantic import BaseModel

from pushpull.registry import Registry, default_registry
from pushpull.spec import Mission, Scenario, TriggerNode
from pushpull.triggers import Combined, Trigger

if TYPE_CHECKING:
    from pushpull.compile import Team


class _Parameters(Trigger):
    """Stands in for a trigger whose `describe()` needs a world: shows `name(param=value)`."""

    def __init__(self, name: str, params: BaseModel):
        self.name = name
        self.params = params

    def describe(self) -> str:
        shown = self.params.model_dump(exclude_defaults=True)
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
    trig = cls.__new__(cls)
    trig.params = node.params
    try:
        trig.describe()
        trig.watches()
    except (AttributeError, TypeError, ValueError, KeyError, IndexError):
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
    triggers: list[Trigger] | None = None,
) -> nx.DiGraph:
    """The mission's FSA: states as nodes, transitions as edges labelled with their trigger.

    `triggers` are the mission's compiled triggers (one per transition, from a compiled team);
    without them the labels and watches come from the parsed trigger tree.

    Graph attributes: kind ("mission"), role, initial, description, file.
    Node attributes: state, assemblage, description, urges, final, initial, behaviors (a list of
    (label, gain) in assemblage order).
    Edge attributes: triggers (texts, file order), transitions (indices into the mission's
    transitions), priorities (1 = tried first among the source state's transitions), label (the
    lines drawn on the edge), watches ((role, state) pairs the triggers depend on).
    """
    registry = registry or default_registry()
    spec = mission.spec
    if triggers is None:
        triggers = [unbound_trigger(node, registry) for node in mission.triggers]
    g = nx.DiGraph(
        kind="mission",
        role=spec.role,
        initial=spec.initial,
        description=spec.description,
        file=str(mission.file),
    )
    for name, st in spec.states.items():
        asm = mission.assemblages[st.assemblage]
        g.add_node(
            name,
            state=name,
            assemblage=st.assemblage,
            description=st.description or asm.spec.description,
            urges=st.urges,
            final=st.final,
            initial=name == spec.initial,
            behaviors=[(t.use.label or t.use.behavior, t.use.gain) for t in asm.terms],
        )
    leaving: dict[str, int] = {}
    for t in spec.transitions:
        leaving[t.from_] = leaving.get(t.from_, 0) + 1
    rank: dict[str, int] = {}
    for i, (t, trig) in enumerate(zip(spec.transitions, triggers, strict=True)):
        rank[t.from_] = rank.get(t.from_, 0) + 1
        text = trig.describe()
        if not g.has_edge(t.from_, t.to):
            g.add_edge(t.from_, t.to, triggers=[], transitions=[], priorities=[], watches=[])
        e = g.edges[t.from_, t.to]
        e["triggers"].append(text)
        e["transitions"].append(i)
        e["priorities"].append(rank[t.from_])
        e["watches"].extend(w for w in trig.watches() if w not in e["watches"])
    for u, _, e in g.edges(data=True):
        numbered = leaving[u] > 1
        e["label"] = "\n".join(
            f"({p}) {s}" if numbered else s
            for p, s in zip(e["priorities"], e["triggers"], strict=True)
        )
    return g


def graph_data(g: nx.DiGraph) -> dict[str, Any]:
    """A mission or team graph as JSON data: graph, nodes and edges with their attributes
    (pairs as lists, as JSON reads them back)."""
    import json

    data = {
        "graph": dict(g.graph),
        "nodes": [{"id": n, **a} for n, a in g.nodes(data=True)],
        "edges": [{"source": u, "target": v, **a} for u, v, a in g.edges(data=True)],
    }
    return json.loads(json.dumps(data))


def graph_from_data(data: dict[str, Any]) -> nx.DiGraph:
    """The graph `graph_data` described (pairs read back from JSON lists become tuples)."""
    g = nx.DiGraph(**data["graph"])
    for n in data["nodes"]:
        attrs = {k: v for k, v in n.items() if k != "id"}
        if "behaviors" in attrs:
            attrs["behaviors"] = [tuple(b) for b in attrs["behaviors"]]
        g.add_node(n["id"], **attrs)
    for e in data["edges"]:
        attrs = {k: v for k, v in e.items() if k not in ("source", "target")}
        if "watches" in attrs:
            attrs["watches"] = [tuple(w) for w in attrs["watches"]]
        g.add_edge(e["source"], e["target"], **attrs)
    return g


def team_graph(
    scenario: Scenario, registry: Registry | None = None, team: Team | None = None
) -> nx.DiGraph:
    """Every role's FSA in one graph (nodes "role.state"), with the cross-role watch edges.

    The scenario is compiled (unless `team` is given) so that every reference between roles is
    checked, and the labels come from the bound triggers. Edges carry kind "transition" (with the
    attributes of `mission_graph`) or "watch" (from another role's watched state to the source state of the
    watching transitions, listed in `transitions` as (source, target) node pairs).

    Graph attributes: kind ("team"), name, roles (in team order), initial ({role: node}).
    """
    from pushpull.compile import compile_team

    registry = registry or default_registry()
    team = team or compile_team(scenario, registry)
    g = nx.DiGraph(kind="team", name=scenario.spec.name, roles=[], initial={})
    parts: dict[str, nx.DiGraph] = {}
    for role in team.roles:
        sub = mission_graph(role.mission, registry, [t.trigger for t in role.transitions])
        parts[role.name] = sub
        g.graph["roles"].append(role.name)
        g.graph["initial"][role.name] = f"{role.name}.{sub.graph['initial']}"
        for n, data in sub.nodes(data=True):
            g.add_node(f"{role.name}.{n}", role=role.name, **data)
        for u, v, data in sub.edges(data=True):
            g.add_edge(f"{role.name}.{u}", f"{role.name}.{v}", kind="transition", **data)
    for role, sub in parts.items():
        for u, v, data in sub.edges(data=True):
            for wrole, wstate in data["watches"]:
                src, dst = f"{wrole}.{wstate}", f"{role}.{u}"
                if wrole == role or src not in g:
                    continue
                if not g.has_edge(src, dst):
                    g.add_edge(src, dst, kind="watch", transitions=[])
                g.edges[src, dst]["transitions"].append((f"{role}.{u}", f"{role}.{v}"))
    return g
