"""The distribution: its name, its metadata, and a wheel and sdist built from this checkout."""

from __future__ import annotations

import email
import json
import os
import re
import subprocess
import sys
import tarfile
import tomllib
import zipfile
from pathlib import Path

import pytest

from pushpull import DISTRIBUTION

ROOT = Path(__file__).resolve().parent.parent
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def _requirement_names(deps: list[str]) -> set[str]:
    return {re.split(r"[\s<>=!~\[;]", d, maxsplit=1)[0].lower() for d in deps}


def test_the_distribution_is_named_once_and_plugins_depend_on_that_name():
    assert PROJECT["name"] == DISTRIBUTION
    assert PROJECT["scripts"] == {"pushpull": "pushpull.cli.main:main"}
    herding = tomllib.loads((ROOT / "behaviors/pushpull-herding/pyproject.toml").read_text())
    assert DISTRIBUTION in _requirement_names(herding["project"]["dependencies"])
    # The plugin template in the docs: a dependency on the unrelated `pushpull` would install it.
    text = (ROOT / "docs/plugins.md").read_text()
    (template,) = re.findall(r"```toml\n# pushpull-walls/pyproject.toml\n(.*?)```", text, re.S)
    deps = tomllib.loads(template)["project"]["dependencies"]
    assert DISTRIBUTION in _requirement_names(deps) and "pushpull" not in _requirement_names(deps)
    extras = PROJECT["optional-dependencies"]
    for extra, reqs in extras.items():
        assert "pushpull" not in _requirement_names(reqs), extra


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> dict[str, Path]:
    """The sdist, and the wheel built from it, as `python -m build` makes them (offline)."""
    out = tmp_path_factory.mktemp("dist")
    done = subprocess.run(
        [sys.executable, "-m", "build", "--no-isolation", "--outdir", str(out), str(ROOT)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    (wheel,) = out.glob("*.whl")
    (sdist,) = out.glob("*.tar.gz")
    return {"wheel": wheel, "sdist": sdist}


def test_twine_check_passes(built):
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "twine",
            "check",
            "--strict",
            str(built["wheel"]),
            str(built["sdist"]),
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.count("PASSED") == 2


def test_the_wheel_carries_complete_metadata_and_every_package_file(built):
    with zipfile.ZipFile(built["wheel"]) as z:
        names = set(z.namelist())
        (meta_name,) = [n for n in names if n.endswith(".dist-info/METADATA")]
        meta = email.message_from_bytes(z.read(meta_name))
        info = meta_name.rsplit("/", 1)[0]
        entry_points = z.read(f"{info}/entry_points.txt").decode()
    assert meta["Name"] == DISTRIBUTION
    assert meta["Requires-Python"] == PROJECT["requires-python"]
    assert meta["License-Expression"] == "MIT" and meta["License-File"] == "LICENSE"
    assert f"{info}/licenses/LICENSE" in names
    assert meta["Description-Content-Type"] == "text/markdown"
    assert "pip install pushpull-robotics" in meta.get_payload()  # the README is the description
    assert set(meta.get_all("Classifier")) == set(PROJECT["classifiers"])
    assert {u.split(",")[0] for u in meta.get_all("Project-URL")} == set(PROJECT["urls"])
    assert _requirement_names(meta.get_all("Requires-Dist")) >= _requirement_names(
        PROJECT["dependencies"]
    )
    assert "pushpull = pushpull.cli.main:main" in entry_points
    assert "[pushpull.behaviors]" in entry_points and "[pushpull.triggers]" in entry_points
    # Every module and package-data file of the source tree is in the wheel.
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"
    ]["pushpull"]
    src = ROOT / "pushpull"
    wanted = {p for p in src.rglob("*.py") if "__pycache__" not in p.parts}
    wanted |= {p for pattern in patterns for p in src.glob(pattern) if p.is_file()}
    missing = {p.relative_to(ROOT).as_posix() for p in wanted} - names
    assert not missing


def test_the_sdist_carries_the_license_readme_and_sources(built):
    with tarfile.open(built["sdist"]) as t:
        names = {n.split("/", 1)[1] for n in t.getnames() if "/" in n}
    assert {"LICENSE", "README.md", "pyproject.toml", "pushpull/cli/main.py"} <= names
    assert "pushpull/data/paper.yaml" in names


@pytest.mark.slow
def test_the_wheel_installs_into_a_fresh_environment_with_the_example_plugin(built, tmp_path):
    """A new venv: the wheel, then the example plugin, which must not pull in PyPI's `pushpull`."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}

    def pip(*args: str) -> None:
        done = subprocess.run(
            [str(py), "-m", "pip", "install", "-q", *args], capture_output=True, text=True, env=env
        )
        assert done.returncode == 0, done.stderr[-3000:]

    pip(str(built["wheel"]))
    pip(str(ROOT / "behaviors/pushpull-herding"))
    listed = subprocess.run(
        [str(py), "-m", "pip", "list", "--format=json"],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    ).stdout
    installed = {p["name"].lower() for p in json.loads(listed)}
    assert {DISTRIBUTION, "pushpull-herding"} <= installed
    assert "pushpull" not in installed and "aioamqp" not in installed
    cli = venv / "bin" / "pushpull"
    done = subprocess.run(
        [str(cli), "mission", "validate", "missions/mark.yaml"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=env,
    )
    assert done.returncode == 0 and "missions/mark.yaml: ok" in done.stdout, done.stderr
    shown = subprocess.run(
        [str(cli), "behaviors", "list"], capture_output=True, text=True, env=env, check=True
    )
    rows = {ln.split()[0]: ln.split()[1:3] for ln in shown.stdout.splitlines()[1:]}
    assert rows["Repel"] == ["behavior", DISTRIBUTION]
    assert rows["Cohesion"] == ["behavior", "pushpull-herding"]
