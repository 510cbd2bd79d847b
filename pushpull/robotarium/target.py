"""The `robotarium` target: pushpull's runtime driving the Robotarium through its library `rps`."""

from __future__ import annotations

import contextlib
import io
from dataclasses import asdict
from typing import Any

import numpy as np

from pushpull.errors import SpecError
from pushpull.robotarium.drive import (
    Driver,
    Limits,
    Rps,
    draw_regions,
    find_rps,
    go_to,
    make_robotarium,
    startup_iterations,
)
from pushpull.seeding import PLACEMENT, trial_rng
from pushpull.sim import place
from pushpull.spec import Scenario
from pushpull.world import World

# m between centres the barrier keeps: the collision points of 1.x and 2.x (0.025 m ahead of
# the centres, a collision within 0.135 m) stay apart whatever the headings from
# 0.135 + 2 * 0.025 = 0.185 m; 0.015 m more for what one step of a unicycle can lose.
SAFETY_RADIUS = 0.2
BARRIER_GAIN = 100.0  # the library's default
WHEEL_MARGIN = 0.98  # commands stay within 98% of each limit
STARTUP = 2  # the random stream seeding the library's start-up phase (PLACEMENT 0, NOISE 1)


def startup_seed(seed: int, trial: int = 0) -> int:
    """The seed given to `random` and `numpy.random` while the library starts a trial."""
    return int(np.random.SeedSequence(seed, spawn_key=(trial, STARTUP)).generate_state(1)[0])


def start_poses(scenario: Scenario, world: World, seed: int, trial: int = 0) -> np.ndarray:
    """[3, N] start poses: the simulator's placement, each robot facing the measured region."""
    xy = place(scenario.spec, world, trial_rng(seed, trial, PLACEMENT))
    center = world.regions[scenario.spec.measure.region].center
    heading = np.arctan2(center[1] - xy[:, 1], center[0] - xy[:, 0])
    return np.vstack([xy.T, heading])


def check_start(
    scenario: Scenario,
    world: World,
    poses: np.ndarray,
    limits: Limits,
    safety_radius: float = SAFETY_RADIUS,
    startup: float | None = None,
    library: str = "rps 2.x",
) -> None:
    """Raise a located SpecError unless the arena and the start poses suit the Robotarium.

    Robots start at least `safety_radius` apart and that far from the arena's edges, and,
    where the library drives them to their starts itself (rps 2.x), `startup` metres apart
    (`drive.startup_spacing`). Every pair too close is named.
    """
    doc = scenario.doc
    bx, by, bw, bh = limits.boundaries
    xmin, ymin, xmax, ymax = world.bounds
    eps = 1e-9
    if xmin < bx - eps or ymin < by - eps or xmax > bx + bw + eps or ymax > by + bh + eps:
        raise SpecError(
            [
                doc.problem(
                    ("arena",),
                    f"the arena x in [{xmin:g}, {xmax:g}], y in [{ymin:g}, {ymax:g}] does not fit "
                    f"the Robotarium's x in [{bx:g}, {bx + bw:g}], y in [{by:g}, {by + bh:g}]; "
                    f"set arena: {{width: {bw:g}, height: {bh:g}, origin: [{bx:g}, {by:g}]}} "
                    "or smaller",
                )
            ]
        )
    roles = {i: role for role, sl in world.roles.items() for i in range(sl.start, sl.stop)}
    x, y = poses[0], poses[1]
    wall = safety_radius / 2
    problems = []
    for i in range(poses.shape[1]):
        if not (xmin + wall <= x[i] <= xmax - wall and ymin + wall <= y[i] <= ymax - wall):
            problems.append(
                doc.problem(
                    ("team", roles[i], "placement"),
                    f"robot {i} ({roles[i]}) starts at ({x[i]:.3f}, {y[i]:.3f}), closer than "
                    f"{wall:g} m to the arena's edge (the barrier's margin); "
                    "move its 'at' point inward",
                )
            )
    need = max(safety_radius, startup or 0.0)
    why = (
        f"{library} drives the robots from their chargers to their starts and can finish only "
        f"with starts at least {need:.2f} m apart"
        if startup and startup >= safety_radius
        else f"the Robotarium's barrier needs at least {need:g} m"
    )
    n = poses.shape[1]
    for i in range(n):
        for j in range(i + 1, n):
            d = float(np.hypot(x[i] - x[j], y[i] - y[j]))
            if d < need:
                problems.append(
                    doc.problem(
                        ("team", roles[j], "placement"),
                        f"robots {i} ({roles[i]}) and {j} ({roles[j]}) start {d:.3f} m apart; "
                        f"{why}: give each robot its own 'at' point, that far from the others "
                        "(allowing for the jitter)",
                    )
                )
    if problems:
        raise SpecError(problems)


