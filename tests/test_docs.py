"""The reference docs cover every built-in behaviour and trigger and each of their parameters."""

from __future__ import annotations

import re

import pytest

from pushpull.behaviors import BUILTIN_BEHAVIORS
from pushpull.spec.parammodels import params_model
from pushpull.triggers import BUILTIN_TRIGGERS


@pytest.mark.parametrize("cls", BUILTIN_BEHAVIORS, ids=lambda c: c.name)
def test_every_behaviour_and_parameter_is_documented(root, cls):
    text = (root / "docs/behaviors.md").read_text()
    section = re.search(rf"^## {cls.name}\b(.*?)(?=^## |\Z)", text, flags=re.S | re.M)
    assert section, f"docs/behaviors.md has no section for {cls.name}"
    for field in params_model(cls.Params).model_fields:
        assert f"`{field}`" in section.group(1), f"{cls.name}.{field} is not documented"


@pytest.mark.parametrize("cls", BUILTIN_TRIGGERS, ids=lambda c: c.name)
def test_every_trigger_and_parameter_is_documented(root, cls):
    text = (root / "docs/missions.md").read_text()
    row = next((line for line in text.splitlines() if line.startswith(f"| `{cls.name}` |")), None)
    assert row, f"docs/missions.md has no row for trigger {cls.name}"
    for field in params_model(cls.Params).model_fields:
        assert f"`{field}`" in row, f"trigger {cls.name}.{field} is not documented"


def test_the_format_examples_are_valid_files(root, tmp_path):
    import shutil

    from pushpull.spec.compile import compile_team
    from pushpull.spec.models import load_assemblage, load_mission, load_scenario
    from pushpull.spec.registry import default_registry

    text = (root / "docs/missions.md").read_text()
    blocks = re.findall(r"```yaml\n(.*?)```", text, flags=re.S)
    assemblage, mission, scenario = (
        b for b in blocks if b.split(":")[0] in {"assemblage", "role", "name"}
    )
    for sub in ("assemblages", "missions"):
        shutil.copytree(root / sub, tmp_path / sub)
    (tmp_path / "scenarios").mkdir()
    problems: list = []
    (tmp_path / "example.yaml").write_text(assemblage)
    assert load_assemblage(tmp_path / "example.yaml", default_registry(), problems), problems
    (tmp_path / "missions/shill.yaml").write_text(mission)
    assert load_mission(tmp_path / "missions/shill.yaml").role == "shill"
    (tmp_path / "scenarios/default.yaml").write_text(scenario)
    team = compile_team(load_scenario(tmp_path / "scenarios/default.yaml"))
    assert [r.name for r in team.roles] == ["mark", "shill", "pusher"]


def test_every_format_has_a_json_schema(capsys):
    import json

    from pushpull.cli.main import main

    for kind in ("mission", "assemblage", "scenario", "experiment"):
        assert main(["schema", kind]) == 0
        schema = json.loads(capsys.readouterr().out)
        assert schema["title"] == f"pushpull {kind} file"
        assert schema["additionalProperties"] is False
    assert main(["schema", "assemblage"]) == 0
    behaviors = json.loads(capsys.readouterr().out)["properties"]["behaviors"]["items"]["anyOf"]
    assert {b["properties"]["behavior"]["const"] for b in behaviors} >= {"Repel", "Pursue"}
