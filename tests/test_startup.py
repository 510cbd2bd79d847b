"""What the command line imports: `--help` and validation leave the heavy libraries alone.

The figures are printed by benchmarks/startup.py; these tests hold the imports that make them.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEAVY = (
    "scipy",
    "networkx",
    "matplotlib",
    "jinja2",
    "numpy.f2py",
    "rps",
    "dask",
    "mcap",
    "foxglove",
)


def _imported_by(argv: list[str]) -> set[str]:
    """The top modules (and numpy.f2py) in sys.modules after `pushpull ARGV` runs."""
    code = (
        "import contextlib, io, json, sys\n"
        "from pushpull.cli.main import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        f"        main({argv!r})\n"
        "    except SystemExit:\n"
        "        pass\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    return set(json.loads(done.stdout.splitlines()[-1]))


def test_help_imports_neither_numpy_nor_pydantic():
    mods = _imported_by(["--help"])
    assert "pushpull.cli.main" in mods
    assert not {"numpy", "pydantic.main", "yaml", *HEAVY} & mods


def test_mission_validate_imports_no_library_it_does_not_use():
    mods = _imported_by(["mission", "validate", "missions/mark.yaml"])
    assert {"pushpull.spec.models", "numpy", "yaml"} <= mods
    assert not set(HEAVY) & mods
    assert "pushpull.spec.compile" not in mods  # a mission alone is not compiled


def test_builtin_behaviours_are_checked_without_the_world(monkeypatch):
    # The example plugin imports pushpull.world itself; pushpull's own behaviours do not.
    monkeypatch.setenv("PUSHPULL_DISABLE_PLUGINS", "pushpull-herding")
    mods = _imported_by(["mission", "validate", "missions/mark.yaml"])
    assert not {"pushpull.spec.compile", "pushpull.world", "pushpull.runtime.neighbors"} & mods


def test_scenario_validate_imports_no_library_it_does_not_use():
    # The paper's world has no obstacle: no connected parts to label (scipy.ndimage).
    mods = _imported_by(["scenario", "validate", "scenarios/default.yaml"])
    assert "pushpull.spec.compile" in mods
    assert not set(HEAVY) & mods
