"""Driving Robotarium robots from single-integrator velocities, with either generation of `rps`.

This module needs only the standard library, numpy, pushpull.errors (itself the standard
library only) and (when a robot is driven) `rps`: the scripts `pushpull robotarium export`
writes carry it (pushpull/runtime/bundle.py), so that the Robotarium runs exactly the code pushpull's
`robotarium` target runs.

The pipeline of one step, for velocities `dxi` [2, N] in m/s and poses `x` [3, N]:
1. the library's single-integrator barrier certificate with the arena's boundary keeps the
   robots apart (centres at least `safety_radius` apart) and inside the arena; a failed QP
   stops the robots for the step and is counted, whether the library raises (2020) or warns
   and returns zeros (2.x);
2. the library's si-to-uni mapping turns them into unicycle commands (v, w);
3. `limit_unicycle` scales each robot's (v, w) down, keeping the ratio w / v and so the path's
   curvature, until its wheel speeds, |v| and |w| are within the robot's limits (times `margin`).
"""

from __future__ import annotations

import importlib
import inspect
import math
import os
import random
import sys
import types
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

DISTRIBUTION = "robotarium-python-simulator"
INSTALL = (
    "pip install 'pushpull-robotics[robotarium]'  (or: pip install robotarium-python-simulator)"
)
INSTALL_CURRENT = "pip install git+https://github.com/robotarium/robotarium_python_simulator"


class RpsMissing(ImportError):
    """The Robotarium's Python library is not installed, or is not a generation we know.

    A plain ImportError: drive.py runs on its own with numpy (tests copy it into bare
    environments); the CLI reports it with exit code 2 (`exit_code`)."""

    exit_code = 2


@dataclass
class Rps:
    """The parts of the installed `rps` the driver uses, under one name whatever its generation.

    `generation` is "2020" for the release on PyPI (`call_at_scripts_end()`,
    `create_single_integrator_barrier_certificate_with_boundary`, collisions between centres),
    "1.x" for the later code of that API (collisions between points ahead of the centres) and
    "2.x" for the current library (`debug()`, `create_si_barrier_certificate_with_boundary`,
    uppercase class constants). `startup` is the minimum distance between start positions
    that the library's start-up phase can reach (None where it places the robots itself).
    """

    generation: str
    version: str
    Robotarium: type
    barrier_factory: object
    barrier_name: str
    si_to_uni_factory: object
    finish_name: str
    startup: float | None = None

    def finish(self, robotarium) -> None:
        """The library's end-of-script check (it prints the collisions and limits it saw)."""
        getattr(robotarium, self.finish_name)()


def _version(module=None) -> str:
    """The installed distribution's version, where the `rps` imported is that distribution's.

    The library's `__version__.py` is empty in every generation, so the version comes from the
    package metadata; an `rps` imported from elsewhere (a checkout on PYTHONPATH) is "unknown".
    """
    try:
        from importlib.metadata import PackageNotFoundError, distribution
    except ImportError:  # pragma: no cover - Python < 3.8
        return "unknown"
    where = getattr(module, "__file__", None)
    for name in (DISTRIBUTION, "rps"):
        try:
            dist = distribution(name)
        except PackageNotFoundError:
            continue
        if where is None:
            return dist.version
        try:
            mine = str(dist.locate_file("rps/robotarium.py"))
            if os.path.realpath(mine) == os.path.realpath(where):
                return dist.version
        except (OSError, TypeError, ValueError):
            continue
    return "unknown"


def _import(name: str):
    return importlib.import_module(name)


