"""JSON Schemas of the file formats, with every registered behaviour and trigger spelled out."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel

from pushpull.spec.models import AssemblageSpec, MissionSpec, ScenarioSpec
from pushpull.spec.parammodels import params_model
from pushpull.spec.registry import Registry, default_registry
from pushpull.triggers import COMBINATORS


def _inline(model: type[BaseModel], defs: dict[str, Any]) -> dict[str, Any]:
    schema = model.model_json_schema(ref_template="#/$defs/{model}")
    defs.update(schema.pop("$defs", {}))
    return schema


def _trigger_schema(registry: Registry, defs: dict[str, Any]) -> dict[str, Any]:
    options: list[dict[str, Any]] = []
    for name, entry in sorted(registry.triggers.items()):
        params = _inline(params_model(entry.obj.Params), defs)
        if not params.get("properties"):
            options.append({"const": name})
        defs[f"trigger:{name}"] = params
        options.append(
            {
                "type": "object",
                "properties": {name: {"$ref": f"#/$defs/trigger:{name}"}},
                "required": [name],
                "additionalProperties": False,
                "description": (entry.obj.__doc__ or "").strip().splitlines()[0],
            }
        )
    for op in COMBINATORS:
        inner = {"$ref": "#/$defs/Trigger"}
        value = inner if op == "not" else {"type": "array", "items": inner, "minItems": 1}
        options.append(
            {
                "type": "object",
                "properties": {op: value},
                "required": [op],
                "additionalProperties": False,
            }
        )
    return {"anyOf": options}


def _behavior_schema(registry: Registry, defs: dict[str, Any]) -> dict[str, Any]:
    options = []
    for name, entry in sorted(registry.behaviors.items()):
        defs[f"behavior:{name}"] = _inline(params_model(entry.obj.Params), defs)
        options.append(
            {
                "type": "object",
                "properties": {
                    "behavior": {"const": name},
                    "gain": {"type": "number"},
                    "label": {"type": "string"},
                    "params": {"$ref": f"#/$defs/behavior:{name}"},
                },
                "required": ["behavior"],
                "additionalProperties": False,
                "description": (entry.obj.__doc__ or "").strip().splitlines()[0],
            }
        )
    return {"anyOf": options}


def json_schema(kind: str, registry: Registry | None = None) -> dict[str, Any]:
    """The JSON Schema of `kind` files: 'mission', 'assemblage', 'scenario' or 'experiment'."""
    from pushpull.experiment.spec import ExperimentSpec

    registry = registry or default_registry()
    models: dict[str, type[BaseModel]] = {
        "mission": MissionSpec,
        "assemblage": AssemblageSpec,
        "scenario": ScenarioSpec,
        "experiment": ExperimentSpec,
    }
    model = models[kind]
    defs: dict[str, Any] = {}
    schema = _inline(model, defs)
    if kind in ("mission", "scenario"):
        defs["Trigger"] = _trigger_schema(registry, defs)
    if kind == "mission":
        defs["TransitionSpec"]["properties"]["when"] = {"$ref": "#/$defs/Trigger"}
    if kind == "scenario":
        schema["properties"]["stop_when"] = {
            "anyOf": [{"$ref": "#/$defs/Trigger"}, {"type": "null"}]
        }
    if kind == "assemblage":
        schema["properties"]["behaviors"]["items"] = _behavior_schema(registry, defs)
    schema["$defs"] = defs
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = f"pushpull {kind} file"
    return schema
