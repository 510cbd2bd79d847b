"""Shared fixtures: the repository root and helpers to write small YAML projects."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def root() -> Path:
    return ROOT


@pytest.fixture
def write(tmp_path):
    """write('missions/x.yaml', text) -> the path, with the text dedented."""

    def _write(rel: str, text: str) -> Path:
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(textwrap.dedent(text).lstrip("\n"))
        return p

    return _write


@pytest.fixture(params=["grid", "trees"])
def sparse_search(request, monkeypatch):
    """Run a test twice: large-world queries answered by the compiled grid, then by KD-trees."""
    from pushpull.runtime import gridsearch

    if request.param == "grid":
        if not gridsearch.available():
            pytest.skip("the compiled grid needs Numba (pip install 'pushpull-robotics[fast]')")
    else:
        monkeypatch.setattr(gridsearch, "available", lambda: False)
    return request.param
