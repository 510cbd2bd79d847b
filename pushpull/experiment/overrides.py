"""Settings: values an experiment writes over a scenario's, a mission's or an assemblage's.

A setting is a dotted path and a value, as in `team.mark.count: 12`. The path names a field of
the base scenario, or, after `missions.ROLE.`, of that role's mission, or, after
`assemblages.NAME.`, of that assemblage (in every mission that uses it). Items of a list are
named by index (`behaviors.3`), or in a list of behaviours by their `label` or, when it occurs
once, their `behavior` name (`behaviors.Wander.gain`, `behaviors.Repel(pusher).params.sphere`).

Settings are applied to the loaded YAML data before it is validated, so a bad value is reported
at the line of the experiment file that sets it, and a path that names nothing is an error
there too, with the names that would fit.
"""

from __future__ import annotations

import copy
import hashlib
import os
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel

from pushpull.errors import Problem, did_you_mean
from pushpull.spec.models import AssemblageSpec, MissionSpec, Origin, ScenarioSpec
from pushpull.spec.parammodels import params_model
from pushpull.spec.reading import read_bytes
from pushpull.spec.registry import Registry, UnknownName
from pushpull.spec.yamlio import Located
from pushpull.triggers import COMBINATORS

if TYPE_CHECKING:
    from typing_extensions import TypeIs

KINDS = {"scenario": ScenarioSpec, "mission": MissionSpec, "assemblage": AssemblageSpec}
PREFIXES = {"missions": "mission", "assemblages": "assemblage"}
_FREE = object()  # a place whose contents no model describes (Any)


@dataclass(frozen=True)
class Setting:
    """One `path: value` pair of an experiment, and where it was written."""

    text: str  # the path as written
    kind: str  # "scenario", "mission" or "assemblage"
    name: str | None  # the role (mission) or assemblage name; None for the scenario
    path: tuple[str, ...]  # the path inside that document
    value: Any
    origin: Origin  # the value's place in the experiment file

    def problem(self, message: str) -> Problem:
        """A problem located at this setting's key in the experiment file."""
        return self.origin.problem(f"'{self.text}': {message}", key=True)


def parse_setting(text: str, value: Any, origin: Origin, problems: list[Problem]) -> Setting | None:
    """Split a dotted path into its target document and the path inside it."""
    parts = text.split(".")
    if not text or any(p == "" for p in parts):
        problems.append(
            origin.problem(
                f"'{text}' is not a dotted path: write names separated by single dots, "
                "e.g. team.mark.count",
                key=True,
            )
        )
        return None
    kind = PREFIXES.get(parts[0])
    if kind is None:
        return Setting(text, "scenario", None, tuple(parts), value, origin)
    if len(parts) < 3:
        what = "ROLE" if kind == "mission" else "NAME"
        problems.append(
            origin.problem(
                f"'{text}' names no field: write {parts[0]}.{what}.FIELD, e.g. "
                + (
                    "missions.pusher.transitions.0.when.after.steps"
                    if kind == "mission"
                    else "assemblages.FollowShill.behaviors.Wander.gain"
                ),
                key=True,
            )
        )
        return None
    return Setting(text, kind, parts[1], tuple(parts[2:]), value, origin)


# --- types along a path -----------------------------------------------------------------------
def _unwrap(tp: Any, node: Any) -> Any:
    """Strip Annotated and Optional; pick the union member that fits the data at hand."""
    origin = typing.get_origin(tp)
    if origin is typing.Annotated:
        return _unwrap(typing.get_args(tp)[0], node)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        for a in args:
            base = typing.get_origin(a) or a
            if isinstance(node, list) and base is list:
                return _unwrap(a, node)
            if isinstance(node, dict) and (
                base is dict or (isinstance(base, type) and issubclass(base, BaseModel))
            ):
                return _unwrap(a, node)
        models = [a for a in args if isinstance(a, type) and issubclass(a, BaseModel)]
        if node is None and models:
            return models[0]
        return _FREE
    if tp is Any:
        return _FREE
    return tp


def _is_model(tp: Any) -> TypeIs[type[BaseModel]]:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _fields(model: type[BaseModel]) -> dict[str, Any]:
    """A model's fields by the name written in files (the alias when there is one)."""
    return {(f.alias or n): f.annotation for n, f in model.model_fields.items()}


