"""The Robotarium target, its scenario, and exported submissions, in the installed `rps`."""

from __future__ import annotations

import ast
import importlib.util
import json
import subprocess
import sys
import types
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pytest
import yaml

from pushpull.cli.main import main
from pushpull.errors import SpecError
from pushpull.runtime.bundle import modules
from pushpull.runtime.engine import Runtime
from pushpull.runtime.program import load_program, program_data
from pushpull.spec.compile import compile_team
from pushpull.spec.models import load_scenario
from pushpull.targets.robotarium import drive
from pushpull.targets.robotarium.drive import Limits, RpsMissing, find_rps, go_to, limit_unicycle
from pushpull.targets.robotarium.export import render
from pushpull.targets.robotarium.target import check_start, robotarium_target, start_poses
from pushpull.targets.simulator import Simulator

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios/robotarium.yaml"
VARIANTS = [SCENARIO, *(ROOT / "scenarios/robotarium").glob("*-*.yaml")]
rps = pytest.importorskip("rps.robotarium", reason="robotarium-python-simulator not installed")


def _cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "pushpull", *args], cwd=cwd, capture_output=True, text=True
    )


# --- the library and the driver -------------------------------------------------------------
def test_installed_library_is_found_with_its_generation():
    lib = find_rps()
    assert lib.version == version("robotarium-python-simulator")
    if hasattr(lib.Robotarium, "debug"):
        assert lib.finish_name == "debug"
    else:
        assert (lib.generation, lib.finish_name) == ("2020", "call_at_scripts_end")
        assert lib.barrier_name == "create_single_integrator_barrier_certificate_with_boundary"


class _Robotarium2x:
    """The class constants of rps 2.1.0's ARobotarium (GTernal), as that library spells them."""

    TIME_STEP = 0.033
    MAX_LINEAR_VELOCITY = 0.2
    ROBOT_DIAMETER = 0.11
    WHEEL_RADIUS = 0.016
    BASE_LENGTH = 0.11
    COLLISION_DIAMETER = 0.135
    COLLISION_OFFSET = 0.025
    BOUNDARIES = np.array([-1.6, 1.6, -1.0, 1.0])
    MAX_WHEEL_VELOCITY = MAX_LINEAR_VELOCITY / WHEEL_RADIUS
    MAX_ANGULAR_VELOCITY = 2.0 * (WHEEL_RADIUS / ROBOT_DIAMETER) * MAX_WHEEL_VELOCITY


def test_the_current_generation_is_told_apart(monkeypatch):
    calls = []

    class Robotarium(_Robotarium2x):
        def debug(self):
            calls.append("debug")

    def barrier(safety_radius=0.15, barrier_gain=100.0, magnitude_limit=0.2, boundary_points=None):
        return lambda dxi, x: dxi

    fake = {
        "rps.robotarium": types.SimpleNamespace(Robotarium=Robotarium),
        "rps.utilities.barrier_certificates": types.SimpleNamespace(
            create_si_barrier_certificate_with_boundary=barrier
        ),
        "rps.utilities.transformations": types.SimpleNamespace(
            create_si_to_uni_dynamics=lambda linear_velocity_gain=1, angular_velocity_limit=3.1: (
                lambda dxi, x: dxi
            )
        ),
    }
    monkeypatch.setattr(drive, "_import", fake.__getitem__)
    lib = find_rps()
    assert (lib.generation, lib.finish_name) == ("2.x", "debug")
    lib.finish(Robotarium())
    assert calls == ["debug"]
    d = drive.Driver(lib, Limits(), (-1.6, -1.0, 1.6, 1.0))
    assert d.stats.used["create_si_barrier_certificate_with_boundary"]["safety_radius"] == 0.2


def test_uppercase_class_constants_are_read():
    """2.x spells its limits as class constants: the wheel base is 0.11 m, not the 0.105 default."""
    lim = Limits.of(_Robotarium2x())
    assert (lim.base_length, lim.time_step, lim.max_wheel) == (0.11, 0.033, 12.5)
    assert (lim.collision_offset, lim.collision_diameter) == (0.025, 0.135)
    assert lim.boundaries == (-1.6, -1.0, 3.2, 2.0)
    # a turn the 0.105 m base allows takes a wheel over 12.5 rad/s on the 0.11 m one
    dxu = limit_unicycle(np.array([[0.15], [3.0]]), Limits(), margin=1.0)
    assert np.abs(lim.wheels(dxu)).max() > lim.max_wheel
    assert np.abs(lim.wheels(limit_unicycle(dxu, lim, margin=1.0))).max() <= 12.5 + 1e-9


def test_a_library_without_a_limit_is_refused_by_name():
    class Partial(_Robotarium2x):
        BASE_LENGTH = None
        BOUNDARIES = "everywhere"

    with pytest.raises(RpsMissing, match=r"rps 9\.9.*BASE_LENGTH or base_length.*BOUNDARIES"):
        Limits.of(Partial(), "rps 9.9 (2.x)")