class RobotariumTarget:
    """One trial on the Robotarium (its simulator, or the testbed when run there).

    `act` receives displacements per step (m), as every target does; it divides them by the
    Robotarium's time step (0.033 s) to get velocities in m/s, then applies the barrier
    certificate, the si-to-uni mapping and the wheel limits (see `pushpull.robotarium.drive`).
    `sense` calls `get_poses()` once per `step()`; nothing here sleeps.
    """

    batch = 1

    def __init__(
        self,
        scenario: Scenario,
        world: World,
        seed: int,
        trial: int = 0,
        show: bool = False,
        rps: Rps | None = None,
        safety_radius: float = SAFETY_RADIUS,
        barrier_gain: float = BARRIER_GAIN,
        margin: float = WHEEL_MARGIN,
    ):
        self.scenario = scenario
        self.world = world
        self.seed = seed
        self.trial = trial
        self.show = show
        self.rps = rps or find_rps()
        self.safety_radius = safety_radius
        self.barrier_gain = barrier_gain
        self.margin = margin
        self.robotarium = None
        self.driver: Driver | None = None
        self._poses: np.ndarray | None = None
        self._fresh = False  # whether get_poses() may be called (a step() came after the last)
        self.get_poses_calls = 0
        self.step_calls = 0
        self.to_start = 0  # iterations go_to took to bring the robots to their starts
        self.startup_iterations = 0  # iterations the library's start-up phase took
        self.startup_output: list[str] = []  # what the library printed while starting

    def reset(self) -> None:
        poses = start_poses(self.scenario, self.world, self.seed, self.trial)
        library = f"rps {self.rps.version} ({self.rps.generation})"
        check_start(
            self.scenario,
            self.world,
            poses,
            Limits(),
            self.safety_radius,
            self.rps.startup,
            library,
        )
        n = poses.shape[1]
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed):
            self.robotarium = make_robotarium(
                self.rps,
                seed=startup_seed(self.seed, self.trial),
                number_of_robots=n,
                show_figure=self.show,
                sim_in_real_time=False,
                initial_conditions=poses.copy(),
            )
        self.startup_output = [ln for ln in printed.getvalue().splitlines() if ln.strip()]
        self.startup_iterations = startup_iterations(self.robotarium)
        limits = Limits.of(self.robotarium, library)
        check_start(self.scenario, self.world, poses, limits, self.safety_radius)
        self.driver = Driver(
            self.rps,
            limits,
            self.world.bounds,
            safety_radius=self.safety_radius,
            barrier_gain=self.barrier_gain,
            margin=self.margin,
        )
        if self.show:
            draw_regions(
                self.robotarium,
                {
                    k: {"center": r.center, "radius": r.radius}
                    for k, r in self.world.regions.items()
                },
            )
        self.get_poses_calls = 1
        self.step_calls = 0
        x = np.array(self.robotarium.get_poses(), dtype=float)
        # As the exported script does: where the library left the robots off their starts
        # (2.x stops within a few cm of them), drive them there first.
        self._poses, self.to_start = go_to(self.robotarium, self.driver, x, poses[:2])
        self.get_poses_calls += self.to_start
        self.step_calls += self.to_start
        self._fresh = False

    def sense(self) -> np.ndarray:
        if self.robotarium is None or self.driver is None:
            raise RuntimeError("RobotariumTarget.sense() before reset()")
        if self._fresh:
            self._poses = np.array(self.robotarium.get_poses(), dtype=float)
            self.get_poses_calls += 1
            self._fresh = False
            self.driver.stats.check_poses(self._poses, self.driver.limits)
        assert self._poses is not None
        return self._poses[:2].T[None].copy()

    def act(self, velocity: np.ndarray, active: np.ndarray) -> None:
        if self._poses is None or self._fresh or self.driver is None:
            raise RuntimeError("RobotariumTarget.act() needs a sense() since the last act()")
        dxi = np.asarray(velocity, dtype=float)[0].T / self.driver.limits.time_step
        if not bool(np.asarray(active)[0]):
            dxi = np.zeros_like(dxi)
        dxu = self.driver.command(dxi, self._poses)
        n = dxu.shape[1]
        self.robotarium.set_velocities(np.arange(n), dxu.copy())
        self.robotarium.step()
        self.step_calls += 1
        self._fresh = True

    def report(self) -> dict[str, Any]:
        """What the run did on the Robotarium: library, limits, commands, violations.

        Runs the library's own end-of-script check (`debug()` or `call_at_scripts_end()`),
        keeping what it prints under `library_report`.
        """
        if self.robotarium is None or self.driver is None:
            raise RuntimeError("RobotariumTarget.report() before a run")
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            self.rps.finish(self.robotarium)
        st, lim = self.driver.stats, self.driver.limits
        return {
            "library": {
                "distribution": "robotarium-python-simulator",
                "version": self.rps.version,
                "generation": self.rps.generation,
                "end_call": self.rps.finish_name,
            },
            "iterations": st.iterations,
            "startup_iterations": self.startup_iterations,
            "to_start": self.to_start,
            "testbed_seconds": round((self.startup_iterations + st.iterations) * lim.time_step, 1),
            "limits": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(lim).items()},
            "barrier": {"safety_radius": self.safety_radius, "gain": self.barrier_gain},
            "factories": st.used,
            "commands": {
                "max_linear": st.max_linear,
                "max_angular": st.max_angular,
                "max_wheel": st.max_wheel,
            },
            "violations": {
                "boundary": st.boundary,
                "collision": st.collision,
                "actuator": st.actuator,
                "barrier_failures": st.barrier_failures,
            },
            "closest_approach": _finite(st.closest),
            "closest_to_wall": _finite(st.closest_wall),
            "startup_output": self.startup_output,
            "library_report": [ln for ln in out.getvalue().splitlines() if ln.strip()],
        }