def find_rps() -> Rps:
    """Import `rps` and tell its generation apart by the names it defines."""
    try:
        robotarium = _import("rps.robotarium")
        barriers = _import("rps.utilities.barrier_certificates")
        transformations = _import("rps.utilities.transformations")
    except ImportError as exc:
        raise RpsMissing(
            f"the Robotarium simulator library (rps) cannot be imported ({exc}); "
            f"install it with: {INSTALL}"
        ) from exc
    cls = getattr(robotarium, "Robotarium", None)
    new_barrier = "create_si_barrier_certificate_with_boundary"
    old_barrier = "create_single_integrator_barrier_certificate_with_boundary"
    if hasattr(barriers, new_barrier):
        generation, barrier_name = "2.x", new_barrier
    elif hasattr(barriers, old_barrier):
        generation, barrier_name = "2020", old_barrier
    else:
        raise RpsMissing(
            f"rps is installed but defines neither {new_barrier} nor {old_barrier}; "
            f"install a known release with: {INSTALL}"
        )
    finish_name = "debug" if hasattr(cls, "debug") else "call_at_scripts_end"
    if cls is None or not hasattr(cls, finish_name):
        raise RpsMissing(
            f"rps.robotarium has no usable Robotarium class; install it with: {INSTALL}"
        )
    if not hasattr(transformations, "create_si_to_uni_dynamics"):
        raise RpsMissing(
            f"rps.utilities.transformations has no create_si_to_uni_dynamics; "
            f"install a known release with: {INSTALL}"
        )
    if generation == "2020" and "collision_offset" in _source(cls):
        generation = "1.x"
    startup = None
    if callable(getattr(cls, "initialize", None)):
        startup = startup_spacing(getattr(barriers, "create_uni_barrier_certificate", None))
    version = _version(robotarium)
    if generation == "2.x":  # its limits are class constants: refuse now, not mid-run
        Limits.of(cls, f"rps {version} (2.x)")
    return Rps(
        generation=generation,
        version=version,
        Robotarium=cls,
        barrier_factory=getattr(barriers, barrier_name),
        barrier_name=barrier_name,
        si_to_uni_factory=transformations.create_si_to_uni_dynamics,
        finish_name=finish_name,
        startup=startup,
    )


def _source(cls) -> str:
    """The source of the constructors of `cls` and its bases ("" where there is none)."""
    parts = []
    for c in cls.__mro__:
        try:
            parts.append(inspect.getsource(c.__init__))
        except (TypeError, OSError):
            continue
    return "\n".join(parts)


# The start-up phase of rps 2.x (`Robotarium.initialize`): robots drive from their chargers to
# `initial_conditions` under `create_uni_barrier_certificate()`, which keeps points
# `projection_distance` ahead of the robots `safety_radius + 2 * projection_distance` apart,
# with a controller that stops `position_error - position_epsilon` from each start and then
# turns on the spot to the start's heading. A turning robot sweeps its point around a circle of
# radius `projection_distance`, so two robots can always finish only if their start positions
# are that spacing plus twice the projection distance plus twice the stopping error apart.
STARTUP_STOP_ERROR = 0.05 - 0.03  # initialize(): position_error=0.05, position_epsilon=0.03
STARTUP_BARRIER = {"safety_radius": 0.15, "projection_distance": 0.05}  # rps 2.1.0 defaults


def startup_spacing(factory=None) -> float:
    """Metres between start positions that rps 2.x's start-up phase reaches whatever the headings.

    The barrier's parameters are read from `factory` (the installed
    `create_uni_barrier_certificate`) where it has them, else those of rps 2.1.0.
    """
    params = dict(STARTUP_BARRIER)
    try:
        for name, p in inspect.signature(factory).parameters.items():
            if name in params and isinstance(p.default, (int, float)):
                params[name] = float(p.default)
    except (TypeError, ValueError):
        pass
    proj = params["projection_distance"]
    return params["safety_radius"] + 2 * proj + 2 * proj + 2 * STARTUP_STOP_ERROR


def make_robotarium(rps: Rps, seed: int | None = None, **kwargs):
    """`rps.Robotarium(**kwargs)`, the same for the same `seed`, with a figure on every matplotlib.

    rps 2.x draws the robots' chargers with `random` and breaks deadlocks of its start-up
    phase with `numpy.random`: with `seed`, both are seeded for the construction (and put back
    afterwards), so that a run and its exported script start alike.

    The 2020 release draws each robot with `RegularPolygon(xy, 4, radius, orientation)`, whose
    last two arguments matplotlib 3.6 made keyword-only, and moves it through `.center`. When
    that construction fails, it is retried once with a RegularPolygon taking them positionally
    and reading `.center` as its `xy`; any other failure is raised as it is.
    """
    if seed is None:
        return _make_robotarium(rps, **kwargs)
    saved = random.getstate(), np.random.get_state()
    random.seed(seed)
    np.random.seed(seed)
    try:
        return _make_robotarium(rps, **kwargs)
    finally:
        random.setstate(saved[0])
        np.random.set_state(saved[1])


def startup_iterations(robotarium) -> int:
    """The iterations a new Robotarium has run (rps 2.x's start-up phase; 0 for the others)."""
    for name in ("_iteration", "_iterations"):
        n = getattr(robotarium, name, None)
        if isinstance(n, int) and not isinstance(n, bool):
            return n
    return 0


