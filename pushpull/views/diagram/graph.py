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

from pushpull.spec.fsa import describe_trigger, mission_graph, unbound_trigger
from pushpull.spec.models import Scenario
from pushpull.spec.registry import Registry, default_registry

if TYPE_CHECKING:
    from pushpull.spec.compile import Team


def role_groups(g: nx.DiGraph) -> list[tuple[str | None, list[str]]]:
    """(role, its nodes) per role; one group with role None for a mission graph."""
    if g.graph["kind"] != "team":
        return [(None, list(g.nodes))]
    return [(r, [n for n, d in g.nodes(data=True) if d["role"] == r]) for r in g.graph["roles"]]


def sub_missions(g: nx.DiGraph, nodes: list[str]) -> list[tuple[str, str, list[str]]]:
    """(node, frame title, the nodes inside) for each state among `nodes` running a sub-mission."""
    out = []
    for c in nodes:
        data = g.nodes[c]
        if not data.get("runs"):
            continue
        inner = data["path"] + "/"
        inside = [
            n
            for n in nodes
            if g.nodes[n].get("cluster", "") + "/" == inner
            or g.nodes[n].get("cluster", "").startswith(inner)
        ]
        out.append((c, data["runs"], inside))
    return out


__all__ = ["describe_trigger", "mission_graph", "team_graph", "unbound_trigger"]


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
    g: nx.DiGraph[str] = nx.DiGraph(**data["graph"])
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
    checked, and the labels come from the bound triggers. Edges carry kind "transition" or
    "enter" (with the attributes of `mission_graph`) or "watch" (from another role's watched state to the source state of the
    watching transitions, listed in `transitions` as (source, target) node pairs).

    Graph attributes: kind ("team"), name, roles (in team order), initial ({role: node}).
    """
    from pushpull.spec.compile import compile_team

    registry = registry or default_registry()
    team = team or compile_team(scenario, registry)
    g: nx.DiGraph[str] = nx.DiGraph(kind="team", name=scenario.spec.name, roles=[], initial={})
    parts: dict[str, nx.DiGraph] = {}
    for role in team.roles:
        sub = mission_graph(role.mission, registry, role.bound)
        parts[role.name] = sub
        g.graph["roles"].append(role.name)
        g.graph["initial"][role.name] = f"{role.name}.{sub.graph['initial']}"
        for n, data in sub.nodes(data=True):
            g.add_node(f"{role.name}.{n}", role=role.name, **data)
        for u, v, data in sub.edges(data=True):
            g.add_edge(f"{role.name}.{u}", f"{role.name}.{v}", **data)  # transition or enter
    for name, sub in parts.items():
        for u, v, data in sub.edges(data=True):
            for wrole, wstate in data["watches"]:
                src, dst = f"{wrole}.{wstate}", f"{name}.{u}"
                if wrole == name or src not in g:
                    continue
                if not g.has_edge(src, dst):
                    g.add_edge(src, dst, kind="watch", transitions=[])
                g.edges[src, dst]["transitions"].append((f"{name}.{u}", f"{name}.{v}"))
    return g
