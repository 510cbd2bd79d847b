"""Property-based fuzzing of every document kind and of the shipped files' bytes.

Whatever the input, `pushpull ... validate` exits 0 or 2, prints no traceback, keeps its
messages under a length cap, and answers within a time bound.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest
import yaml
from hostile import ERR_CAP, LINE_CAP, ROOT, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

TIME_BOUND = 10.0
FUZZ = settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
KINDS = {
    "mission": ("missions/pusher.yaml", ["mission", "validate"]),
    "assemblage": ("assemblages/follow_shill.yaml", ["scenario", "validate"]),
    "scenario": ("scenarios/default.yaml", ["scenario", "validate"]),
    "experiment": ("experiments/sweep_wander.yaml", ["experiment", "validate"]),
}
#: Field names of the formats, so that generated documents reach past the first check.
WORDS = [
    "role", "initial", "states", "transitions", "assemblage", "assemblages", "behaviors",
    "behavior", "gain", "params", "from", "to", "when", "urges", "final", "name", "arena",
    "width", "height", "origin", "regions", "center", "radius", "obstacles", "team", "mission",
    "count", "placement", "uniform_in", "at", "jitter", "attributes", "blocks", "motion",
    "speed", "max_speed", "steps", "seed", "stop_when", "measure", "experiment", "scenario",
    "trials", "factors", "levels", "label", "set", "not", "all", "any", "after", "urged",
    "threshold", "sphere", "start", "goal", "mark", "shill", "pusher", "Pause", "Hold",
]  # fmt: skip


@pytest.fixture(scope="module")
def project(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("fuzz")
    for d in ("missions", "assemblages", "scenarios", "experiments"):
        shutil.copytree(ROOT / d, folder / d)
    return folder


scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(WORDS),
    st.text(max_size=30),
    st.text(min_size=300, max_size=3000, alphabet="ab:-{}[] \n"),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=5),
        st.dictionaries(st.one_of(st.sampled_from(WORDS), st.text(max_size=12)), inner, max_size=6),
    ),
    max_leaves=30,
)


def _paths(data, prefix=()):
    yield prefix
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from _paths(v, (*prefix, i))


def _set(data, path, value):
    if not path:
        return value
    node = data
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    return data


def _check(argv: list[str]) -> None:
    code, _, err, seconds = run_cli(argv, limit=TIME_BOUND + 5)
    assert code in (0, 2), (code, err[-2000:])
    assert "Traceback" not in err and "Exception ignored" not in err, err[-2000:]
    assert len(err) <= ERR_CAP
    assert max((len(line) for line in err.splitlines()), default=0) <= LINE_CAP
    assert seconds < TIME_BOUND, seconds


def _dump(data) -> str:
    try:
        return yaml.safe_dump(data, allow_unicode=True, sort_keys=False)
    except (yaml.YAMLError, ValueError, RecursionError):
        return repr(data)


@pytest.mark.parametrize("kind", list(KINDS))
@FUZZ
@given(data=st.data())
def test_a_generated_document_is_refused_or_accepted_cleanly(project, kind, data):
    """A shipped document with a few of its nodes replaced by anything at all."""
    rel, command = KINDS[kind]
    original = yaml.safe_load((ROOT / rel).read_text())
    doc = original
    for _ in range(data.draw(st.integers(1, 3))):
        paths = list(_paths(doc))
        doc = _set(doc, data.draw(st.sampled_from(paths)), data.draw(values))
    path = project / rel
    try:
        path.write_text(_dump(doc))
        target = project / ("scenarios/default.yaml" if kind == "assemblage" else rel)
        _check([*command, str(target)])
    finally:
        shutil.copy(ROOT / rel, path)


@pytest.mark.parametrize("kind", list(KINDS))
@FUZZ
@given(
    edits=st.lists(
        st.tuples(st.floats(0, 1), st.integers(0, 64), st.binary(max_size=24)),
        min_size=1,
        max_size=4,
    )
)
def test_byte_mutations_of_the_shipped_files_are_handled_cleanly(project, kind, edits):
    """Cut a few bytes and put others in their place, anywhere in a shipped file."""
    rel, command = KINDS[kind]
    raw = bytearray((ROOT / rel).read_bytes())
    for where, cut, insert in edits:
        k = min(len(raw), math.floor(where * len(raw)))
        raw[k : k + cut] = insert
    path = project / rel
    try:
        path.write_bytes(bytes(raw))
        target = project / ("scenarios/default.yaml" if kind == "assemblage" else rel)
        _check([*command, str(target)])
    finally:
        shutil.copy(ROOT / rel, path)
