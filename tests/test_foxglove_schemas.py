"""The Foxglove messages pushpull writes are Foxglove's well-known schemas, checked against the
definitions the Foxglove SDK itself ships (the protobuf descriptors of `foxglove.messages`):
every field by name and type, in the JSON Schemas of a recording and in its messages."""

from __future__ import annotations

import json
from pathlib import Path

import foxglove.messages
import pytest
from google.protobuf import descriptor_pb2
from mcap.reader import make_reader

from pushpull.cli.main import main
from pushpull.outputs.scene import POSES, SCENE

ROOT = Path(__file__).resolve().parent.parent
F = descriptor_pb2.FieldDescriptorProto
NUMBER = {F.TYPE_DOUBLE, F.TYPE_FLOAT}
INTEGER = {
    F.TYPE_INT32,
    F.TYPE_INT64,
    F.TYPE_UINT32,
    F.TYPE_UINT64,
    F.TYPE_SINT32,
    F.TYPE_SINT64,
    F.TYPE_FIXED32,
    F.TYPE_FIXED64,
    F.TYPE_SFIXED32,
    F.TYPE_SFIXED64,
}
JSON_TYPE = {
    **dict.fromkeys(NUMBER, "number"),
    **dict.fromkeys(INTEGER, "integer"),
    F.TYPE_BOOL: "boolean",
    F.TYPE_STRING: "string",
    F.TYPE_BYTES: "string",  # base64, as Foxglove's JSON Schemas say
}
#: Foxglove's JSON encoding writes these two protobuf types as {sec, nsec}.
TIMES = {".google.protobuf.Timestamp": "time", ".google.protobuf.Duration": "duration"}


class Definitions:
    """The messages and enums of one schema's descriptor set, by full name ('.foxglove.X')."""

    def __init__(self, name: str):
        schema = getattr(foxglove.messages, name.removeprefix("foxglove.")).get_schema()
        assert (schema.name, schema.encoding) == (name, "protobuf")
        files = descriptor_pb2.FileDescriptorSet.FromString(bytes(schema.data)).file
        self.messages: dict[str, descriptor_pb2.DescriptorProto] = {}
        self.enums: dict[str, dict[str, int]] = {}
        for f in files:
            for e in f.enum_type:
                self.enums[f".{f.package}.{e.name}"] = {v.name: v.number for v in e.value}
            for m in f.message_type:
                self.messages[f".{f.package}.{m.name}"] = m
                for e in m.enum_type:
                    self.enums[f".{f.package}.{m.name}.{e.name}"] = {
                        v.name: v.number for v in e.value
                    }


def _check_schema(js: dict, defs: Definitions, full: str, where: str) -> None:
    """`js` (one of our JSON Schemas) describes message `full` field for field."""
    msg = defs.messages[full]
    assert js.get("type") == "object", where
    assert js.get("title") == full.lstrip("."), where
    fields = {f.name: f for f in msg.field}
    assert set(js["properties"]) == set(fields), where
    for name, f in fields.items():
        prop, at = js["properties"][name], f"{where}.{name}"
        if f.label == F.LABEL_REPEATED:
            assert prop.get("type") == "array", at
            prop = prop["items"]
        if f.type == F.TYPE_MESSAGE and f.type_name in TIMES:
            assert prop["title"] == TIMES[f.type_name], at
            assert set(prop["properties"]) == {"sec", "nsec"}, at
            assert all(p["type"] == "integer" for p in prop["properties"].values()), at
        elif f.type == F.TYPE_MESSAGE:
            _check_schema(prop, defs, f.type_name, at)
        elif f.type == F.TYPE_ENUM:
            values = defs.enums[f.type_name]
            assert {(c["title"], c["const"]) for c in prop["oneOf"]} == set(values.items()), at
        else:
            assert prop.get("type") == JSON_TYPE[f.type], at


def _check_message(value, defs: Definitions, full: str, where: str) -> None:
    """`value` (a decoded JSON message) has every field of `full`, each of its type."""
    fields = {f.name: f for f in defs.messages[full].field}
    assert isinstance(value, dict) and set(value) == set(fields), where
    for name, f in fields.items():
        items = value[name] if f.label == F.LABEL_REPEATED else [value[name]]
        assert isinstance(items, list), f"{where}.{name}"
        for v in items:
            at = f"{where}.{name}"
            if f.type == F.TYPE_MESSAGE and f.type_name in TIMES:
                assert set(v) == {"sec", "nsec"} and 0 <= v["nsec"] < 10**9, at
            elif f.type == F.TYPE_MESSAGE:
                _check_message(v, defs, f.type_name, at)
            elif f.type == F.TYPE_ENUM:
                assert v in defs.enums[f.type_name].values(), at
            elif f.type in NUMBER:
                assert isinstance(v, int | float) and not isinstance(v, bool), at
            elif f.type in INTEGER:
                assert isinstance(v, int) and not isinstance(v, bool), at
            elif f.type == F.TYPE_BOOL:
                assert isinstance(v, bool), at
            else:
                assert isinstance(v, str), at


@pytest.mark.parametrize("topic", [SCENE, POSES], ids=lambda t: t.schema_name)
def test_our_schemas_are_foxgloves_field_for_field(topic):
    name = topic.schema_name
    _check_schema(topic.schema, Definitions(name), f".{name}", name)


def test_a_recordings_schemas_and_messages_are_foxgloves(tmp_path):
    path = tmp_path / "run.mcap"
    # An obstacle, and every robot's vectors (arrows): each kind of primitive pushpull draws.
    scenario = str(ROOT / "scenarios/gallery/stuck.yaml")
    mission = str(ROOT / "missions/gallery/pusher_recover.yaml")
    argv = ["mission", "run", mission, "--scenario", scenario, "--steps", "8", "--quiet"]
    assert main([*argv, "--record", str(path)]) == 0
    seen: dict[str, int] = {}
    drawn: set[str] = set()
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            if not schema.name.startswith("foxglove."):
                continue
            defs = Definitions(schema.name)
            assert (schema.encoding, channel.message_encoding) == ("jsonschema", "json")
            _check_schema(json.loads(schema.data), defs, f".{schema.name}", channel.topic)
            _check_message(json.loads(message.data), defs, f".{schema.name}", channel.topic)
            seen[schema.name] = seen.get(schema.name, 0) + 1
            for entity in json.loads(message.data).get("entities", []):
                drawn |= {
                    kind for kind, items in entity.items() if isinstance(items, list) and items
                }
    assert seen == {"foxglove.SceneUpdate": 9, "foxglove.PosesInFrame": 9}
    assert {"arrows", "cylinders", "lines", "texts"} <= drawn
