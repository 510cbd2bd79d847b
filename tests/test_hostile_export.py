"""The Robotarium export with hostile names: every name from the files is data in main.py (in a
string literal, never code or a comment), escaped text in README.md, and the script compiles
and runs on the Robotarium's simulator, printing the names as text."""

from __future__ import annotations

import ast
import io
import json
import re
import shlex
import subprocess
import tokenize
from pathlib import Path

import pytest
import yaml

from pushpull.spec.models import load_scenario
from pushpull.targets.robotarium import export as export_module
from pushpull.targets.robotarium.export import render
from tests.hostile_names import HOSTILE_NAMES

ROOT = Path(__file__).resolve().parent.parent
#: Names long or odd enough that finding one in the source means it came from the input.
DISTINCT = [n for n in HOSTILE_NAMES if len(n) >= 4 and not n.isalnum() and n.strip() == n]


def _files(folder: Path, name: str) -> Path:
    """The Robotarium demonstration with `name` as the scenario's name and description, the
    file names, and the name of the marks' second state."""
    folder.mkdir(parents=True, exist_ok=True)
    mark = yaml.safe_load((ROOT / "missions/mark.yaml").read_text())
    old = "FollowShill"
    mark["states"][name] = mark["states"].pop(old)
    for t in mark["transitions"]:
        t["to"] = name if t["to"] == old else t["to"]
    mark["assemblages"] = [str(ROOT / "assemblages")]
    (folder / "mark.yaml").write_text(yaml.safe_dump(mark, allow_unicode=True))
    scenario = yaml.safe_load((ROOT / "scenarios/robotarium.yaml").read_text())
    scenario["name"], scenario["description"] = name, name
    scenario["team"]["mark"]["mission"] = str(folder / "mark.yaml")
    for role in ("shill", "pusher"):
        scenario["team"][role]["mission"] = str(ROOT / "missions" / f"{role}.yaml")
    scenario["assemblages"] = [str(ROOT / "scenarios/robotarium/assemblages")]
    path = folder / "scenario.yaml"
    path.write_text(yaml.safe_dump(scenario, allow_unicode=True))
    return path


def _outside_strings(source: str) -> str:
    """The source with every plain string literal taken out: comments, names, operators and
    f-strings (code) remain."""
    kept = []
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        prefix = re.match(r"[A-Za-z]*", tok.string).group().lower()
        if tok.type != tokenize.STRING or "f" in prefix:
            kept.append(tok.string)
    return " ".join(kept)


def _strings(data) -> list[str]:
    if isinstance(data, str):
        return [data]
    if isinstance(data, dict):
        return [s for k, v in data.items() for s in [k, *_strings(v)]]
    if isinstance(data, list):
        return [s for v in data for s in _strings(v)]
    return []


@pytest.fixture(scope="module")
def exports(tmp_path_factory) -> dict[str, dict[str, str]]:
    out = {}
    for i, name in enumerate(DISTINCT):
        folder = tmp_path_factory.mktemp(f"hostile{i}")
        out[name] = render(load_scenario(_files(folder, name)))
    return out


def test_the_corpus_is_the_shared_one():
    assert len(DISTINCT) >= 35


@pytest.mark.parametrize("name", DISTINCT)
def test_main_py_holds_the_name_only_in_string_literals(exports, name):
    source = exports[name]["main.py"]
    tree = ast.parse(source)  # it compiles
    compile(tree, "main.py", "exec")
    assert name not in _outside_strings(source)
    # ... and the data reads back: the scenario's name, and the state in the program
    about = next(
        ast.literal_eval(node.value.args[0])
        for node in tree.body
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "ABOUT"
    )
    assert json.loads(about)["name"] == name
    program = next(
        ast.literal_eval(node.value.args[0])
        for node in tree.body
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "PROGRAM"
    )
    assert any(name in text for text in _strings(json.loads(program)))


@pytest.mark.parametrize("name", DISTINCT)
def test_readme_holds_the_name_as_text(exports, name):
    readme = exports[name]["README.md"]
    assert "<" not in re.sub(r"<[^>]*>", "", readme.replace("&lt;", "")) or "<" not in name
    heading = readme.splitlines()[0]
    assert heading.startswith("# ") and "\n" not in heading
    for block in re.findall(r"```sh\n(.*?)```", readme, re.S):
        for line in block.replace("\\\n", " ").splitlines():
            words = shlex.split(line)  # every command is still words a shell reads as such
            if "--scenario" in words:
                assert words[words.index("--scenario") + 1].endswith("scenario.yaml")
            assert not any(w in (";", "&&", "|", "`") for w in words)


def test_a_value_that_skips_its_escaping_fails_the_export(tmp_path, monkeypatch):
    """The templates render only escaped values: a planted raw string is refused, not pasted."""
    real = export_module._literal
    monkeypatch.setattr(export_module, "_literal", lambda value: str(real(value)))
    with pytest.raises(TypeError, match="unescaped"):
        render(load_scenario(_files(tmp_path / "x", DISTINCT[0])))


@pytest.mark.slow
def test_a_hostile_export_runs_on_the_robotarium_simulator_and_prints_names_as_text(tmp_path):
    from tests.rps_envs import clean_env, simulator_python

    name = "x'); import os; os.system('echo pwned'); (' <img src=x onerror=alert(1)>"
    files = render(load_scenario(_files(tmp_path / "files", name)), steps=120)
    out = tmp_path / "submission"
    out.mkdir()
    (out / "main.py").write_text(files["main.py"])
    done = subprocess.run(
        [str(simulator_python("2.1.0")), "main.py", "--headless"],
        cwd=out,
        env=clean_env(),
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "pwned" not in done.stdout.replace(name, "")  # the payload never ran
    assert f"scenario   {name} (seed" in done.stdout
    assert "No errors or warnings in your simulation!" in done.stdout
    record = json.loads((out / "pushpull_run.json").read_text())
    assert record["scenario"] == name
