"""The Georgia Tech Robotarium: a target for pushpull's runtime, and exported submissions.

- `RobotariumTarget` (target.py) drives the Robotarium's library `rps` (its simulator, or the
  robots) from the runtime: `pushpull mission run ... --target robotarium`; `robotarium_target`
  makes one for a scenario.
- `export` (export.py) writes a standalone `main.py` to submit: `pushpull robotarium export`.
- `drive.py` and `robots.py` use numpy (and rps) only; the exported script carries them with
  the rest of pushpull's run-time modules (`pushpull.runtime.bundle`). This file imports nothing of
  the loaders, so that it can travel with them.

Nothing here imports `rps` until a robot is to be driven; `find_rps` says what to install
when it is missing.
"""

from __future__ import annotations

__all__ = ["RUN_FILE", "RUN_FORMAT", "RpsMissing", "find_rps"]

#: The record an exported script writes on the Robotarium, and its format (read back by
#: `pushpull trace compare`).
RUN_FILE = "pushpull_run.json"
RUN_FORMAT = "pushpull-robotarium-run"


def __getattr__(name: str):
    # drive.py needs numpy: import it when its names are used, not with the package (the
    # command line imports pushpull.cli.robotarium to build its parser).
    if name in ("RpsMissing", "find_rps"):
        from pushpull.targets.robotarium import drive

        return getattr(drive, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
