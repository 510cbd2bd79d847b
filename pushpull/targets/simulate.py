"""Running a scenario in the simulator, and summarising the outcome."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from pushpull.errors import Problem, SpecError
from pushpull.runtime.engine import RunResult, Runtime
from pushpull.spec.compile import Team, compile_team
from pushpull.spec.models import Scenario, load_mission, load_scenario
from pushpull.spec.reading import display_path
from pushpull.spec.registry import Registry
from pushpull.targets.interface import Target
from pushpull.targets.simulator import Simulator


def default_scenario_for(mission_file: Path, at: tuple[int, int] = (1, 1)) -> Path:
    """The scenario a mission runs in when none is named: scenarios/default.yaml of its project.

    When there is none, the error is located at `at` (line, column) of the mission file.
    """
    candidates = list(
        dict.fromkeys(
            [
                mission_file.resolve().parent.parent / "scenarios" / "default.yaml",
                Path.cwd().resolve() / "scenarios" / "default.yaml",
            ]
        )
    )
    for c in candidates:
        if c.is_file():
            return c
    looked = " or ".join(display_path(c) for c in candidates)
    raise SpecError(
        [
            Problem(
                display_path(mission_file),
                *at,
                f"no scenario to fly this mission in: there is no {looked}; "
                "name one with --scenario FILE",
            )
        ]
    )


def scenario_with_mission(
    mission_file: Path, scenario_file: Path | None, registry: Registry | None = None
) -> Scenario:
    """Load the scenario with `mission_file` flying its role in place of the scenario's own."""
    mission = load_mission(mission_file, registry)
    scenario_file = scenario_file or default_scenario_for(
        mission_file, mission.doc.where(("role",))
    )
    scenario = load_scenario(scenario_file, registry)
    if mission.role is None:
        raise SpecError(
            [mission.doc.problem((), "a mission flown in a scenario names its role: add 'role:'")]
        )
    if mission.role not in scenario.spec.team:
        roles = ", ".join(scenario.spec.team)
        raise SpecError(
            [
                mission.doc.problem(
                    ("role",),
                    f"role '{mission.role}' is not in the team of {scenario_file} (roles: {roles})",
                )
            ]
        )
    return load_scenario(scenario_file, registry, override={mission.role: mission_file})


def simulate(
    scenario: Scenario,
    seed: int | None = None,
    trials: int | list[int] = 1,
    steps: int | None = None,
    record: bool = False,
    team: Team | None = None,
    on_step=None,
    target: Target | None = None,
    vectors: list[int] | None = None,
    stop: bool = True,
    watch=None,
) -> tuple[Team, RunResult]:
    """Run `trials` trials (a count, or the trial indices) of a scenario in one batch.

    `target` drives something other than the simulator (built for `team`, with one trial per
    index: a hardware target takes trials=1). `vectors` names robots whose behaviours' vectors
    are recorded at every step (see pushpull/outputs/vectors.py). `stop=False` runs the full step
    limit whatever the scenario's `stop_when` says. `watch` is called at every step (see
    Runtime.run): the live view.
    """
    indices = list(range(trials)) if isinstance(trials, int) else list(trials)
    if target is None:  # before compiling: a team too big for memory is not even built
        check_memory(scenario, len(indices), steps or scenario.spec.steps, record)
    team = team or compile_team(scenario)
    if not stop:
        team = dataclasses.replace(team, stop_when=None)
    seed = scenario.spec.seed if seed is None else seed
    if target is not None and target.batch != len(indices):
        raise ValueError(f"the target runs {target.batch} trial(s) at once, not {len(indices)}")
    sim = target if target is not None else Simulator(scenario.spec, team.world, seed, indices)
    result = Runtime(team, sim, seed, indices).run(
        steps or scenario.spec.steps, record=record, on_step=on_step, vectors=vectors, watch=watch
    )
    return team, result


def check_memory(scenario: Scenario, batch: int, steps: int, record: bool) -> None:
    """Refuse (`TooBig`, at the scenario's team) a batch that would not fit in free memory."""
    from pushpull.spec.admission import admit, estimate_run

    n = sum(rs.count for rs in scenario.spec.team.values())
    admit(
        estimate_run(scenario, batch, steps, record=record, csv=record and batch == 1),
        scenario.doc.problem(("team",), "", key=True),
        f"running {batch} trial{'s' if batch > 1 else ''} of {n:,} robots"
        + (f" for {steps:,} recorded steps" if record else ""),
        "Give fewer robots"
        + (", fewer --steps, or leave out --out and --animate" if record else "")
        + (", or fewer trials at once" if batch > 1 else ""),
    )


def summarize(team: Team, result: RunResult, trial: int = 0, **extra: Any) -> dict[str, Any]:
    """The summary of one trial of a run, as plain JSON-ready data."""
    spec = team.scenario.spec
    first = int(result.all_in_step[trial])
    per_state: dict[str, dict[str, int]] = {}
    for role in team.roles:
        per_state[role.name] = {
            s: int(result.occupancy[trial, role.first_state + i])
            for i, s in enumerate(role.state_names)
        }
    return {
        **extra,
        "scenario": spec.name,
        "scenario_file": str(team.scenario.file),
        "seed": result.seed,
        "trial": result.trials[trial],
        "steps": int(result.steps_run[trial]),
        "step_limit": result.step_limit,
        "measure_role": spec.measure.role,
        "measure_region": spec.measure.region,
        "marks": result.n_measured,
        "marks_in_goal": int(result.in_region[trial]),
        "all_in_goal_step": first if first >= 0 else None,
        "time_in_state": per_state,
        "team": {r.name: r.agents.stop - r.agents.start for r in team.roles},
        "world": world_info(team),
    }


def world_info(team: Team) -> dict[str, Any]:
    """The arena, regions, obstacles and roles, so that a run's files describe themselves."""
    w = team.world
    return {
        "bounds": list(w.bounds),
        "regions": {
            k: {"center": r.center.tolist(), "radius": r.radius} for k, r in w.regions.items()
        },
        "obstacles": [
            {"center": c.tolist(), "radius": float(r)}
            for c, r in zip(w.obstacle_centers, w.obstacle_radii, strict=True)
        ],
        "roles": {k: [s.start, s.stop] for k, s in w.roles.items()},
        "states": {r.name: r.state_names for r in team.roles},
        "fsa": {r.name: fsa_data(r) for r in team.roles},
        "step_seconds": team.scenario.spec.motion.step_seconds,
        "transitions": {r.name: transition_data(r) for r in team.roles},
    }


def transition_data(role) -> list[dict[str, str]]:
    """A role's transitions in the order the runtime tries them (the index a recording gives
    for the transition that fired): from and to state, and the trigger's text."""
    first = role.first_state
    return [
        {
            "from": role.state_names[t.source - first],
            "to": role.state_names[t.target - first],
            "trigger": t.trigger.describe(),
        }
        for t in role.transitions
    ]


def fsa_data(role) -> dict[str, Any]:
    """A role's FSA as the diagram module's graph in JSON form, so that the replay page can
    draw it from the run's files alone (pushpull.views.diagram.graph.graph_from_data reads it)."""
    from pushpull.views.diagram.graph import graph_data, mission_graph

    return graph_data(mission_graph(role.mission, triggers=role.bound))