def _finite(value: float) -> float | None:
    """JSON has no infinity: None where nothing was measured (a single robot, no wall seen)."""
    return value if np.isfinite(value) else None


def _m(value: float | None) -> str:
    return "-" if value is None else f"{value:.3f} m"


def _points(limits: dict[str, Any]) -> str:
    off = limits["collision_offset"]
    return f"points {off:g} m ahead of the centres" if off else "centres"


def format_report(block: dict[str, Any]) -> str:
    """The report's lines for the text summary."""
    lib, lim, cmd, v = block["library"], block["limits"], block["commands"], block["violations"]
    startup = block.get("startup_iterations", 0)
    more = f" (+ {startup} starting up)" if startup else ""
    lines = [
        f"robotarium rps {lib['version']} ({lib['generation']} API), {block['iterations']} "
        f"iterations{more} = {block['testbed_seconds']} s on the testbed",
        f"violations boundary {v['boundary']}, collision {v['collision']}, actuator "
        f"{v['actuator']}, barrier failures {v['barrier_failures']}",
        f"commands   |v| <= {cmd['max_linear']:.3f} of {lim['max_linear']:.3f} m/s, "
        f"|w| <= {cmd['max_angular']:.2f} of {lim['max_angular']:.2f} rad/s, "
        f"wheels <= {cmd['max_wheel']:.2f} of {lim['max_wheel']:.2f} rad/s",
        f"closest    {_m(block['closest_approach'])} between {_points(lim)} (collision at "
        f"{lim['collision_diameter']:g} m), {_m(block['closest_to_wall'])} to the boundary",
    ]
    lines += [f"rps says   {ln.strip()}" for ln in block["library_report"]]
    return "\n".join(lines)
