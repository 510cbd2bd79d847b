"""The gallery's missions, the herding plugin's team and a nested mission on the Robotarium.

Each scenario fits the Robotarium (its arena, its speeds, at most 20 robots, starts that rps
2.x's start-up phase can reach), flies its missions as they are with scaled assemblages, and
exports a submission that passes every generation of the Robotarium's simulator unmodified
(tests/rps_envs.py: each in a virtual environment holding only rps and its dependencies).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from rps_envs import clean_env, simulator_python

from pushpull.cli.tracecompare import load_run
from pushpull.runtime.engine import Runtime
from pushpull.runtime.program import load_program, program_data
from pushpull.spec.compile import compile_team
from pushpull.spec.models import Mission, load_scenario
from pushpull.targets.robotarium import drive
from pushpull.targets.robotarium.drive import Limits
from pushpull.targets.robotarium.export import export, render
from pushpull.targets.robotarium.target import check_start, start_poses
from pushpull.targets.simulator import Simulator

ROOT = Path(__file__).resolve().parent.parent
HERDING = ROOT / "behaviors/pushpull-herding"
SCENARIOS = {
    "sentry": ROOT / "scenarios/robotarium/gallery/sentry.yaml",
    "patrol": ROOT / "scenarios/robotarium/gallery/patrol.yaml",
    "relay": ROOT / "scenarios/robotarium/gallery/relay.yaml",
    "stuck": ROOT / "scenarios/robotarium/gallery/stuck.yaml",
    "nested": ROOT / "scenarios/robotarium/nested/relay.yaml",
    "herding": HERDING / "scenarios/robotarium.yaml",
}
# Where the missions they fly come from: the gallery's, the paper's, the plugin's, the nested
# relay's, each file as it is.
MISSIONS = [ROOT / "missions", HERDING / "missions"]
# Where the scaled assemblages they fly come from.
SCALED = [ROOT / "scenarios/robotarium", HERDING / "scenarios/robotarium"]
DEMO = ROOT / "scenarios/robotarium.yaml"
PASSES = {
    "0.0.0": "No errors in your simulation! Acceptance of your experiment is likely!",
    "1.x": "No errors in your simulation! Acceptance of your experiment is likely!",
    "2.1.0": "No errors or warnings in your simulation!  Your script will run on the Robotarium!",
}
SEED = 23  # a seed the scenarios do not use
# Iterations each exported script runs (after rps 2.x's start-up phase), rather than the
# scenarios' 3000, which would take minutes: with this seed, enough for rps 2.1.0's run to
# reach each mission's own states (VISITS). Full runs pass every generation too
# (docs/robotarium.md).
STEPS = {"sentry": 1200, "patrol": 600, "relay": 700, "stuck": 1400, "nested": 700, "herding": 500}
VISITS = {
    "sentry": ["sentry.Pursue"],
    "patrol": ["sentry.Patrol/Go_b", "sentry.Pursue"],
    "relay": ["shill.AtWp2", "shill.ToGoal"],
    "stuck": ["pusher.BackOff"],
    "nested": ["shill.Relay/Leg2/Wait", "shill.ToGoal"],
    "herding": ["pusher.Collect"],
}


def _missions(mission: Mission):
    yield mission
    for sub in mission.subs.values():
        yield from _missions(sub)


def _within(path: Path, folders: list[Path]) -> bool:
    return any(path.resolve().is_relative_to(f.resolve()) for f in folders)


def test_every_gallery_mission_has_a_robotarium_scenario():
    flown = set()
    for path in SCENARIOS.values():
        for top in load_scenario(path).missions.values():
            flown |= {m.file.resolve() for m in _missions(top)}
    gallery = {f.resolve() for f in (ROOT / "missions/gallery").glob("*.yaml")}
    assert len(gallery) >= 5 and gallery <= flown, sorted(gallery - flown)
    # a plugin behaviour and trigger, and a mission two sub-missions deep
    names = {type(b).__module__ for r in compile_team(load_scenario(SCENARIOS["herding"])).roles
             for a in r.assemblages for b in a.behaviors}  # fmt: skip
    assert "pushpull_herding.cohesion" in names and "pushpull_herding.shepherd" in names
    team = compile_team(load_scenario(SCENARIOS["nested"]))
    assert "shill.Relay/Leg2/Wait" in team.state_names


@pytest.mark.parametrize("name", SCENARIOS)
def test_a_scenario_fits_the_robotarium_and_flies_its_missions_as_they_are(name):
    scenario = load_scenario(SCENARIOS[name])
    team = compile_team(scenario)
    world = team.world
    assert world.bounds == (-1.6, -1.0, 1.6, 1.0)
    assert world.n_agents <= 20
    assert scenario.spec.motion == load_scenario(DEMO).spec.motion  # the Robotarium's speeds
    for seed in range(50):
        poses = start_poses(scenario, world, seed)
        check_start(scenario, world, poses, Limits(), startup=drive.startup_spacing())
    for top in scenario.missions.values():
        for mission in _missions(top):
            assert _within(mission.file, MISSIONS), mission.file
            for asm in mission.assemblages.values():
                where = Path(asm.origin.doc.file)
                assert _within(where, SCALED), (mission.file.name, asm.spec.assemblage, where)


@pytest.mark.parametrize("name", SCENARIOS)
def test_the_team_travels_as_data(name):
    """The team the script reads back from its plain data commands the compiled team's
    velocities at every step of the scenario's run, plugin classes and sub-missions included."""
    scenario = load_scenario(SCENARIOS[name])
    team = compile_team(scenario)
    main = render(scenario)["main.py"]
    compile(main, "main.py", "exec")
    if name == "herding":
        assert "'pushpull_herding.shepherd': (False," in main
    seed, steps = scenario.spec.seed, scenario.spec.steps
    runs = []
    for t in (team, load_program(json.loads(json.dumps(program_data(team))))):
        sim = Simulator(scenario.spec, team.world, seed, [0])
        runs.append(Runtime(t, sim, seed, [0]).run(steps, record=True))
    a, b = runs
    assert np.array_equal(a.trace_pos, b.trace_pos)
    assert np.array_equal(a.trace_state, b.trace_state)


