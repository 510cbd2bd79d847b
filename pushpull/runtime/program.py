"""A compiled team as plain data (numbers, strings, lists, dicts) and back.

`program_data(team)` writes what the runtime needs: the world, each role's tables, each bound
behaviour and trigger as its class (`module:qualname`) and its parameters' values, and the
motion rule. `load_program(data)` rebuilds the same Team with nothing but numpy and the
classes' own modules: no pydantic, no loaders, no registry. An exported Robotarium script
carries such data and those modules (`pushpull.runtime.bundle`), so it runs pushpull's own code.
"""

from __future__ import annotations

import importlib
import math
from typing import Any

import numpy as np

from pushpull.errors import PushpullError
from pushpull.parameters import as_dict
from pushpull.runtime.team import CompiledAssemblage, CompiledRole, CompiledTransition, Motion, Team
from pushpull.triggers import Combined, InScope, StateTable, Trigger
from pushpull.world import Region, World

#: The version of the layout below; `load_program` refuses another.
FORMAT = 1
#: How a parameter's tuple is written (JSON has lists only), so that it comes back a tuple.
TUPLE = "__tuple__"


class NotPlainData(PushpullError, ValueError):
    """A parameter's value that plain data cannot hold (an enum member, a set, an array...)."""

    def __init__(self, field: str, value: Any):
        self.field = field
        self.value = value
        super().__init__(f"parameter {field!r} holds {type(value).__name__} {value!r}")


def _encode(value: Any, field: str) -> Any:
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, tuple):
        return {TUPLE: [_encode(v, field) for v in value]}
    if isinstance(value, list):
        return [_encode(v, field) for v in value]
    if isinstance(value, dict) and all(isinstance(k, str) for k in value):
        return {k: _encode(v, field) for k, v in value.items()}
    raise NotPlainData(field, value)


def _decode(value: Any) -> Any:
    if isinstance(value, list):
        return [_decode(v) for v in value]
    if isinstance(value, dict):
        if list(value) == [TUPLE]:
            return tuple(_decode(v) for v in value[TUPLE])
        return {k: _decode(v) for k, v in value.items()}
    return value


def params_data(params: Any) -> dict[str, Any]:
    """A behaviour's or trigger's parameter values as plain data (raises NotPlainData)."""
    return {k: _encode(v, k) for k, v in as_dict(params).items()}


def class_path(cls: type) -> str:
    """`module:qualname`, how the data names a class."""
    return f"{cls.__module__}:{cls.__qualname__}"


def find_class(path: str) -> type:
    """The class a `module:qualname` names."""
    module, _, name = path.partition(":")
    obj: Any = importlib.import_module(module)
    for part in name.split("."):
        obj = getattr(obj, part)
    return obj  # type: ignore[no-any-return]


def _agents(sl: slice) -> list[int]:
    return [sl.start, sl.stop]


def _trigger_data(trig: Trigger) -> dict[str, Any]:
    if isinstance(trig, Combined):
        return {"op": trig.op, "n": trig.n, "children": [_trigger_data(c) for c in trig.children]}
    if isinstance(trig, InScope):
        return {
            "in_scope": trig.scope.tolist(),
            "agents": _agents(trig.agents),
            "inner": _trigger_data(trig.inner),
        }
    return {
        "class": class_path(type(trig)),
        "params": params_data(trig.params),
        "agents": _agents(trig.agents),
        "first_draw": trig.first_draw,
    }