def _make_robotarium(rps: Rps, **kwargs):
    try:
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover - rps needs matplotlib
        return rps.Robotarium(**kwargs)
    before = set(plt.get_fignums())
    try:
        return rps.Robotarium(**kwargs)
    except TypeError as exc:
        if not kwargs.get("show_figure") or "RegularPolygon" not in str(exc):
            raise
        for num in set(plt.get_fignums()) - before:
            plt.close(num)
    import matplotlib.patches as mpatches

    class RegularPolygon(mpatches.RegularPolygon):
        def __init__(self, xy, numVertices, radius=5, orientation=0, **kw):
            super().__init__(xy, numVertices, radius=radius, orientation=orientation, **kw)

        center = property(lambda self: self.xy, lambda self, v: setattr(self, "xy", v))

    shim = types.ModuleType("matplotlib.patches")
    shim.__dict__.update(vars(mpatches))
    vars(shim)["RegularPolygon"] = RegularPolygon
    modules = [sys.modules.get(c.__module__) for c in rps.Robotarium.__mro__]
    patched = [m for m in modules if m is not None and getattr(m, "patches", None) is mpatches]
    for m in patched:
        vars(m)["patches"] = shim
    try:
        return rps.Robotarium(**kwargs)
    finally:
        for m in patched:
            vars(m)["patches"] = mpatches


def draw_regions(robotarium, regions: dict[str, dict], obstacles: list[dict] | None = None) -> None:
    """Outline `regions` ({name: {center, radius}}) and fill `obstacles` ([{center, radius}])
    on the Robotarium's figure, if it has one: the testbed projects the figure onto its floor,
    so that the robots' virtual obstacles show there and in the video.

    2.x keeps its axes as `_axes_handle`, the 2020 library and 1.x as `axes`.
    """
    axes = getattr(robotarium, "_axes_handle", None) or getattr(robotarium, "axes", None)
    if axes is None or not hasattr(axes, "add_patch"):
        return
    from matplotlib.patches import Circle

    axes.set_aspect("equal")
    for name, region in regions.items():
        axes.add_patch(Circle(region["center"], region["radius"], fill=False, ls="--", ec="0.5"))
        axes.annotate(name, region["center"], ha="center", va="center", color="0.4")
    for obstacle in obstacles or []:
        axes.add_patch(Circle(obstacle["center"], obstacle["radius"], fc="0.8", ec="0.4"))


def _call(factory, **kwargs):
    """Call a library factory with the keyword arguments its generation takes.

    Returns the made function and the arguments passed (those the factory does not take are
    left at the library's defaults, and so are not in the returned dict).
    """
    try:
        params = inspect.signature(factory).parameters
    except (TypeError, ValueError):  # pragma: no cover - builtins without a signature
        return factory(**kwargs), dict(kwargs)
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        used = dict(kwargs)
    else:
        used = {k: v for k, v in kwargs.items() if k in params}
    return factory(**used), used


# Each limit under its names: rps 2.x's class constant first, then the 2020 and 1.x attribute.
LIMIT_NAMES = {
    "time_step": ("TIME_STEP", "time_step"),
    "wheel_radius": ("WHEEL_RADIUS", "wheel_radius"),
    "base_length": ("BASE_LENGTH", "base_length"),
    "max_linear": ("MAX_LINEAR_VELOCITY", "max_linear_velocity"),
    "max_angular": ("MAX_ANGULAR_VELOCITY", "max_angular_velocity"),
    "max_wheel": ("MAX_WHEEL_VELOCITY", "max_wheel_velocity"),
    "robot_diameter": ("ROBOT_DIAMETER", "robot_diameter"),
}
# The collision rule, where a generation has one of its own (1.x and 2.x: points ahead).
COLLISION_NAMES = {
    "collision_offset": ("COLLISION_OFFSET", "collision_offset"),
    "collision_diameter": ("COLLISION_DIAMETER", "collision_diameter"),
}


def _number(value, least: float) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None  # np.float64 is a float; a tuple or array is not a limit
    value = float(value)
    return value if math.isfinite(value) and value >= least else None


def _first(robotarium, names: tuple[str, ...], least: float) -> float | None:
    """The first of the attributes `names` that holds a limit (see `_number`), or None."""
    for name in names:
        value = _number(getattr(robotarium, name, None), least)
        if value is not None:
            return value
    return None


