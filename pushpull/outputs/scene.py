"""A run as Foxglove messages: one message per topic per step, for MCAP files and the live view.

The topics (docs/watching.md says which panels show them):

- `/scene` (`foxglove.SceneUpdate`): the arena, regions and obstacles, each robot as a disc in
  its role's and state's colour (the same colours as the figures and animations) with its
  state written beside it, and an arrow for each recorded robot's summed vector.
- `/poses` (`foxglove.PosesInFrame`): every robot's pose, heading along its last move.
- `/robots` (`pushpull.RobotStates`): each robot's role, FSA state and position, and the
  transition that brought it into that state at this step (`null` when it stayed).
- `/vectors` (`pushpull.BehaviorVectors`, only when the run recorded them): for each recorded
  robot, each behaviour's weighted vector and their sum (see pushpull/outputs/vectors.py).

Messages are JSON (encoding `json`), described by JSON Schemas (encoding `jsonschema`). Those
of `foxglove.SceneUpdate` and `foxglove.PosesInFrame` are Foxglove's own, less their
descriptions; tests/test_foxglove_schemas.py checks them, and the messages, field by field
against the definitions the Foxglove SDK ships. Time: step t is at
t * `step_seconds` seconds (the scenario's `motion.step_seconds`), from 0.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

FRAME = "arena"


@dataclass(frozen=True)
class Topic:
    """One channel: its topic, and the name and JSON Schema of its messages."""

    topic: str
    schema_name: str
    schema: dict[str, Any]

    @property
    def schema_bytes(self) -> bytes:
        return json.dumps(self.schema, separators=(",", ":")).encode()


# --- JSON Schemas ---------------------------------------------------------------------------
def _obj(title: str, props: dict[str, Any]) -> dict[str, Any]:
    return {"title": title, "type": "object", "properties": props, "required": list(props)}


def _arr(items: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": items}


_NUM, _INT, _STR, _BOOL = (
    {"type": "number"},
    {"type": "integer"},
    {"type": "string"},
    {"type": "boolean"},
)
_INDEX = {"type": "integer", "minimum": 0}
_NSEC = {"type": "integer", "minimum": 0, "maximum": 999_999_999}
_TIME = _obj("time", {"sec": {"type": "integer", "minimum": 0}, "nsec": _NSEC})
_DURATION = _obj("duration", {"sec": _INT, "nsec": _NSEC})


def _enum(title: str, names: list[str]) -> dict[str, Any]:
    """An enumeration as Foxglove's JSON Schemas write one: its values 0, 1, ... by name."""
    return {"title": title, "oneOf": [{"title": n, "const": i} for i, n in enumerate(names)]}


_VEC3 = _obj("foxglove.Vector3", {"x": _NUM, "y": _NUM, "z": _NUM})
_POINT3 = _obj("foxglove.Point3", {"x": _NUM, "y": _NUM, "z": _NUM})
_QUAT = _obj("foxglove.Quaternion", {"x": _NUM, "y": _NUM, "z": _NUM, "w": _NUM})
_POSE = _obj("foxglove.Pose", {"position": _VEC3, "orientation": _QUAT})
_COLOR = _obj("foxglove.Color", {"r": _NUM, "g": _NUM, "b": _NUM, "a": _NUM})
_KV = _obj("foxglove.KeyValuePair", {"key": _STR, "value": _STR})
_ARROW = _obj(
    "foxglove.ArrowPrimitive",
    {
        "pose": _POSE,
        "shaft_length": _NUM,
        "shaft_diameter": _NUM,
        "head_length": _NUM,
        "head_diameter": _NUM,
        "color": _COLOR,
    },
)
_CYLINDER = _obj(
    "foxglove.CylinderPrimitive",
    {"pose": _POSE, "size": _VEC3, "bottom_scale": _NUM, "top_scale": _NUM, "color": _COLOR},
)
_CUBE = _obj("foxglove.CubePrimitive", {"pose": _POSE, "size": _VEC3, "color": _COLOR})
_SPHERE = _obj("foxglove.SpherePrimitive", {"pose": _POSE, "size": _VEC3, "color": _COLOR})
_TRIANGLES = _obj(
    "foxglove.TriangleListPrimitive",
    {
        "pose": _POSE,
        "points": _arr(_POINT3),
        "color": _COLOR,
        "colors": _arr(_COLOR),
        "indices": _arr(_INDEX),
    },
)
_MODEL = _obj(
    "foxglove.ModelPrimitive",
    {
        "pose": _POSE,
        "scale": _VEC3,
        "color": _COLOR,
        "override_color": _BOOL,
        "url": _STR,
        "media_type": _STR,
        "data": {"type": "string", "contentEncoding": "base64"},
    },
)
_DELETION = _obj(
    "foxglove.SceneEntityDeletion",
    {
        "timestamp": _TIME,
        "type": _enum("foxglove.SceneEntityDeletionType", ["MATCHING_ID", "ALL"]),
        "id": _STR,
    },
)
_LINE = _obj(
    "foxglove.LinePrimitive",
    {
        "type": _enum("foxglove.LineType", ["LINE_STRIP", "LINE_LOOP", "LINE_LIST"]),
        "pose": _POSE,
        "thickness": _NUM,
        "scale_invariant": _BOOL,
        "points": _arr(_POINT3),
        "color": _COLOR,
        "colors": _arr(_COLOR),
        "indices": _arr(_INDEX),
    },
)
_TEXT = _obj(
    "foxglove.TextPrimitive",
    {
        "pose": _POSE,
        "billboard": _BOOL,
        "font_size": _NUM,
        "scale_invariant": _BOOL,
        "color": _COLOR,
        "text": _STR,
    },
)
_ENTITY = _obj(
    "foxglove.SceneEntity",
    {
        "timestamp": _TIME,
        "frame_id": _STR,
        "id": _STR,
        "lifetime": _DURATION,
        "frame_locked": _BOOL,
        "metadata": _arr(_KV),
        "arrows": _arr(_ARROW),
        "cubes": _arr(_CUBE),
        "spheres": _arr(_SPHERE),
        "cylinders": _arr(_CYLINDER),
        "lines": _arr(_LINE),
        "triangles": _arr(_TRIANGLES),
        "texts": _arr(_TEXT),
        "models": _arr(_MODEL),
    },
)
_XY = _obj("pushpull.Vector", {"x": _NUM, "y": _NUM, "norm": _NUM})
_TRANSITION = {
    "oneOf": [
        {"type": "null"},
        _obj(
            "pushpull.Transition",
            {"index": _INT, "from": _STR, "to": _STR, "trigger": _STR},
        ),
    ]
}