def program_data(team: Team) -> dict[str, Any]:
    """The team as plain data (see `load_program`)."""
    world = team.world
    table = team.states
    return {
        "format": FORMAT,
        "world": {
            "bounds": [float(v) for v in world.bounds],
            "regions": {
                k: {"center": r.center.tolist(), "radius": float(r.radius)}
                for k, r in world.regions.items()
            },
            "obstacle_centers": world.obstacle_centers.tolist(),
            "obstacle_radii": world.obstacle_radii.tolist(),
            "roles": {k: _agents(v) for k, v in world.roles.items()},
            "attributes": {
                k: [None if math.isnan(v) else float(v) for v in vals.tolist()]
                for k, vals in world.attributes.items()
            },
        },
        "state_table": {"ids": table.ids, "groups": table.groups},
        "state_names": list(team.state_names),
        "urges": team.urges.tolist(),
        "roles": [
            {
                "name": role.name,
                "agents": _agents(role.agents),
                "state_names": list(role.state_names),
                "first_state": role.first_state,
                "initial": role.initial,
                "assemblage_of_state": role.assemblage_of_state.tolist(),
                "assemblages": [
                    {
                        "name": a.name,
                        "labels": list(a.labels),
                        "terms": [
                            {
                                "class": class_path(type(b)),
                                "gain": g,
                                "params": params_data(b.params),
                                "agents": _agents(b.agents),
                            }
                            for g, b in zip(a.gains, a.behaviors, strict=True)
                        ],
                    }
                    for a in role.assemblages
                ],
                "transitions": [
                    {"source": t.source, "target": t.target, "trigger": _trigger_data(t.trigger)}
                    for t in role.transitions
                ],
            }
            for role in team.roles
        ],
        "stop_when": None if team.stop_when is None else _trigger_data(team.stop_when),
        "measure": {
            "agents": _agents(team.measure_agents),
            "region": next(k for k, r in world.regions.items() if r is team.measure_region),
        },
        "motion": {
            "speed": team.motion.speed,
            "max_speed": team.motion.max_speed,
            "mode": team.motion.mode,
            "updates": team.motion.updates,
        },
        "draws": team.draws,
    }


def _params(cls: type, values: dict[str, Any]) -> Any:
    return cls.Params(**{k: _decode(v) for k, v in values.items()})  # type: ignore[attr-defined]


def _make_trigger(data: dict, world: World, table: StateTable) -> Trigger:
    if "op" in data:
        kids = [_make_trigger(c, world, table) for c in data["children"]]
        return Combined(data["op"], kids, data["n"])
    if "in_scope" in data:
        inner = _make_trigger(data["inner"], world, table)
        return InScope(inner, np.array(data["in_scope"], dtype=np.int64), slice(*data["agents"]))
    cls = find_class(data["class"])
    trig = cls(_params(cls, data["params"]), world, slice(*data["agents"]), table)
    trig.first_draw = data["first_draw"]
    return trig  # type: ignore[no-any-return]


def load_program(data: dict[str, Any]) -> Team:
    """The Team `program_data` wrote."""
    if data.get("format") != FORMAT:
        raise ValueError(f"a program of format {data.get('format')!r}; this reads {FORMAT}")
    w = data["world"]
    world = World(
        bounds=tuple(w["bounds"]),  # type: ignore[arg-type]
        regions={
            k: Region(np.asarray(r["center"], float), float(r["radius"]))
            for k, r in w["regions"].items()
        },
        obstacle_centers=np.array(w["obstacle_centers"], float).reshape(-1, 2),
        obstacle_radii=np.array(w["obstacle_radii"], float),
        roles={k: slice(*v) for k, v in w["roles"].items()},
        attributes={
            k: np.array([np.nan if v is None else v for v in vals], float)
            for k, vals in w["attributes"].items()
        },
    )
    table = StateTable(data["state_table"]["ids"], data["state_table"]["groups"])
    roles = []
    for r in data["roles"]:
        assemblages = []
        for a in r["assemblages"]:
            gains, behaviors = [], []
            for t in a["terms"]:
                cls = find_class(t["class"])
                behaviors.append(cls(_params(cls, t["params"]), world, slice(*t["agents"])))
                gains.append(t["gain"])
            assemblages.append(CompiledAssemblage(a["name"], gains, behaviors, a["labels"]))
        roles.append(
            CompiledRole(
                name=r["name"],
                agents=slice(*r["agents"]),
                mission=None,
                state_names=r["state_names"],
                first_state=r["first_state"],
                initial=r["initial"],
                assemblages=assemblages,
                assemblage_of_state=np.array(r["assemblage_of_state"], dtype=np.int64),
                transitions=[
                    CompiledTransition(
                        t["source"], t["target"], _make_trigger(t["trigger"], world, table)
                    )
                    for t in r["transitions"]
                ],
            )
        )
    stop = data["stop_when"]
    return Team(
        world=world,
        roles=roles,
        state_names=data["state_names"],
        urges=np.array(data["urges"], dtype=bool),
        stop_when=None if stop is None else _make_trigger(stop, world, table),
        measure_agents=slice(*data["measure"]["agents"]),
        measure_region=world.regions[data["measure"]["region"]],
        motion=Motion(**data["motion"]),
        draws=data["draws"],
        states=table,
    )