def test_collisions_follow_the_librarys_rule():
    """Face to face 0.17 m apart: a collision for 1.x/2.x (points 0.025 m ahead within 0.135 m)."""
    x = np.array([[0.0, 0.17], [0.0, 0.0], [0.0, np.pi]])
    offset_rule, centre_rule = drive.DriveStats(), drive.DriveStats()
    offset_rule.check_poses(x, Limits.of(_Robotarium2x()))
    centre_rule.check_poses(x, Limits())
    assert (offset_rule.collision, centre_rule.collision) == (1, 0)
    assert offset_rule.closest == pytest.approx(0.12)
    assert centre_rule.closest == pytest.approx(0.17)


def test_a_barrier_that_warns_and_stops_is_counted(monkeypatch):
    """2.x's barrier returns zeros with a warning where its QP fails, instead of raising."""
    import warnings

    def barrier(safety_radius=0.15, barrier_gain=100.0, magnitude_limit=0.2, boundary_points=None):
        def certify(dxi, x):
            warnings.warn("create_si_barrier_certificate_with_boundary: QP failed.", stacklevel=2)
            return np.zeros_like(dxi)

        return certify

    lib = drive.Rps(
        "2.x", "2.1.0", _Robotarium2x, barrier, "b", lambda **kw: lambda d, x: d, "debug"
    )
    d = drive.Driver(lib, Limits.of(_Robotarium2x()), (-1.6, -1.0, 1.6, 1.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the counted warning is not passed on
        d.command(np.ones((2, 3)) * 0.1, np.zeros((3, 3)))
    assert d.stats.barrier_failures == 1


def test_missing_library_says_what_to_install(monkeypatch, capsys):
    def no_rps(name):
        raise ImportError(f"No module named '{name.split('.')[0]}'")

    monkeypatch.setattr(drive, "_import", no_rps)
    with pytest.raises(RpsMissing, match=r"pip install 'pushpull-robotics\[robotarium\]'"):
        find_rps()
    mission = str(ROOT / "missions/mark.yaml")
    code = main(["mission", "run", mission, "--scenario", str(SCENARIO), "--target", "robotarium"])
    err = capsys.readouterr().err
    assert code == 2
    assert "robotarium-python-simulator" in err and "Traceback" not in err


def test_limit_unicycle_keeps_the_curvature_within_every_limit():
    lim = Limits()
    dxu = np.array([[0.2, 0.1, -0.19, 0.05, 0.0], [3.0, -0.5, 2.0, 0.1, 9.0]])
    out = limit_unicycle(dxu, lim, margin=0.98)
    assert (np.abs(lim.wheels(out)) <= 0.98 * lim.max_wheel + 1e-12).all()
    assert (np.abs(out[0]) <= 0.98 * lim.max_linear + 1e-12).all()
    assert (np.abs(out[1]) <= 0.98 * lim.max_angular + 1e-12).all()
    moving = dxu[0] != 0
    assert np.allclose(out[1, moving] / out[0, moving], dxu[1, moving] / dxu[0, moving])
    assert np.array_equal(out[:, 3], dxu[:, 3])  # within the limits: untouched
    assert np.sign(out[1, 4]) == 1 and out[0, 4] == 0


def test_limits_are_read_from_the_robotarium():
    r = rps.Robotarium(
        number_of_robots=2,
        show_figure=False,
        sim_in_real_time=False,
        initial_conditions=np.array([[0.0, 0.5], [0.0, 0.0], [0.0, 0.0]]),
    )
    lim = Limits.of(r)
    assert lim.time_step == r.time_step
    assert lim.max_wheel == pytest.approx(r.max_linear_velocity / r.wheel_radius)
    assert lim.boundaries == tuple(float(v) for v in r.boundaries)


def test_go_to_reaches_the_start_calling_get_poses_once_per_step():
    start = np.array([[-0.5, 0.0, 0.5], [0.0, 0.3, 0.0], [0.0, 1.0, 2.0]])
    r = rps.Robotarium(
        number_of_robots=3, show_figure=False, sim_in_real_time=False, initial_conditions=start
    )
    d = drive.Driver(find_rps(), Limits.of(r), (-1.6, -1.0, 1.6, 1.0))
    x = np.array(r.get_poses())
    points = np.array([[-0.3, 0.1, 0.6], [0.2, 0.4, -0.2]])
    x, taken = go_to(r, d, x, points, max_iterations=600)  # rps asserts on a second get_poses()
    assert 0 < taken < 600
    assert np.hypot(*(x[:2] - points)).max() <= 0.02
    assert d.stats.actuator == 0 and d.stats.collision == 0
    assert go_to(r, d, x, points)[1] == 0


# --- the scenario -------------------------------------------------------------------------
def test_the_demonstrations_fly_the_papers_missions_with_scaled_assemblages():
    scaled_dir = ROOT / "scenarios/robotarium/assemblages"
    for f in [SCENARIO, *sorted((ROOT / "scenarios/robotarium").glob("*.yaml"))]:
        sc = load_scenario(f)
        for role, m in sc.missions.items():
            assert m.file == (ROOT / f"missions/{role}.yaml").resolve()
            for name, a in m.assemblages.items():
                assert Path(a.origin.doc.file).resolve().parent == scaled_dir, (f, role, name)


# Gains the paper's world calibrates against Tables 1-2 where the scan is ambiguous (1 [?]);
# the demonstration keeps the likely reading it was measured with (docs/robotarium.md).
_CALIBRATED_GAINS = {("FollowShill", "Repel(pusher)"), ("FollowShill", "AvoidObstacle")}


def test_scaled_assemblages_change_parameters_only():
    for f in sorted((ROOT / "assemblages").glob("*.yaml")):
        paper = yaml.safe_load(f.read_text())
        scaled = yaml.safe_load((ROOT / "scenarios/robotarium/assemblages" / f.name).read_text())
        assert scaled["assemblage"] == paper["assemblage"]

        def strip(a):
            out = []
            for b in a["behaviors"]:
                term = {k: v for k, v in b.items() if k != "params"}
                if (a["assemblage"], b.get("label", b["behavior"])) in _CALIBRATED_GAINS:
                    term.pop("gain")
                out.append(term)
            return out

        assert strip(scaled) == strip(paper)
        for b in scaled["behaviors"]:
            if (scaled["assemblage"], b.get("label", b["behavior"])) in _CALIBRATED_GAINS:
                assert b["gain"] == 1.0
        for b_paper, b_scaled in zip(paper["behaviors"], scaled["behaviors"], strict=True):
            assert set(b_scaled.get("params", {})) == set(b_paper.get("params", {}))


@pytest.mark.parametrize("path", VARIANTS, ids=lambda p: p.stem)
def test_variants_fit_the_robotarium_for_many_seeds(path):
    scenario = load_scenario(path)
    world = compile_team(scenario).world
    assert world.bounds == (-1.6, -1.0, 1.6, 1.0)
    assert scenario.spec.team["mark"].count == 3 and scenario.spec.team["pusher"].count == 1
    for seed in range(200):
        poses = start_poses(scenario, world, seed)
        check_start(scenario, world, poses, Limits(), startup=drive.startup_spacing())


def test_startup_spacing_is_that_of_rps_2():
    """0.15 + 2 x 0.05 between look-ahead points, 2 x 0.05 for turning, 2 x 0.02 stopping error."""
    assert drive.startup_spacing() == pytest.approx(0.39)

    def wider(barrier_gain=100, safety_radius=0.2, projection_distance=0.05):
        return None

    assert drive.startup_spacing(wider) == pytest.approx(0.44)


def test_starts_the_startup_phase_cannot_reach_are_refused_naming_the_robots(write):
    """The layout of earlier releases (starts 0.25-0.3 m apart) hangs rps 2.x's start-up phase."""
    data = yaml.safe_load(SCENARIO.read_text())
    for role in data["team"].values():
        role["mission"] = str(ROOT / "scenarios" / role["mission"])
    data["assemblages"] = [str(ROOT / "scenarios" / a) for a in data["assemblages"]]
    data["team"]["mark"]["placement"]["at"] = [[-1.05, 0.15], [-0.75, 0.2], [-0.8, -0.2]]
    data["team"]["shill"]["placement"]["at"] = [[-1.05, -0.2]]
    data["team"]["pusher"]["placement"]["at"] = [[-1.25, 0.0]]
    sc = load_scenario(write("tight.yaml", yaml.safe_dump(data, sort_keys=False)))
    world = compile_team(sc).world
    poses = start_poses(sc, world, 1)
    check_start(sc, world, poses, Limits())  # fine where the library places the robots itself
    with pytest.raises(SpecError) as err:
        check_start(sc, world, poses, Limits(), startup=drive.startup_spacing())
    text = str(err.value)
    assert "robots 0 (mark) and 4 (pusher)" in text and "robots 2 (mark) and 3 (shill)" in text
    assert "0.39 m apart" in text and "tight.yaml:" in text
    out = _cli("robotarium", "export", "--scenario", str(sc.file), "-o", str(sc.file.parent / "o"))
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "robots 0 (mark) and 4 (pusher) start 0.2" in out.stderr
    assert not (sc.file.parent / "o" / "main.py").exists()


def test_more_robots_than_the_robotarium_has_are_refused_at_the_team(write):
    """21 robots, whose starts the start-up phase could reach: the Robotarium runs 20."""
    data = yaml.safe_load(SCENARIO.read_text())
    for role in data["team"].values():
        role["mission"] = str(ROOT / "scenarios" / role["mission"])
    data["assemblages"] = [str(ROOT / "scenarios" / a) for a in data["assemblages"]]
    xs = (-1.35, -0.9, -0.45, 0.0, 0.45, 0.9, 1.35)
    lattice = [[x, y] for y in (-0.75, -0.25, 0.25, 0.75) for x in xs]
    data["team"]["mark"].update(
        count=19, placement={"at": lattice[:19]}, attributes={"threshold": 1}
    )
    data["team"]["shill"]["placement"] = {"at": [lattice[19]]}
    data["team"]["pusher"]["placement"] = {"at": [lattice[20]]}
    path = write("crowd.yaml", yaml.safe_dump(data, sort_keys=False))
    sc = load_scenario(path)
    world = compile_team(sc).world
    check_start(sc, world, start_poses(sc, world, 1), Limits(), startup=drive.startup_spacing())
    with pytest.raises(SpecError) as err:
        render(sc)
    (p,) = err.value.problems
    team_line = path.read_text().splitlines().index("team:") + 1
    assert (p.file, p.line) == (str(path), team_line)
    assert "the team has 21 robots (19 mark, 1 shill, 1 pusher)" in p.message
    assert "at most 20" in p.message


def test_a_run_longer_than_the_robotarium_allows_is_refused(write):
    """15 minutes: the scenario's step limit at its line, or the --steps given."""
    text = SCENARIO.read_text().replace("../missions/", f"{ROOT}/missions/")
    text = text.replace("[robotarium/assemblages]", f"[{ROOT}/scenarios/robotarium/assemblages]")
    path = write("long.yaml", text.replace("steps: 3000", "steps: 30000"))
    out = _cli("robotarium", "export", "--scenario", str(path), "-o", str(path.parent / "o"))
    assert out.returncode == 2 and "Traceback" not in out.stderr
    line = path.read_text().splitlines().index("steps: 30000") + 1
    assert f"long.yaml:{line}:8: error: 30000 iterations of 0.033 s are 990 s" in out.stderr
    assert "more than the 15 minutes" in out.stderr
    out = _cli("robotarium", "export", "--scenario", str(SCENARIO), "-o", str(path.parent / "o"),
               "--steps", "27300")  # fmt: skip
    assert out.returncode == 2 and "--steps 27300: 27300 iterations" in out.stderr
    assert not (path.parent / "o" / "main.py").exists()
    assert "ITERATIONS = 27272" in render(load_scenario(SCENARIO), steps=27272)["main.py"]


def test_shill_counts_of_the_variants():
    counts = {p.stem: load_scenario(p).spec.team["shill"].count for p in VARIANTS}
    assert counts == {"robotarium": 1, "no-shill": 0, "two-shills": 2}


def test_bad_start_and_arena_are_located_errors(write):
    data = yaml.safe_load(SCENARIO.read_text())
    for role in data["team"].values():
        role["mission"] = str(ROOT / "scenarios" / role["mission"])
    data["assemblages"] = [str(ROOT / "scenarios" / a) for a in data["assemblages"]]
    x, y = data["team"]["mark"]["placement"]["at"][0]
    data["team"]["shill"]["placement"]["at"] = [[x + 0.03, y - 0.03]]  # on the first mark
    sc = load_scenario(write("close.yaml", yaml.safe_dump(data, sort_keys=False)))
    world = compile_team(sc).world
    with pytest.raises(SpecError, match=r"close\.yaml:\d+:\d+: error: robots 0 \(mark\) and 3"):
        check_start(sc, world, start_poses(sc, world, 1), Limits())
    data["arena"]["width"] = 4.0
    sc = load_scenario(write("big.yaml", yaml.safe_dump(data, sort_keys=False)))
    world = compile_team(sc).world
    with pytest.raises(SpecError, match=r"big\.yaml:\d+:\d+: error: the arena .* does not fit"):
        check_start(sc, world, start_poses(sc, world, 1), Limits())


# --- the target in the runtime --------------------------------------------------------------
def test_target_senses_once_per_step_and_never_sleeps(monkeypatch):
    import time

    def no_sleep(*_):
        raise AssertionError("the Robotarium target slept")

    monkeypatch.setattr(time, "sleep", no_sleep)
    scenario = load_scenario(SCENARIO)
    team, target = robotarium_target(scenario, seed=3)
    result = Runtime(team, target, 3, [0]).run(60)
    assert result.steps_run[0] == 60
    assert target.step_calls == 60 and target.get_poses_calls == 61
    assert target.driver.stats.iterations == 60


def test_show_draws_and_moves_the_robots():
    import matplotlib

    matplotlib.use("Agg")
    scenario = load_scenario(SCENARIO)
    team, target = robotarium_target(scenario, show=True)
    Runtime(team, target, 1, [0]).run(1)
    first = [
        np.array(p.get_patch_transform().transform([0, 0]))
        for p in target.robotarium.chassis_patches
    ]
    Runtime(team, target, 1, [0]).run(80)
    moved = [
        np.array(p.get_patch_transform().transform([0, 0]))
        for p in target.robotarium.chassis_patches
    ]
    assert (
        len(moved) == 5
        and max(np.hypot(*(a - b)) for a, b in zip(first, moved, strict=True)) > 0.05
    )


def test_show_draws_the_obstacles_the_robots_avoid():
    """The testbed projects the figure onto its floor: a virtual obstacle shows there."""
    import matplotlib
    from matplotlib.patches import Circle

    matplotlib.use("Agg")
    scenario = load_scenario(ROOT / "scenarios/robotarium/gallery/stuck.yaml")
    team, target = robotarium_target(scenario, show=True)
    Runtime(team, target, 1, [0]).run(1)
    r = target.robotarium
    axes = getattr(r, "_axes_handle", None) or r.axes
    drawn = [
        (tuple(p.center), p.radius, p.get_fill()) for p in axes.patches if isinstance(p, Circle)
    ]
    assert ((0.1, 0.0), 0.3, True) in drawn  # the obstacle, filled
    assert ((0.9, 0.0), 0.35, False) in drawn  # the goal, outlined
    assert "obstacles=[" in render(scenario, steps=10)["main.py"]


def test_exact_command_with_the_papers_mark_mission_runs():
    out = _cli(
        "mission", "run", "missions/mark.yaml", "--scenario", "scenarios/robotarium.yaml",
        "--target", "robotarium", "--steps", "30",
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "steps run  30 of 30" in out.stdout and "robotarium rps" in out.stdout


def test_show_needs_the_robotarium_target():
    out = _cli("mission", "run", "missions/mark.yaml", "--show")
    assert out.returncode == 2 and "--show" in out.stderr


def test_the_demonstration_brings_the_marks_in_without_violations(tmp_path):
    """The paper's hardware demonstration (1 shill) headless in the installed rps."""
    out = _cli(
        "mission", "run", "missions/mark.yaml", "--scenario",
        "scenarios/robotarium.yaml", "--target", "robotarium", "--json", "--out", str(tmp_path),
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    s = json.loads(out.stdout)
    assert (s["marks_in_goal"], s["marks"]) == (3, 3)
    assert s["all_in_goal_step"] == s["steps"] < s["step_limit"]
    rob = s["robotarium"]
    assert rob["violations"] == {
        "boundary": 0,
        "collision": 0,
        "actuator": 0,
        "barrier_failures": 0,
    }
    assert rob["iterations"] == s["steps"]
    lim, cmd = rob["limits"], rob["commands"]
    assert cmd["max_linear"] <= lim["max_linear"]
    assert cmd["max_angular"] <= lim["max_angular"]
    assert cmd["max_wheel"] <= lim["max_wheel"]
    assert rob["closest_approach"] > lim["robot_diameter"]
    assert any("No errors in your simulation" in ln for ln in rob["library_report"])
    assert json.loads((tmp_path / "summary.json").read_text())["robotarium"] == rob
    assert (tmp_path / "trace.csv").is_file() and (tmp_path / "trajectories.png").is_file()


# --- the team as data, as the exported script reads it -----------------------------------------
class _Recording(Simulator):
    def __init__(self, *args):
        super().__init__(*args)
        self.sent = []

    def act(self, velocity, active):
        self.sent.append(velocity[0].copy())
        super().act(velocity, active)


def _compare(path: Path, steps: int | None = None) -> int:
    """The team read back from its plain data (JSON, as the script holds it) commands the
    compiled team's velocities at every step."""
    scenario = load_scenario(path)
    team = compile_team(scenario)
    seed = scenario.spec.seed
    steps = steps or scenario.spec.steps
    sent = []
    for t in (team, load_program(json.loads(json.dumps(program_data(team))))):
        sim = _Recording(scenario.spec, team.world, seed, [0])
        result = Runtime(t, sim, seed, [0]).run(steps, record=True)
        sent.append((sim.sent, result))
    (a, ra), (b, rb) = sent
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert np.array_equal(ra.trace_state, rb.trace_state)
    return len(a)


@pytest.mark.parametrize(
    "path", [SCENARIO, ROOT / "scenarios/default.yaml"], ids=["robotarium", "paper"]
)
def test_the_program_commands_pushpulls_velocities(path):
    assert _compare(path) > 400


def test_the_program_covers_every_builtin(write):
    """Obstacles, line of sight, held wander, ignore_in, urged range and every combinator."""
    write(
        "asm/all.yaml",
        """
        assemblage: All
        behaviors:
          - {behavior: StayNear, params: {anchors: [start], radius: 3.0}}
          - {behavior: AvoidObstacle, params: {sphere: 2.0, margin: 0.2}}
          - {behavior: AvoidObstacle, gain: 0.5, params: {sphere: 4.0, measured_from: center}}
          - {behavior: Repel, params: {sphere: 1.5, roles: [mark]}}
          - {behavior: FollowShill, params: {sphere: 5.0}}
          - {behavior: Pursue, params: {distance: 1.0, view: 6.0, ignore_in: goal}}
          - {behavior: GoToGoal, gain: 0.3}
          - {behavior: Wander, gain: 0.6, params: {persistence: 4}}
        """,
    )
    write(
        "asm/hold.yaml",
        """
        assemblage: Hold
        behaviors: [{behavior: Wander, gain: 0.1, params: {persistence: 3}}]
        """,
    )
    for role in ("mark", "shill"):
        write(
            f"{role}.yaml",
            f"""
            role: {role}
            initial: A
            assemblages: [asm]
            states:
              A: {{assemblage: Hold}}
              B: {{assemblage: All, urges: true}}
              C: {{assemblage: Hold, final: true}}
            transitions:
              - from: A
                to: B
                when:
                  any_of:
                    - urged: {{threshold: 1, range: 4.0}}
                    - all_of: [{{after: {{steps: 20}}}}, {{not: {{in_region: {{region: goal}}}}}}]
              - from: B
                to: C
                when:
                  any_of:
                    - all_in_region: {{role: mark, region: goal}}
                    - all_of:
                        - role_state: {{role: shill, states: [B], count: 2}}
                        - role_absent: {{role: mark}}
            """,
        )
    path = write(
        "world.yaml",
        """
        name: every-builtin
        arena: {width: 30.0, height: 20.0, origin: [-5.0, -5.0]}
        regions:
          start: {center: [2.0, 5.0], radius: 3.0}
          goal: {center: [20.0, 5.0], radius: 3.0}
        obstacles: [{center: [10.0, 5.0], radius: 1.5}, {center: [14.0, 8.0], radius: 1.0}]
        team:
          mark: {mission: mark.yaml, count: 4, placement: {uniform_in: start}}
          shill: {mission: shill.yaml, count: 2, placement: {at: [[3.0, 4.0], [1.0, 6.0]]}}
        motion: {speed: 0.3, max_speed: 0.25, mode: clip}
        steps: 300
        seed: 7
        stop_when: {all_in_region: {role: mark, region: goal}}
        """,
    )
    assert _compare(path) > 250
    normalize = write("norm.yaml", path.read_text().replace("mode: clip", "mode: normalize"))
    assert _compare(normalize) > 250


# --- the exported submission ------------------------------------------------------------------
ALLOWED = {
    "__future__",
    "contextlib",
    "io",
    "json",
    "sys",
    "types",
    "importlib",
    "inspect",
    "pushpull",
    "dataclasses",
    "math",
    "os",
    "random",
    "warnings",
    "numpy",
    "matplotlib",
}


def _imports(source: str) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            names.add((node.module or "").split(".")[0])
    return names


def test_export_writes_a_self_contained_script(tmp_path):
    out = _cli("robotarium", "export", "--scenario", str(SCENARIO), "-o", str(tmp_path))
    assert out.returncode == 0, out.stderr
    source = (tmp_path / "main.py").read_text()
    assert _imports(source) <= ALLOWED
    assert '_import("rps.robotarium")' in source
    assert f"ITERATIONS = {load_scenario(SCENARIO).spec.steps}" in source
    readme = (tmp_path / "README.md").read_text()
    assert "number of robots: **5**" in readme and "robotarium.gatech.edu" in readme
    compile(source, "main.py", "exec")


def test_carried_modules_import_only_what_the_robotarium_has(tmp_path):
    from pushpull.targets.robotarium.export import PROVIDED, ROOTS

    carried = modules([*ROOTS, "pushpull.behaviors", "pushpull.triggers"], {"pushpull"}, PROVIDED)
    names = {m.name for m in carried}
    assert {
        "pushpull.runtime.engine",
        "pushpull.runtime.smallteam",
        "pushpull.behaviors.social",
    } <= names
    assert not names & {
        "pushpull.spec.models",
        "pushpull.spec.compile",
        "pushpull.spec.parammodels",
    }
    for m in carried:
        assert "pydantic" not in _imports(m.source), m.name


def test_export_rejects_bad_options(tmp_path):
    out = _cli(
        "robotarium", "export", "--scenario", str(SCENARIO), "-o", str(tmp_path), "--steps", "0"
    )
    assert out.returncode == 2 and "--steps must be at least 1" in out.stderr
    out = _cli(
        "robotarium", "export", "--scenario", str(tmp_path / "none.yaml"), "-o", str(tmp_path)
    )
    assert out.returncode == 2 and "Traceback" not in out.stderr


def _load_script(path: Path) -> dict:
    spec = importlib.util.spec_from_file_location("exported_main", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["exported_main"] = module  # dataclasses look their module up
    try:
        spec.loader.exec_module(module)
    finally:
        del sys.modules["exported_main"]
    return vars(module)


def test_exported_script_matches_the_target_in_process(tmp_path):
    """The script's own experiment, in this process's rps, runs as the pushpull target does."""
    from pushpull.outputs.trace import Trace

    scenario = load_scenario(SCENARIO)
    files = render(scenario, steps=150)
    (tmp_path / "main.py").write_text(files["main.py"])
    ns = _load_script(tmp_path / "main.py")
    team, target = robotarium_target(scenario)
    result = Runtime(team, target, scenario.spec.seed, [0]).run(150, record=True)
    _, _, record = ns["experiment"](headless=True)
    poses = np.array(record["poses"])
    assert poses.shape == (151, 5, 3)
    assert np.array_equal(poses[:, :, :2].astype(np.float32), result.trace_pos[:, 0])
    assert np.array_equal(np.array(record["states"]), Trace.from_run(team, result).state)
    assert record["world"] == json.loads(json.dumps(Trace.from_run(team, result).world))
    assert record["violations"] == target.report()["violations"]


def test_every_trigger_and_sub_missions_export_and_run_as_in_simulation(write):

    lib = f"assemblages: [{ROOT / 'assemblages'}]\n"
    shill = (ROOT / "missions/shill.yaml").read_text()
    near = write(
        "near.yaml",
        lib + shill.replace("any_of:", "any_of:\n        - near: {role: mark, range: 0.3}"),
    )
    # The pusher's PushToGoal runs a sub-mission, left through its exit: the shill's
    # role_state on PushToGoal names the state inside it, which the script knows.
    write(
        "push.yaml",
        lib
        + """
initial: Push
states:
  Push: {assemblage: PushToGoal, urges: true}
  Over: {assemblage: Hold, final: true}
transitions:
  - {from: Push, to: Over, when: {all_in_region: {role: mark, region: goal}}}
""",
    )
    pusher = lib + (ROOT / "missions/pusher.yaml").read_text().replace(
        "    assemblage: PushToGoal\n    urges: true",
        "    mission: push.yaml\n    exits: {Over: Done}",
    )
    pusher = pusher[: pusher.index("  - from: PushToGoal")]
    paper_shill = write("shill.yaml", lib + shill)
    files = {"pusher": write("pusher.yaml", pusher), "shill": paper_shill}
    # ... and a transition from the state running the sub-mission (an InScope trigger).
    write("pusher.yaml", pusher + "  - {from: PushToGoal, to: Done, when: {after: {steps: 900}}}\n")
    for scenario in (
        load_scenario(SCENARIO, override={"shill": near}),
        load_scenario(SCENARIO, override=files),
    ):
        team = compile_team(scenario)
        ns = _load_script_text(render(scenario, steps=40)["main.py"], write)
        again = ns["load_program"](ns["PROGRAM"])
        runs = []
        for t in (team, again):
            sim = _Recording(scenario.spec, team.world, 3, [0])
            runs.append((Runtime(t, sim, 3, [0]).run(40, record=True), sim.sent))
        assert runs[0][0].trace_state.tobytes() == runs[1][0].trace_state.tobytes()
        assert all(np.array_equal(a, b) for a, b in zip(runs[0][1], runs[1][1], strict=True))


def _load_script_text(text: str, write) -> dict:
    return _load_script(write("exported/main.py", text))


def test_a_class_that_cannot_travel_is_refused_at_its_line(monkeypatch):
    """A plugin whose parameters are a pydantic model: located at the assemblage's line."""
    from pydantic import BaseModel, ConfigDict

    from pushpull.behaviors import Repel
    from pushpull.errors import SpecError
    from pushpull.targets.robotarium import export

    class LegacyParams(BaseModel):
        model_config = ConfigDict(extra="forbid")
        sphere: float

    class Legacy(Repel):
        Params = LegacyParams

    scenario = load_scenario(SCENARIO)
    team = compile_team(scenario)
    for role in team.roles:
        for asm in role.assemblages:
            asm.behaviors = [
                Legacy(b.params, b.world, b.agents) if type(b) is Repel else b
                for b in asm.behaviors
            ]
    with pytest.raises(SpecError) as caught:
        export._carried(scenario, team)
    problem = caught.value.problems[0]
    assert problem.line > 0 and "pydantic model" in problem.message
    assert problem.file.endswith(".yaml") and "assemblages" in problem.file


# A plugin whose modules need, through a helper module of its own, a library the Robotarium
# lacks (imported inside a function, so that the test can import the plugin here), and whose
# parameters are a tuple and an enum member.
_UNBUNDLED = {
    "__init__.py": "",
    "shaped.py": (
        "import enum\n"
        "from dataclasses import dataclass\n\n"
        "import numpy as np\n\n"
        "from pushpull.behaviors import Behavior\n"
        "from pushpull.parameters import param\n\n\n"
        "class Side(enum.Enum):\n"
        '    LEFT = "left"\n\n\n'
        "@dataclass(frozen=True, kw_only=True)\n"
        "class LeanParams:\n"
        '    toward: tuple[float, float] = param((1.0, 0.0), description="a direction")\n\n\n'
        "@dataclass(frozen=True, kw_only=True)\n"
        "class SidedParams:\n"
        '    side: Side = param(Side.LEFT, description="a side")\n\n\n'
        "class Lean(Behavior):\n"
        '    name = "Lean"\n'
        "    Params = LeanParams\n\n"
        "    def __call__(self, p):\n"
        "        out = np.zeros((p.pos.shape[0], self.n, 2))\n"
        "        out[...] = self.params.toward\n"
        "        return out\n\n\n"
        "class Sided(Lean):\n"
        '    name = "Sided"\n'
        "    Params = SidedParams\n\n"
        "    def __call__(self, p):\n"
        "        return np.zeros((p.pos.shape[0], self.n, 2))\n"
    ),
    "helper.py": "def scale(v):\n    import not_on_the_robotarium  # noqa: F401\n\n    return v\n",
    "behave.py": (
        "from pushpull.behaviors import Repel\n"
        "from unbundled import helper\n\n\n"
        "class Nudge(Repel):\n"
        '    name = "Nudge"\n\n'
        "    def __call__(self, p):\n"
        "        return helper.scale(super().__call__(p))\n"
    ),
    "settle.py": (
        "from pushpull.triggers import AllInRegion\n"
        "from unbundled import helper\n\n\n"
        "class Settled(AllInRegion):\n"
        '    name = "settled"\n\n'
        "    def __call__(self, p):\n"
        "        return helper.scale(super().__call__(p))\n"
    ),
}


@pytest.fixture
def unbundled(tmp_path, monkeypatch):
    """A registry with the plugin's behaviours Nudge, Lean and Sided and its trigger settled."""
    import importlib

    from pushpull.spec.registry import Registry

    for name, text in _UNBUNDLED.items():
        (tmp_path / "plugin" / "unbundled").mkdir(parents=True, exist_ok=True)
        (tmp_path / "plugin" / "unbundled" / name).write_text(text)
    monkeypatch.syspath_prepend(str(tmp_path / "plugin"))
    reg = Registry()
    reg.load_entry_points()
    reg.register("behavior", importlib.import_module("unbundled.behave").Nudge, "unbundled")
    reg.register("trigger", importlib.import_module("unbundled.settle").Settled, "unbundled")
    shaped = importlib.import_module("unbundled.shaped")
    reg.register("behavior", shaped.Lean, "unbundled")
    reg.register("behavior", shaped.Sided, "unbundled")
    yield reg
    for name in [m for m in sys.modules if m == "unbundled" or m.startswith("unbundled.")]:
        del sys.modules[name]


def _line_of(path: Path, text: str) -> tuple[int, int]:
    for i, line in enumerate(path.read_text().splitlines(), 1):
        if text in line:
            return i, line.index(text) + 1
    raise AssertionError(f"{text!r} not in {path}")


def _with_term(write, registry, file: str, behavior: str, params: str = "{}"):
    """The demonstration with `behavior` added to the scaled assemblage in `file`."""
    for f in (ROOT / "scenarios/robotarium/assemblages").glob("*.yaml"):
        write(f"asm/{f.name}", f.read_text())
    text = (ROOT / "scenarios/robotarium/assemblages" / file).read_text()
    term = f"  - behavior: {behavior}\n    gain: 0.1\n    params: {params}\n"
    asm = write(f"asm/{file}", text.replace("  - behavior:", term + "  - behavior:", 1))
    data = yaml.safe_load(SCENARIO.read_text())
    for role in data["team"].values():
        role["mission"] = str(ROOT / "scenarios" / role["mission"])
    data["assemblages"] = [str(asm.parent)]
    return (
        load_scenario(write(f"{behavior}.yaml", yaml.safe_dump(data, sort_keys=False)), registry),
        asm,
        data,
    )


def test_an_import_the_robotarium_lacks_is_refused_where_its_class_is_used(write, unbundled):
    """Behind a helper module of the plugin: located at the behaviour's line and at the stop
    condition's trigger, naming the modules that lead to the import."""
    sc, asm, data = _with_term(write, unbundled, "push_to_goal.yaml", "Nudge", "{sphere: 0.25}")
    with pytest.raises(SpecError) as err:
        render(sc, registry=unbundled)
    (p,) = err.value.problems
    assert (Path(p.file).name, p.line, p.col) == ("push_to_goal.yaml", *_line_of(asm, "Nudge"))
    assert (
        "'not_on_the_robotarium' (imported by unbundled.helper, which unbundled.behave imports)"
        in p.message
    )

    data["assemblages"] = [str(ROOT / "scenarios/robotarium/assemblages")]
    data["stop_when"] = {"settled": {"role": "mark", "region": "goal"}}
    path = write("settled.yaml", yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(SpecError) as err:
        render(load_scenario(path, unbundled), registry=unbundled)
    (p,) = err.value.problems
    assert (Path(p.file).name, p.line, p.col) == ("settled.yaml", *_line_of(path, "settled:"))
    assert "which unbundled.settle imports" in p.message


def test_parameters_travel_as_plain_data_or_are_refused_at_their_line(write, unbundled):
    """A tuple comes back a tuple; an enum member, which plain data cannot hold, is refused."""
    sc, asm, _ = _with_term(write, unbundled, "go_to_goal.yaml", "Lean")
    ns = _load_script_text(render(sc, steps=20, registry=unbundled)["main.py"], write)
    again = ns["load_program"](ns["PROGRAM"])
    lean = [b for r in again.roles for a in r.assemblages for b in a.behaviors if b.name == "Lean"]
    assert lean and all(b.params.toward == (1.0, 0.0) for b in lean)
    sc, asm, _ = _with_term(write, unbundled, "go_to_goal.yaml", "Sided")
    with pytest.raises(SpecError) as err:
        render(sc, registry=unbundled)
    (p,) = err.value.problems
    assert (Path(p.file).name, p.line, p.col) == ("go_to_goal.yaml", *_line_of(asm, "Sided"))
    assert "its parameter 'side' holds Side <Side.LEFT: 'left'>" in p.message
