"""`pushpull robotarium export`: a scenario as a self-contained Robotarium submission.

The script written needs only what the Robotarium provides (numpy, scipy, matplotlib, cvxopt
and rps): the compiled team is embedded as plain data, and pushpull's runtime and driver are
embedded as the numpy-only modules `controller` and `drive` of this package.
"""

from __future__ import annotations

import math
import pprint
from pathlib import Path
from typing import Any

import jinja2

from pushpull.behaviors import BUILTIN_BEHAVIORS
from pushpull.compile import Team, compile_team
from pushpull.errors import Problem, SpecError
from pushpull.output import write_atomic
from pushpull.robotarium import controller, drive
from pushpull.robotarium.drive import Limits, startup_spacing
from pushpull.robotarium.target import (
    BARRIER_GAIN,
    SAFETY_RADIUS,
    WHEEL_MARGIN,
    check_start,
    start_poses,
    startup_seed,
)
from pushpull.run import world_info
from pushpull.spec import Scenario
from pushpull.tracecompare import RUN_FILE, RUN_FORMAT
from pushpull.triggers import (
    After,
    AllInRegion,
    Combined,
    InRegion,
    InScope,
    RoleAbsent,
    RoleState,
    Trigger,
    Urged,
)

TEMPLATES = Path(__file__).resolve().parent.parent / "templates" / "robotarium"
#: The files an export writes into its folder.
EXPORT_FILES = ("main.py", "README.md")


def _unsupported(team: Team, what: str, name: str, role: str, known: list[str]) -> SpecError:
    return SpecError(
        [
            Problem(
                str(team.scenario.file),
                0,
                0,
                f"the exported script implements the built-in {what}s {', '.join(known)} "
                f"only; role '{role}' uses '{name}'",
            )
        ]
    )


#: The triggers the exported script implements (pushpull/robotarium/controller.py).
EXPORTED_TRIGGERS = (Urged, RoleState, RoleAbsent, After, InRegion, AllInRegion)


def _trigger_data(trig: Trigger, team: Team, role: str) -> dict[str, Any]:
    if isinstance(trig, Combined):
        return {"op": trig.op, "children": [_trigger_data(c, team, role) for c in trig.children]}
    if isinstance(trig, InScope):
        raise SpecError(
            [
                Problem(
                    str(team.scenario.file),
                    0,
                    0,
                    "the exported script has no sub-missions; role "
                    f"'{role}' has a transition from a state running one ('{trig.describe()}')",
                )
            ]
        )
    if type(trig) not in EXPORTED_TRIGGERS:
        known = sorted(t.name for t in EXPORTED_TRIGGERS)
        raise _unsupported(team, "trigger", trig.name, role, known)
    params = trig.params.model_dump()
    if isinstance(trig, RoleState):  # a state running a sub-mission: every state inside it
        params["states"] = [team.state_names[i].split(".", 1)[1] for i in trig.ids]
    return {"trigger": trig.name, "params": params}