@dataclass(frozen=True)
class Limits:
    """The robots' physical limits and the library's rules, read from the Robotarium object.

    The defaults are those of the 2020 library (GRITSbot X); `of` reads every value from the
    installed library, whatever its spelling, and refuses where one is missing.
    """

    time_step: float = 0.033  # s per iteration
    wheel_radius: float = 0.016  # m
    base_length: float = 0.105  # m, between the wheels
    max_linear: float = 0.2  # m/s
    max_angular: float = 2 * (0.016 / 0.11) * (0.2 / 0.016)  # rad/s
    max_wheel: float = 0.2 / 0.016  # rad/s
    robot_diameter: float = 0.11  # m
    # A collision: two points `collision_offset` ahead of the centres within
    # `collision_diameter` (the 2020 library: the centres themselves within one diameter).
    collision_offset: float = 0.0  # m
    collision_diameter: float = 0.11  # m
    boundaries: tuple = (-1.6, -1.0, 3.2, 2.0)  # x, y of the lower-left corner, width, height

    @classmethod
    def of(cls, robotarium, library: str = "the installed rps") -> Limits:
        """The limits a Robotarium object states (raises RpsMissing naming what it lacks)."""
        values: dict[str, Any] = {}
        missing: list[str] = []
        for key, names in LIMIT_NAMES.items():
            got = _first(robotarium, names, 1e-12)
            if got is not None:
                values[key] = got
            else:
                missing.append(" or ".join(names))
        rule: dict[str, float] = {}
        for key, names in COLLISION_NAMES.items():
            got = _first(robotarium, names, 0.0)
            if got is not None:
                rule[key] = got
        if len(rule) == 2:
            values.update(rule)
        elif "robot_diameter" in values:
            values["collision_diameter"] = values["robot_diameter"]
        bounds = _boundaries(robotarium)
        if bounds is None:
            missing.append("BOUNDARIES [xmin, xmax, ymin, ymax] or boundaries [x, y, w, h]")
        else:
            values["boundaries"] = bounds
        if missing:
            raise RpsMissing(
                f"{library}: its Robotarium states no {'; no '.join(missing)}, so pushpull "
                f"cannot keep its commands within the robots' limits; install a known release: "
                f"{INSTALL_CURRENT}"
            )
        return cls(**values)

    def wheels(self, dxu: np.ndarray) -> np.ndarray:
        """Wheel speeds [2, N] (left, right; rad/s) of unicycle commands dxu = [v; w]."""
        r, base = self.wheel_radius, self.base_length
        return np.vstack(
            [(2 * dxu[0] - base * dxu[1]) / (2 * r), (2 * dxu[0] + base * dxu[1]) / (2 * r)]
        )


def _boundaries(robotarium) -> tuple | None:
    """(x, y, width, height) of the arena, from 2.x's BOUNDARIES or the older `boundaries`."""
    for name, corners in (("BOUNDARIES", True), ("boundaries", False)):
        b = getattr(robotarium, name, None)
        if b is None:
            continue
        try:
            v = [float(e) for e in b]
        except (TypeError, ValueError):
            continue
        if len(v) != 4 or not all(math.isfinite(e) for e in v):
            continue
        x, y, w, h = (v[0], v[2], v[1] - v[0], v[3] - v[2]) if corners else v
        if w > 0 and h > 0:
            return (x, y, w, h)
    return None


def limit_unicycle(dxu: np.ndarray, limits: Limits, margin: float = 0.98) -> np.ndarray:
    """Scale each robot's (v, w) by one factor so that |wheels|, |v| and |w| <= margin * limit."""
    dxu = np.array(dxu, dtype=float)
    wheel = np.abs(limits.wheels(dxu)).max(axis=0)
    ratios = np.vstack(
        [
            wheel / (margin * limits.max_wheel),
            np.abs(dxu[0]) / (margin * limits.max_linear),
            np.abs(dxu[1]) / (margin * limits.max_angular),
        ]
    ).max(axis=0)
    scale = np.where(ratios > 1.0, 1.0 / np.where(ratios > 1.0, ratios, 1.0), 1.0)
    return dxu * scale


