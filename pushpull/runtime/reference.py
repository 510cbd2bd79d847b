"""Whether the environment asks for the reference (numpy) path everywhere."""

from __future__ import annotations

import os

#: Set to anything but 0 or empty to run the numpy (reference) path: no scalar kernels, no
#: compiled neighbour grid.
REFERENCE_ENV = "PUSHPULL_REFERENCE"


def reference_forced() -> bool:
    """Whether the environment asks for the numpy path."""
    return os.environ.get(REFERENCE_ENV, "") not in ("", "0")