def team_data(team: Team, seed: int, steps: int) -> dict[str, Any]:
    """The compiled team as plain data (numbers, strings, lists, dicts) for `controller`."""
    world, spec = team.world, team.scenario.spec
    known = sorted(b.name for b in BUILTIN_BEHAVIORS)
    roles = []
    for role in team.roles:
        assemblages = []
        for asm in role.assemblages:
            terms = []
            for gain, beh in zip(asm.gains, asm.behaviors, strict=True):
                if type(beh) not in BUILTIN_BEHAVIORS:
                    raise _unsupported(team, "behaviour", beh.name, role.name, known)
                terms.append(
                    {"behavior": beh.name, "gain": gain, "params": beh.params.model_dump()}
                )
            assemblages.append({"name": asm.name, "terms": terms})
        roles.append(
            {
                "name": role.name,
                "start": role.agents.start,
                "stop": role.agents.stop,
                "states": role.state_names,
                "first_state": role.first_state,
                "initial": role.initial,
                "assemblage_of_state": role.assemblage_of_state.tolist(),
                "assemblages": assemblages,
                "transitions": [
                    {
                        "source": t.source,
                        "target": t.target,
                        "trigger": _trigger_data(t.trigger, team, role.name),
                    }
                    for t in role.transitions
                ],
            }
        )
    state_ids = {
        r.name: {s: r.first_state + i for i, s in enumerate(r.state_names)} for r in team.roles
    }
    return {
        "scenario": spec.name,
        "n_agents": world.n_agents,
        "bounds": [float(v) for v in world.bounds],
        "regions": {
            k: {"center": r.center.tolist(), "radius": float(r.radius)}
            for k, r in world.regions.items()
        },
        "obstacles": [
            {"center": c.tolist(), "radius": float(r)}
            for c, r in zip(world.obstacle_centers, world.obstacle_radii, strict=True)
        ],
        "attributes": {
            k: [None if math.isnan(v) else float(v) for v in vals]
            for k, vals in world.attributes.items()
        },
        "state_ids": state_ids,
        "state_names": team.state_names,
        "urges": team.urges.tolist(),
        "roles": roles,
        "stop_when": None
        if team.stop_when is None
        else _trigger_data(team.stop_when, team, "(stop_when)"),
        "measure": {
            "role": spec.measure.role,
            "start": team.measure_agents.start,
            "stop": team.measure_agents.stop,
            "region": spec.measure.region,
        },
        "motion": {
            "speed": spec.motion.speed,
            "max_speed": spec.motion.max_speed,
            "mode": spec.motion.mode,
        },
        "seed": seed,
        "steps": steps,
    }


def module_body(module) -> str:
    """A standalone module's source without its `from __future__` line (the script has one)."""
    text = Path(module.__file__).read_text()
    return "\n".join(
        ln for ln in text.splitlines() if not ln.startswith("from __future__ import")
    ).strip()


def render(scenario: Scenario, seed: int | None = None, steps: int | None = None) -> dict[str, str]:
    """The files of a submission, by name: main.py and README.md."""
    team = compile_team(scenario)
    spec = scenario.spec
    seed = spec.seed if seed is None else seed
    steps = spec.steps if steps is None else steps
    poses = start_poses(scenario, team.world, seed)
    limits = Limits()
    # The Robotarium runs rps 2.x, whose start-up phase must reach the starts.
    check_start(scenario, team.world, poses, limits, SAFETY_RADIUS, startup_spacing())
    data = team_data(team, seed, steps)
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )
    team_line = ", ".join(f"{r.agents.stop - r.agents.start} {r.name}" for r in team.roles)
    context = {
        "name": spec.name,
        "description": spec.description,
        "scenario_file": str(scenario.file),
        "seed": seed,
        "steps": steps,
        "n_agents": team.world.n_agents,
        "team_line": team_line,
        "seconds": math.ceil(steps * limits.time_step),
        "team": pprint.pformat(data, width=99, sort_dicts=False),
        "world": pprint.pformat(world_info(team), width=99, sort_dicts=False),
        "data_file": RUN_FILE,  # what the exported script writes: declare it as a data file
        "run_format": RUN_FORMAT,
        "startup_spacing": f"{startup_spacing():.2f}",
        "n_marks": team.measure_agents.stop - team.measure_agents.start,
        "poses": pprint.pformat(poses.tolist(), width=99),  # repr: every bit of each float
        "startup_seed": startup_seed(seed),
        "safety_radius": SAFETY_RADIUS,
        "barrier_gain": BARRIER_GAIN,
        "wheel_margin": WHEEL_MARGIN,
        "controller_source": module_body(controller),
        "drive_source": module_body(drive),
    }
    main, readme = EXPORT_FILES
    return {
        main: env.get_template("main.py.j2").render(**context),
        readme: env.get_template("README.md.j2").render(**context),
    }


def export(
    scenario: Scenario, out: Path, seed: int | None = None, steps: int | None = None
) -> list[Path]:
    """Write main.py and README.md into `out`; return their paths."""
    written = []
    for name, text in render(scenario, seed, steps).items():
        path = Path(out) / name
        write_atomic(path, text.encode())
        written.append(path)
    return written