SCENE = Topic(
    "/scene",
    "foxglove.SceneUpdate",
    _obj(
        "foxglove.SceneUpdate",
        {"deletions": _arr(_DELETION), "entities": _arr(_ENTITY)},
    ),
)
POSES = Topic(
    "/poses",
    "foxglove.PosesInFrame",
    _obj(
        "foxglove.PosesInFrame",
        {"timestamp": _TIME, "frame_id": _STR, "poses": _arr(_POSE)},
    ),
)
ROBOTS = Topic(
    "/robots",
    "pushpull.RobotStates",
    _obj(
        "pushpull.RobotStates",
        {
            "timestamp": _TIME,
            "step": _INT,
            "robots": _arr(
                _obj(
                    "pushpull.RobotState",
                    {
                        "agent": _INT,
                        "role": _STR,
                        "state": _STR,
                        "state_index": _INT,
                        "x": _NUM,
                        "y": _NUM,
                        "transition": _TRANSITION,
                    },
                )
            ),
        },
    ),
)
VECTORS = Topic(
    "/vectors",
    "pushpull.BehaviorVectors",
    _obj(
        "pushpull.BehaviorVectors",
        {
            "timestamp": _TIME,
            "step": _INT,
            "robots": _arr(
                _obj(
                    "pushpull.RobotVectors",
                    {
                        "agent": _INT,
                        "role": _STR,
                        "state": _STR,
                        "total": _XY,
                        "terms": _arr(
                            _obj(
                                "pushpull.TermVector",
                                {
                                    "name": _STR,
                                    "behavior": _STR,
                                    "gain": _NUM,
                                    "active": _BOOL,
                                    "x": _NUM,
                                    "y": _NUM,
                                    "norm": _NUM,
                                },
                            )
                        ),
                    },
                )
            ),
        },
    ),
)


# --- messages -------------------------------------------------------------------------------
def time_ns(step: int, step_seconds: float) -> int:
    """The timestamp of `step`, in nanoseconds from 0."""
    return round(step * step_seconds * 1e9)