@dataclass
class DriveStats:
    """What the driver saw and commanded, counted as the Robotarium's own check counts."""

    iterations: int = 0
    boundary: int = 0  # robot-iterations with a centre outside the Robotarium's boundaries
    collision: int = 0  # pair-iterations breaking the library's collision rule (see Limits)
    actuator: int = 0  # iterations with a wheel speed over the limit
    barrier_failures: int = 0  # iterations the barrier QP failed (the robots were stopped)
    max_linear: float = 0.0  # largest |v| commanded (m/s)
    max_angular: float = 0.0  # largest |w| commanded (rad/s)
    max_wheel: float = 0.0  # largest |wheel speed| commanded (rad/s)
    closest: float = float("inf")  # smallest distance between two collision points (m)
    closest_wall: float = float("inf")  # smallest distance from a centre to the boundary (m)
    used: dict = field(default_factory=dict)  # the arguments given to the library's factories

    def check_poses(self, x: np.ndarray, limits: Limits) -> None:
        """Count boundary and collision violations of poses x [3, N]."""
        bx, by, bw, bh = limits.boundaries
        px, py = x[0], x[1]
        wall = np.minimum.reduce([px - bx, bx + bw - px, py - by, by + bh - py])
        if len(wall):
            self.closest_wall = min(self.closest_wall, float(wall.min()))
        self.boundary += int((wall < 0).sum())
        n = x.shape[1]
        if n > 1:
            cx = px + limits.collision_offset * np.cos(x[2])
            cy = py + limits.collision_offset * np.sin(x[2])
            d = np.hypot(cx[:, None] - cx[None, :], cy[:, None] - cy[None, :])
            pair = d[np.triu_indices(n, 1)]
            self.closest = min(self.closest, float(pair.min()))
            self.collision += int((pair <= limits.collision_diameter).sum())

    def check_command(self, dxu: np.ndarray, limits: Limits) -> None:
        """Count an actuator violation of commands dxu [2, N] and keep the largest values."""
        wheel = np.abs(limits.wheels(dxu))
        self.iterations += 1
        if dxu.shape[1]:
            self.max_linear = max(self.max_linear, float(np.abs(dxu[0]).max()))
            self.max_angular = max(self.max_angular, float(np.abs(dxu[1]).max()))
            self.max_wheel = max(self.max_wheel, float(wheel.max()))
        self.actuator += int((wheel > limits.max_wheel).any())


class Driver:
    """Turns single-integrator velocities into safe unicycle commands with the library's tools."""

    def __init__(
        self,
        rps: Rps,
        limits: Limits,
        arena: tuple,
        safety_radius: float = 0.2,
        barrier_gain: float = 100.0,
        margin: float = 0.98,
    ):
        """`arena` is (xmin, ymin, xmax, ymax), the scenario's bounds (inside the Robotarium's)."""
        xmin, ymin, xmax, ymax = arena
        self.limits = limits
        self.margin = margin
        self.stats = DriveStats()
        self.barrier, used_b = _call(
            rps.barrier_factory,
            barrier_gain=barrier_gain,
            safety_radius=safety_radius,
            magnitude_limit=limits.max_linear,
            boundary_points=np.array([xmin, xmax, ymin, ymax], dtype=float),
        )
        self.si_to_uni, used_u = _call(rps.si_to_uni_factory, linear_velocity_gain=1.0)
        self.stats.used = {
            rps.barrier_name: {
                k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in used_b.items()
            },
            "create_si_to_uni_dynamics": used_u,
        }

    def command(self, dxi: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Unicycle commands [2, N] for velocities dxi [2, N] (m/s) of robots at poses x [3, N]."""
        dxi = np.array(dxi, dtype=float)
        x = np.asarray(x, dtype=float)
        if dxi.shape[1] > 1:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                try:
                    safe = np.asarray(self.barrier(dxi.copy(), x[:2].copy()), dtype=float)
                    ok = safe.shape == dxi.shape and np.isfinite(safe).all()
                except (ValueError, ArithmeticError):
                    ok = False
            for w in caught:  # 2.x warns and returns zeros where its QP fails
                if "QP failed" in str(w.message):
                    ok = False
                else:
                    warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
            if not ok:
                self.stats.barrier_failures += 1
                safe = np.zeros_like(dxi)
            dxi = safe
        dxu = np.asarray(self.si_to_uni(dxi, x.copy()), dtype=float)
        dxu = limit_unicycle(dxu, self.limits, self.margin)
        self.stats.check_command(dxu, self.limits)
        return dxu


def go_to(robotarium, driver, x, points, speed=0.1, tolerance=0.02, max_iterations=1000):
    """Drive the robots to `points` [2, N] through `driver`, from poses `x` [3, N] just read.

    For testbeds that do not start the robots at the initial conditions: a proportional
    single-integrator controller (gain 1/s, at most `speed` m/s). Calls `get_poses()` once
    after each `step()`; returns the last poses read and the number of iterations taken
    (0 when every robot is already within `tolerance` m of its point).
    """
    x = np.asarray(x, dtype=float)
    ids = np.arange(x.shape[1])
    taken = 0
    while taken < max_iterations:
        err = np.asarray(points, dtype=float) - x[:2]
        dist = np.hypot(err[0], err[1])
        if (dist <= tolerance).all():
            break
        dxi = err * np.minimum(1.0, speed / np.where(dist > 0, dist, 1.0))
        robotarium.set_velocities(ids, driver.command(dxi, x))
        robotarium.step()
        x = np.array(robotarium.get_poses(), dtype=float)
        taken += 1
    return x, taken