class _PathError(Exception):
    pass


def _shown(path: tuple) -> str:
    return ".".join(str(p) for p in path) or "(top level)"


def _list_index(items: list, seg: str, at: tuple) -> int:
    """The index named by `seg`: a number, a label, or a behaviour name used once."""
    if seg.isdigit():
        i = int(seg)
        if i >= len(items):
            raise _PathError(
                f"{_shown(at)} has {len(items)} items (indices 0 to {len(items) - 1}), "
                f"so there is no item {i}"
            )
        return i
    for key in ("label", "behavior"):
        hits = [i for i, it in enumerate(items) if isinstance(it, dict) and it.get(key) == seg]
        if len(hits) == 1:
            return hits[0]
        if len(hits) > 1:
            labels = [str(items[i].get("label") or i) for i in hits if isinstance(items[i], dict)]
            raise _PathError(
                f"{len(hits)} items of {_shown(at)} are '{seg}'; name one by index or label: "
                + ", ".join(labels)
            )
    names = [
        str(it.get("label") or it.get("behavior"))
        for it in items
        if isinstance(it, dict) and (it.get("label") or it.get("behavior"))
    ]
    names += [
        str(it["behavior"])
        for it in items
        if isinstance(it, dict) and it.get("label") and it.get("behavior")
    ]
    raise _PathError(
        f"no item '{seg}' in {_shown(at)}{did_you_mean(seg, names)}; "
        f"items are named by index (0 to {len(items) - 1})"
        + (", label or behaviour name" if names else "")
    )


def _params_model(kind: str, data: Any, at: tuple, registry: Registry) -> Any:
    """The Params model of what `at` names, if known: a behaviour's `params` in an assemblage,
    or a trigger's parameters under a mission's `when` (so optional ones can be set too)."""
    if kind == "assemblage" and len(at) == 3 and at[0] == "behaviors" and at[2] == "params":
        try:
            name = data["behaviors"][at[1]]["behavior"]
            return params_model(registry.get("behavior", name).obj.Params)
        except (KeyError, IndexError, TypeError):
            return None
    if kind == "mission" and "when" in at and isinstance(at[-1], str):
        if at[-1] in COMBINATORS or at[-1] == "when":
            return None
        try:
            return params_model(registry.get("trigger", at[-1]).obj.Params)
        except UnknownName:
            return None
    return None


def resolve(
    data: Any, kind: str, segments: tuple[str, ...], registry: Registry
) -> tuple[Any, str | int, tuple]:
    """The container and key a path names in `data`, creating absent optional fields.

    Returns (container, key, the resolved path with list indices as ints); raises _PathError
    with a message saying what is wrong.
    """
    node = data
    tp: object = KINDS[kind]  # a type form: a model, list[...], dict[...], Annotated, ...
    at: tuple = ()
    for depth, seg in enumerate(segments):
        last = depth == len(segments) - 1
        special = _params_model(kind, data, at, registry)
        tp = special if special is not None else _unwrap(tp, node)
        if isinstance(node, list):
            key: str | int = _list_index(node, seg, at)
            child_tp = typing.get_args(tp)[0] if typing.get_origin(tp) is list else _FREE
        elif isinstance(node, dict):
            key = seg
            if _is_model(tp):
                fields = _fields(tp)
                by_name = {n: (f.alias or n) for n, f in tp.model_fields.items()}
                key = by_name.get(seg, seg)
                if key not in fields:
                    where = f" in {_shown(at)}" if at else ""
                    raise _PathError(f"no field '{seg}'{where}{did_you_mean(seg, fields)}")
                child_tp = fields[key]
                if key not in node and not last:
                    inner = _unwrap(child_tp, None)
                    if not (_is_model(inner) or typing.get_origin(inner) is dict):
                        raise _PathError(
                            f"{_shown((*at, key))} is not set in the file, so nothing inside it "
                            "can be named; set it whole instead"
                        )
                    node[key] = {}
            else:
                if seg not in node:
                    where = _shown(at)
                    raise _PathError(f"no '{seg}' in {where}{did_you_mean(seg, node)}")
                child_tp = typing.get_args(tp)[1] if typing.get_origin(tp) is dict else _FREE
        else:
            raise _PathError(
                f"{_shown(at)} is a single value ({node!r}), so it has no '{seg}' inside it"
            )
        if last:
            return node, key, (*at, key)
        node, tp, at = node[key], child_tp, (*at, key)
    raise _PathError("an empty path")  # not reached: paths have at least one segment


