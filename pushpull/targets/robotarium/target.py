"""The `robotarium` target: pushpull's runtime driving the Robotarium through its library `rps`."""

from __future__ import annotations

from typing import Any

import numpy as np

from pushpull.errors import SpecError
from pushpull.runtime.seeding import PLACEMENT, trial_rng
from pushpull.spec.models import Scenario
from pushpull.targets.interface import HardwareTarget
from pushpull.targets.robotarium.drive import Limits, Rps, find_rps
from pushpull.targets.robotarium.robots import (
    BARRIER_GAIN,
    SAFETY_RADIUS,
    WHEEL_MARGIN,
    RobotariumRobots,
)
from pushpull.targets.simulator import place
from pushpull.world import World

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


class RobotariumTarget(HardwareTarget):
    """One trial on the Robotarium (its simulator, or the testbed when run there): the
    hardware target over `RobotariumRobots`, which the exported script runs too.

    `act` receives displacements per step (m), as every target does; they become velocities
    in m/s over the Robotarium's time step (0.033 s), then the barrier certificate, the
    si-to-uni mapping and the wheel limits (`pushpull.targets.robotarium.drive`). The library moves
    robots only in `step()`, so no watchdog thread is needed: a stalled script moves nothing.
    """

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
        self.rps = rps or find_rps()
        poses = start_poses(scenario, world, seed, trial)
        robots = RobotariumRobots(
            self.rps,
            poses,
            world.bounds,
            {k: {"center": r.center, "radius": r.radius} for k, r in world.regions.items()},
            startup_seed(seed, trial),
            show=show,
            safety_radius=safety_radius,
            barrier_gain=barrier_gain,
            margin=margin,
            on_limits=lambda limits: check_start(scenario, world, poses, limits, safety_radius),
            obstacles=[
                {"center": c, "radius": float(r)}
                for c, r in zip(world.obstacle_centers, world.obstacle_radii, strict=True)
            ],
        )
        super().__init__(robots)
        self.robots = robots
        self.poses = poses

    def reset(self) -> None:
        library = f"rps {self.rps.version} ({self.rps.generation})"
        check_start(
            self.scenario,
            self.world,
            self.poses,
            Limits(),
            self.robots.safety_radius,
            self.rps.startup,
            library,
        )
        super().reset()

    def report(self) -> dict[str, Any]:
        """What the run did on the Robotarium (see `RobotariumRobots.report`)."""
        return self.robots.report()

    def __getattr__(self, name: str) -> Any:
        # The robots' counts and parts (get_poses_calls, step_calls, to_start, robotarium, ...).
        if name == "robots":
            raise AttributeError(name)
        return getattr(self.robots, name)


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


def robotarium_target(scenario, seed: int | None = None, trial: int = 0, show: bool = False):
    """The compiled team of `scenario` and a RobotariumTarget for it (raises RpsMissing)."""
    from pushpull.spec.compile import compile_team

    rps = find_rps()
    team = compile_team(scenario)
    seed = scenario.spec.seed if seed is None else seed
    return team, RobotariumTarget(scenario, team.world, seed, trial=trial, show=show, rps=rps)
