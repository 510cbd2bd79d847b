"""The adapter and an exported submission against every generation of the Robotarium simulator.

Each generation runs in its own cached virtual environment (tests/rps_envs.py) holding only
rps and its dependencies, as the Robotarium's verifier would run the script.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from rps_envs import clean_env, rps_path, simulator_python

from pushpull.cli.tracecompare import compare, load_run
from pushpull.targets.robotarium import drive

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios/robotarium.yaml"
PASSES = {
    "0.0.0": "No errors in your simulation! Acceptance of your experiment is likely!",
    "1.x": "No errors in your simulation! Acceptance of your experiment is likely!",
    "2.1.0": "No errors or warnings in your simulation!  Your script will run on the Robotarium!",
}
# What the adapter must read from each generation.
EXPECTED = {
    "0.0.0": {
        "generation": "2020",
        "base_length": 0.105,
        "collision": [0.0, 0.11],
        "startup": None,
    },
    "1.x": {
        "generation": "1.x",
        "base_length": 0.105,
        "collision": [0.025, 0.135],
        "startup": None,
    },
    "2.1.0": {
        "generation": "2.x",
        "base_length": 0.11,
        "collision": [0.025, 0.135],
        "startup": 0.39,
    },
}
PROBE = """
import json, sys, types, warnings
import numpy as np
drive = types.ModuleType("drive")
sys.modules["drive"] = drive
exec(compile(open(sys.argv[1]).read(), sys.argv[1], "exec"), drive.__dict__)
lib = drive.find_rps()
kw = {"skip_initialization": True} if lib.startup else {}
start = np.array([[0.0, 0.3], [0.0, 0.0], [0.0, 0.0]])
r = lib.Robotarium(number_of_robots=2, show_figure=False, sim_in_real_time=False,
                   initial_conditions=start, **kw)
lim = drive.Limits.of(r)
d = drive.Driver(lib, lim, (-1.6, -1.0, 1.6, 1.0))
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    # a robot 0.4 m beyond the wall must come back faster than the barrier lets it: no answer
    d.command(np.zeros((2, 2)), np.array([[0.0, 2.0], [0.0, 0.0], [0.0, 0.0]]))
print(json.dumps({"generation": lib.generation, "version": lib.version, "end": lib.finish_name,
                  "base_length": lim.base_length, "max_wheel": lim.max_wheel,
                  "collision": [lim.collision_offset, lim.collision_diameter],
                  "boundaries": list(lim.boundaries), "startup": lib.startup,
                  "barrier_failures": d.stats.barrier_failures}))