def _time(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _color(hex_color: str, alpha: float = 1.0) -> dict[str, float]:
    h = hex_color.lstrip("#")
    r, g, b = (int(h[i : i + 2], 16) / 255 for i in (0, 2, 4))
    return {"r": r, "g": g, "b": b, "a": alpha}


def _pose(x: float, y: float, z: float = 0.0, yaw: float = 0.0) -> dict[str, Any]:
    return {
        "position": {"x": x, "y": y, "z": z},
        "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)},
    }


def _circle(cx: float, cy: float, r: float, n: int = 48) -> list[dict[str, float]]:
    return [
        {"x": cx + r * math.cos(a), "y": cy + r * math.sin(a), "z": 0.0}
        for a in np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    ]


def _line(points, color, thickness: float, loop: bool = True) -> dict[str, Any]:
    return {
        "type": 1 if loop else 0,
        "pose": _pose(0.0, 0.0),
        "thickness": thickness,
        "scale_invariant": False,
        "points": points,
        "color": color,
        "colors": [],
        "indices": [],
    }


def _text(x: float, y: float, text: str, size: float, color) -> dict[str, Any]:
    return {
        "pose": _pose(x, y, 0.1),
        "billboard": True,
        "font_size": size,
        "scale_invariant": False,
        "color": color,
        "text": text,
    }


def _entity(ns: int, id_: str, metadata: dict[str, str] | None = None, **parts) -> dict:
    out = {
        "timestamp": _time(ns),
        "frame_id": FRAME,
        "id": id_,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [{"key": k, "value": v} for k, v in (metadata or {}).items()],
    }
    for kind in (
        "arrows",
        "cubes",
        "spheres",
        "cylinders",
        "lines",
        "triangles",
        "texts",
        "models",
    ):
        out[kind] = parts.get(kind, [])
    return out


def role_states(world: dict[str, Any]) -> dict[str, list[str]]:
    """Each role that has robots, and its states in mission order (what Style.palette takes)."""
    return {r: list(world["states"][r]) for r, (a, b) in world["roles"].items() if b > a}


_REGION_COLOR = "#2a9d8f"
_OBSTACLE_COLOR = "#6c757d"
_ARENA_COLOR = "#343a40"
_VECTOR_COLOR = "#e63946"


class Scene:
    """Builds each step's messages for one trial of a team.

    `world` is the `world` block of summary.json (pushpull.targets.simulate.world_info), `palette` the
    colours by role and state (Style.palette), `vectors` the recorded vectors or None.
    """

    def __init__(self, world: dict[str, Any], palette: dict[str, dict[str, str]], vectors=None):
        self.world = world
        self.palette = palette
        self.vectors = vectors
        self.step_seconds = float(world.get("step_seconds", 1.0))
        # Role -> the role's transitions in the runtime's order (pushpull.targets.simulate.world_info).
        self.transitions: dict[str, list[dict[str, str]]] = world.get("transitions", {})
        x0, y0, x1, y1 = world["bounds"]
        self.size = max(x1 - x0, y1 - y0)
        self.robot_radius = self.size / 120
        n = max((b for _, b in world["roles"].values()), default=0)
        self.role_of = [""] * n
        for role, (a, b) in world["roles"].items():
            for i in range(a, b):
                self.role_of[i] = role
        self._heading = np.zeros(n)
        self._last: np.ndarray | None = None
        self._static = self._static_entities()

    @property
    def topics(self) -> list[Topic]:
        return [SCENE, POSES, ROBOTS] + ([VECTORS] if self.vectors is not None else [])

    def _static_entities(self) -> list[tuple[str, dict[str, Any]]]:
        """(id, primitives) of the arena, regions and obstacles; stamped anew each step."""
        x0, y0, x1, y1 = self.world["bounds"]
        thin = self.size / 400
        corners = [{"x": x, "y": y, "z": 0.0} for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
        out = [("arena", {"lines": [_line(corners, _color(_ARENA_COLOR), thin)]})]
        for name, r in self.world["regions"].items():
            (cx, cy), rad = r["center"], r["radius"]
            out.append(
                (
                    f"region/{name}",
                    {
                        "lines": [_line(_circle(cx, cy, rad), _color(_REGION_COLOR), thin * 2)],
                        "texts": [_text(cx, cy + rad, name, self.size / 40, _color(_REGION_COLOR))],
                    },
                )
            )
        for i, o in enumerate(self.world["obstacles"]):
            (cx, cy), rad = o["center"], o["radius"]
            cyl = {
                "pose": _pose(cx, cy, self.size / 200),
                "size": {"x": 2 * rad, "y": 2 * rad, "z": self.size / 100},
                "bottom_scale": 1.0,
                "top_scale": 1.0,
                "color": _color(_OBSTACLE_COLOR, 0.8),
            }
            out.append((f"obstacle/{i}", {"cylinders": [cyl]}))
        return out

    def _state_name(self, agent: int, index: int) -> str:
        return self.world["states"][self.role_of[agent]][index]

    def messages(
        self,
        t: int,
        pos: np.ndarray,
        state: np.ndarray,
        fired: np.ndarray | None = None,
        step_vectors: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[int, dict[str, dict[str, Any]]]:
        """Step `t`'s timestamp (ns) and its message for each topic.

        `pos` [N, 2] and `state` [N] (index into the role's states) at t; `fired` [N] the
        index of the role's transition taken at t (-1: none; None: not known); `step_vectors`
        (values [R, K, 2], total [R, 2]) of the recorded robots at t. Call once per step, in
        order: headings come from each robot's last move.
        """
        ns = time_ns(t, self.step_seconds)
        pos = np.asarray(pos, dtype=float)
        if self._last is not None:
            d = pos - self._last
            moved = np.hypot(d[:, 0], d[:, 1]) > 1e-12
            self._heading = np.where(moved, np.arctan2(d[:, 1], d[:, 0]), self._heading)
        self._last = pos.copy()
        entities = [_entity(ns, id_, **parts) for id_, parts in self._static]
        robots, poses = [], []
        for i in range(len(pos)):
            role = self.role_of[i]
            s = int(state[i])
            name = self._state_name(i, s)
            x, y = float(pos[i, 0]), float(pos[i, 1])
            yaw = float(self._heading[i])
            color = _color(self.palette.get(role, {}).get(name, "#888888"))
            disc = {
                "pose": _pose(x, y, self.robot_radius / 2, yaw),
                "size": {
                    "x": 2 * self.robot_radius,
                    "y": 2 * self.robot_radius,
                    "z": self.robot_radius,
                },
                "bottom_scale": 1.0,
                "top_scale": 1.0,
                "color": color,
            }
            label = _text(x, y + 2 * self.robot_radius, f"{i} {name}", self.size / 60, color)
            entities.append(
                _entity(
                    ns,
                    f"robot/{i}",
                    {"role": role, "state": name, "agent": str(i)},
                    cylinders=[disc],
                    texts=[label],
                )
            )
            poses.append(_pose(x, y, 0.0, yaw))
            robots.append(
                {
                    "agent": i,
                    "role": role,
                    "state": name,
                    "state_index": s,
                    "x": x,
                    "y": y,
                    "transition": self._transition(i, None if fired is None else int(fired[i])),
                }
            )
        out: dict[str, dict[str, Any]] = {
            SCENE.topic: {"deletions": [], "entities": entities},
            POSES.topic: {"timestamp": _time(ns), "frame_id": FRAME, "poses": poses},
            ROBOTS.topic: {"timestamp": _time(ns), "step": t, "robots": robots},
        }
        if self.vectors is not None and step_vectors is not None:
            out[VECTORS.topic] = self._vectors(t, ns, state, *step_vectors)
            entities.extend(self._arrows(ns, pos, step_vectors[1]))
        return ns, out

    def _transition(self, agent: int, index: int | None) -> dict[str, Any] | None:
        if index is None or index < 0:
            return None
        known = self.transitions.get(self.role_of[agent], [])
        t = known[index] if index < len(known) else {"from": "?", "to": "?", "trigger": "?"}
        return {"index": index, **t}

    def _vectors(self, t: int, ns: int, state, values, total) -> dict[str, Any]:
        v = self.vectors
        robots = []
        for r, agent in enumerate(v.agents.tolist()):
            role = self.role_of[agent]
            name = self._state_name(agent, int(state[agent]))
            active = set(v.columns(role, name))
            terms = []
            for k, term in enumerate(v.terms):
                if term.role != role:
                    continue
                x, y = float(values[r, k, 0]), float(values[r, k, 1])
                terms.append(
                    {
                        "name": term.name,
                        "behavior": term.behavior,
                        "gain": term.gain,
                        "active": k in active,
                        "x": x,
                        "y": y,
                        "norm": math.hypot(x, y),
                    }
                )
            tx, ty = float(total[r, 0]), float(total[r, 1])
            robots.append(
                {
                    "agent": agent,
                    "role": role,
                    "state": name,
                    "total": {"x": tx, "y": ty, "norm": math.hypot(tx, ty)},
                    "terms": terms,
                }
            )
        return {"timestamp": _time(ns), "step": t, "robots": robots}

    def _arrows(self, ns: int, pos, total) -> list[dict[str, Any]]:
        out = []
        for r, agent in enumerate(self.vectors.agents.tolist()):
            tx, ty = float(total[r, 0]), float(total[r, 1])
            length = math.hypot(tx, ty) * self.size / 20
            arrows = []
            if length > 0:
                arrows.append(
                    {
                        "pose": _pose(
                            float(pos[agent, 0]), float(pos[agent, 1]), 0.05, math.atan2(ty, tx)
                        ),
                        "shaft_length": length,
                        "shaft_diameter": self.robot_radius / 3,
                        "head_length": self.robot_radius,
                        "head_diameter": self.robot_radius,
                        "color": _color(_VECTOR_COLOR),
                    }
                )
            out.append(_entity(ns, f"vector/{agent}", arrows=arrows))
        return out
