"""The file formats: pydantic models of missions, assemblages and scenarios (`models`), their
loading from YAML with every value's line (`yamlio`), the registry of behaviours and triggers,
the checks a file must pass, and the compilation of a checked scenario into a runtime team.

Validation happens here, once, at load time; nothing in `pushpull.runtime` imports this package.
"""

import importlib
import warnings

# The loaders once imported from `pushpull.spec` itself (now `pushpull.spec.models`).
_MOVED = ("load_assemblage", "load_library", "load_mission", "load_scenario")


def __getattr__(name: str):
    if name not in _MOVED:
        raise AttributeError(f"module 'pushpull.spec' has no attribute '{name}'")
    warnings.warn(
        f"pushpull.spec.{name} is now pushpull.spec.models.{name}", DeprecationWarning, stacklevel=2
    )
    return getattr(importlib.import_module("pushpull.spec.models"), name)