"""

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module", params=sorted(PASSES))
def generation(request) -> tuple[str, Path]:
    return request.param, simulator_python(request.param)


def test_the_adapter_reads_each_generation(generation, tmp_path):
    name, python = generation
    (tmp_path / "probe.py").write_text(PROBE)
    out = subprocess.run(
        [str(python), str(tmp_path / "probe.py"), drive.__file__],
        capture_output=True,
        text=True,
        env=clean_env(),
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout.strip().splitlines()[-1])
    want = EXPECTED[name]
    assert got["generation"] == want["generation"]
    assert got["base_length"] == want["base_length"] and got["max_wheel"] == 12.5
    assert got["collision"] == want["collision"]
    assert got["startup"] == (None if want["startup"] is None else pytest.approx(want["startup"]))
    assert got["boundaries"] == [-1.6, -1.0, 3.2, 2.0]
    # 2.x warns and returns zeros: counted. The older QP returns cvxopt's last iterate without
    # a word (4.6 m/s here, which limit_unicycle brings within the wheels' limits).
    assert got["barrier_failures"] == (1 if name == "2.1.0" else 0), got
    assert got["version"] == ("2.1.0" if name == "2.1.0" else "0.0.0")


def test_an_export_passes_unmodified(generation, tmp_path):
    """A seed the scenario does not use, with the start-up phase on where the library has one."""
    name, python = generation
    out = subprocess.run(
        [sys.executable, "-m", "pushpull", "robotarium", "export", "--scenario", str(SCENARIO),
         "-o", str(tmp_path), "--seed", "23"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    run = subprocess.run(
        [str(python), "main.py", "--headless"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=clean_env(),
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert PASSES[name] in lines
    assert "WARNING" not in run.stdout and "actuator limits" not in run.stdout
    assert "violations boundary 0, collision 0, actuator 0, barrier failures 0" in lines
    marks = [ln for ln in lines if ln.startswith("marks in goal: ")]
    assert len(marks) == 1 and int(marks[0].split()[3]) >= 2 and marks[0].endswith(" of 3")
    if name == "2.1.0":
        assert "At initial conditions... Starting Experiment" in lines
    robot = load_run(tmp_path / "pushpull_run.json")
    assert robot.verdict == PASSES[name].strip()
    assert int(robot.in_region()[-1]) == int(marks[0].split()[3])


def test_the_export_reproduces_the_target_exactly(tmp_path):
    """rps 2.1.0: the exported script and `mission run --target robotarium` run alike."""
    rps = str(rps_path(simulator_python("2.1.0")))
    env = clean_env(PYTHONPATH=rps)  # the script: its own modules and rps only
    ours = clean_env(PYTHONPATH=os.pathsep.join([str(ROOT), rps]))  # pushpull of this checkout
    args = ["--seed", "5", "--steps", "400"]
    pushpull = [sys.executable, "-m", "pushpull"]
    export = subprocess.run(
        [*pushpull, "robotarium", "export", "--scenario", str(SCENARIO), "-o", "sub", *args],
        cwd=tmp_path, capture_output=True, text=True,
    )  # fmt: skip
    assert export.returncode == 0, export.stderr
    script = subprocess.run(
        [sys.executable, "main.py", "--headless"],
        cwd=tmp_path / "sub", capture_output=True, text=True, env=env, timeout=600,
    )  # fmt: skip
    assert script.returncode == 0, script.stderr
    target = subprocess.run(
        [*pushpull, "mission", "run", str(ROOT / "missions/mark.yaml"), "--scenario",
         str(SCENARIO), "--target", "robotarium", "--out", "sim", "--quiet", *args],
        cwd=tmp_path, capture_output=True, text=True, env=ours, timeout=600,
    )  # fmt: skip
    assert target.returncode == 0, target.stderr
    assert "(+ " in target.stdout  # the start-up phase ran in the target too
    c = compare(load_run(tmp_path / "sim"), load_run(tmp_path / "sub" / "pushpull_run.json"))
    assert c["compared_steps"] == c["sim"]["steps"] + 1 == c["run"]["steps"] + 1
    assert c["max_error"] <= 1e-4  # trace.csv keeps 4 decimals
    for key in ("marks_in_goal", "all_in_step", "time_in_state", "verdict"):
        assert c["sim"][key] == c["run"][key], key


def test_unreachable_starts_are_refused_before_the_run(tmp_path):
    """rps 2.1.0 on PYTHONPATH: the target names the robots before the start-up phase runs."""
    import yaml

    data = yaml.safe_load(SCENARIO.read_text())
    for role in data["team"].values():
        role["mission"] = str(ROOT / "scenarios" / role["mission"])
    data["assemblages"] = [str(ROOT / "scenarios" / a) for a in data["assemblages"]]
    data["team"]["shill"]["placement"]["at"] = [[-0.7, 0.3]]  # 0.3 m from the first mark
    (tmp_path / "close.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    rps = str(rps_path(simulator_python("2.1.0")))
    env = clean_env(PYTHONPATH=os.pathsep.join([str(ROOT), rps]))  # pushpull of this checkout
    out = subprocess.run(
        [sys.executable, "-m", "pushpull", "mission", "run", str(ROOT / "missions/mark.yaml"),
         "--scenario", str(tmp_path / "close.yaml"), "--target", "robotarium"],
        capture_output=True, text=True, env=env, timeout=120,
    )  # fmt: skip
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "close.yaml:" in out.stderr and "robots 0 (mark) and 3 (shill)" in out.stderr
    assert "can finish only with starts at least 0.39 m apart" in out.stderr