# --- every generation of the Robotarium's simulator -----------------------------------------
def _pairs(session) -> list[tuple[str, str]]:
    """The (scenario, generation) runs the selected tests need."""
    return sorted(
        {
            (item.callspec.params["name"], item.callspec.params["generation"])
            for item in session.items
            if getattr(item, "function", None) is test_each_export_passes_every_generation
        }
    )


@pytest.fixture(scope="module")
def runs(request, tmp_path_factory):
    """One export per scenario, run in each selected generation, two or more at a time."""
    base = tmp_path_factory.mktemp("robotarium-gallery")
    wanted = _pairs(request.session)
    exported = {}
    for name in sorted({n for n, _ in wanted}):
        export(load_scenario(SCENARIOS[name]), base / name, seed=SEED, steps=STEPS[name])
        exported[name] = base / name / "main.py"
    pythons = {g: simulator_python(g) for g in sorted({g for _, g in wanted})}
    env = clean_env(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")

    def run(name: str, generation: str) -> tuple[subprocess.CompletedProcess, Path]:
        here = base / f"{name}-{generation}"
        here.mkdir()
        shutil.copy(exported[name], here / "main.py")  # the script as exported
        out = subprocess.run(
            [str(pythons[generation]), "main.py", "--headless"],
            cwd=here, capture_output=True, text=True, env=env, timeout=600,
        )  # fmt: skip
        return out, here

    pool = ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2))
    futures: dict[tuple[str, str], Future] = {p: pool.submit(run, *p) for p in wanted}
    yield futures
    pool.shutdown(cancel_futures=True)


@pytest.mark.slow
@pytest.mark.parametrize("generation", sorted(PASSES))
@pytest.mark.parametrize("name", SCENARIOS)
def test_each_export_passes_every_generation(runs, name, generation):
    out, here = runs[(name, generation)].result()
    assert out.returncode == 0, out.stderr[-3000:]
    lines = out.stdout.splitlines()
    assert PASSES[generation] in lines, out.stdout[-3000:]
    assert "WARNING" not in out.stdout and "actuator limits" not in out.stdout
    assert "violations boundary 0, collision 0, actuator 0, barrier failures 0" in lines
    if generation == "2.1.0":
        assert "At initial conditions... Starting Experiment" in lines
    record = json.loads((here / "pushpull_run.json").read_text())
    steps = record["outcome"]["steps"]
    assert 0 < steps <= STEPS[name] and len(record["states"]) == len(record["poses"]) == steps + 1
    assert record["scenario"] == load_scenario(SCENARIOS[name]).spec.name
    assert load_run(here / "pushpull_run.json").verdict == PASSES[generation].strip()
    if generation == "2.1.0":  # the run went through what the mission is about
        occupancy = record["outcome"]["time_in_state"]
        unvisited = [s for s in VISITS[name] if occupancy[s] == 0]
        assert not unvisited, f"{unvisited} not reached in {steps} steps: raise STEPS[{name!r}]"
