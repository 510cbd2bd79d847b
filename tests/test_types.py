"""The package type-checks: mypy, as configured in pyproject.toml ([tool.mypy]), finds no errors."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.skipif(
    importlib.util.find_spec("mypy") is None,
    reason="mypy is not installed; it is part of the 'test' extra (pip install -e '.[test]')",
)
def test_mypy_finds_no_errors():
    out = subprocess.run(
        [sys.executable, "-m", "mypy"], cwd=ROOT, capture_output=True, text=True, check=False
    )
    assert out.returncode == 0, "mypy reports type errors:\n" + out.stdout + out.stderr