# --- documents with settings applied ---------------------------------------------------------
@dataclass
class OverlaidDoc(Located):
    """A document with some values replaced; problems inside them point at the experiment file."""

    redirects: list[tuple[tuple, Origin]] = field(default_factory=list)

    def problem(self, path, message: str, key: bool = False) -> Problem:
        path = tuple(path)
        best = None
        for prefix, origin in self.redirects:
            if path[: len(prefix)] == prefix and (best is None or len(prefix) > len(best[0])):
                best = (prefix, origin)
        if best is None:
            return super().problem(path, message, key=key)
        prefix, origin = best
        rest = path[len(prefix) :]
        if not rest:
            key = False  # the setting's own value, not a key inside it
        return origin.problem(message, rest, key=key)


def apply(
    doc: Located, kind: str, settings: list[Setting], registry: Registry, problems: list[Problem]
) -> Located:
    """`doc` with the settings written into a copy of its data (in order; later ones win)."""
    if not settings:
        return doc
    data = copy.deepcopy(doc.data)
    redirects: list[tuple[tuple, Origin]] = []
    for s in settings:
        try:
            container, key, path = resolve(data, kind, s.path, registry)
        except _PathError as exc:
            problems.append(s.problem(str(exc)))
            continue
        container[key] = copy.deepcopy(s.value)
        redirects = [r for r in redirects if r[0][: len(path)] != path]
        redirects.append((path, s.origin))
    return OverlaidDoc(
        file=doc.file, data=data, nodes=doc.nodes, keys=doc.keys, redirects=redirects
    )


class SettingsHook:
    """The loaders' hook (`pushpull.spec.models.DocHook`) that applies an experiment's settings.

    It also records every file it is shown (for the run's fingerprint) and which settings found
    their mission or assemblage, so that `unused` can report the ones that named nothing.
    """

    def __init__(self, settings: list[Setting], registry: Registry):
        self.settings = list(settings)
        self.registry = registry
        self.applied: set[int] = set()
        self.names: dict[str, set[str]] = {"mission": set(), "assemblage": set()}
        self.files: list[str] = []

    def __call__(self, doc: Located, kind: str, problems: list[Problem]) -> Located:
        self.files.append(doc.file)
        name = None
        if kind != "scenario":
            raw = doc.data.get("role" if kind == "mission" else "assemblage")
            name = raw if isinstance(raw, str) else None
            if name is not None:
                self.names[kind].add(name)
        mine = [
            (i, s)
            for i, s in enumerate(self.settings)
            if s.kind == kind and (kind == "scenario" or s.name == name)
        ]
        self.applied.update(i for i, _ in mine)
        return apply(doc, kind, [s for _, s in mine], self.registry, problems)

    def unused(self) -> list[Problem]:
        """Problems for mission and assemblage settings whose role or name was never loaded."""
        out = []
        for i, s in enumerate(self.settings):
            seen = self.names.get(s.kind)
            if i in self.applied or not seen or s.name is None:
                # applied, or loading stopped before files of that kind were read; a scenario
                # setting names no role or assemblage (nor does `names` keep any for it)
                continue
            what = "role" if s.kind == "mission" else "assemblage"
            out.append(
                s.problem(
                    f"no {what} '{s.name}' is loaded by the scenario{did_you_mean(s.name, seen)}"
                )
            )
        return out


def fingerprint(files: list[str], relative_to: Path) -> dict[str, str]:
    """SHA-256 of each file's bytes, keyed by its path relative to the folder `relative_to`."""
    out = {}
    for f in sorted({str(Path(f).resolve()) for f in files}):
        key = Path(os.path.relpath(f, relative_to.resolve())).as_posix()
        out[key] = hashlib.sha256(read_bytes(f)).hexdigest()
    return out
