"""The Georgia Tech Robotarium: a target for pushpull's runtime, and exported submissions.

- `RobotariumTarget` (target.py) drives the Robotarium's library `rps` (its simulator, or the
  robots) from the runtime: `pushpull mission run ... --target robotarium`.
- `export` (export.py) writes a standalone `main.py` to submit: `pushpull robotarium export`.
- `drive.py` and `controller.py` use numpy (and rps) only; the exported script embeds them.

Nothing here imports `rps` until a robot is to be driven; `find_rps` says what to install
when it is missing.
"""

from __future__ import annotations

__all__ = ["RpsMissing", "find_rps", "robotarium_target"]


def __getattr__(name: str):
    # drive.py needs numpy: import it when its names are used, not with the package (the
    # command line imports pushpull.robotarium.command to build its parser).
    if name in ("RpsMissing", "find_rps"):
        from pushpull.robotarium import drive

        return getattr(drive, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def robotarium_target(scenario, seed: int | None = None, trial: int = 0, show: bool = False):
    """The compiled team of `scenario` and a RobotariumTarget for it (raises RpsMissing)."""
    from pushpull.compile import compile_team
    from pushpull.robotarium.drive import find_rps
    from pushpull.robotarium.target import RobotariumTarget

    rps = find_rps()
    team = compile_team(scenario)
    seed = scenario.spec.seed if seed is None else seed
    return team, RobotariumTarget(scenario, team.world, seed, trial=trial, show=show, rps=rps)
