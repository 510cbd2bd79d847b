"""Deprecated: the diagrams are `pushpull.views.diagram` (this name forwards to it)."""

import importlib
import warnings


def __getattr__(name: str):
    diagram = importlib.import_module("pushpull.views.diagram")
    if name.startswith("__") or name not in diagram.__all__:
        raise AttributeError(f"module 'pushpull.diagram' has no attribute '{name}'")
    warnings.warn(
        f"pushpull.diagram is now pushpull.views.diagram (pushpull.views.diagram.{name})",
        DeprecationWarning,
        stacklevel=2,
    )
    return getattr(diagram, name)
