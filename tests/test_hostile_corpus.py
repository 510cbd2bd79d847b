"""The hostile corpus (tests/hostile.py): every case handled well, class by class."""

from __future__ import annotations

import pytest
from hostile import cases, run_all, summary

CASES = cases()
CLASSES = sorted({c.klass for c in CASES})


def test_the_corpus_covers_every_class_with_enough_cases():
    assert len(CASES) >= 150
    assert set(CLASSES) >= {
        "special",
        "limits",
        "values",
        "resources",
        "disclosure",
        "store",
        "messages",
        "mutations",
    }


@pytest.mark.parametrize("klass", CLASSES)
def test_every_case_of_a_class_is_handled_well(klass):
    results = run_all([c for c in CASES if c.klass == klass])
    assert all(r.ok for r in results), summary(results)
