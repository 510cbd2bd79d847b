"""The hardware interface: the runtime's Target over Hardware, its watchdog, and that the
run-time modules travel without the loaders (pydantic)."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

from pushpull.runtime.engine import Runtime
from pushpull.runtime.program import load_program, program_data
from pushpull.spec.compile import compile_team
from pushpull.spec.models import load_scenario
from pushpull.targets.interface import HardwareTarget


class MockRobots:
    """Unicycle-free robots that move by velocity * time_step, counting stops."""

    def __init__(self, xy: np.ndarray, time_step: float = 0.1, delay: float = 0.0):
        self.xy = np.array(xy, dtype=float)
        self.time_step = time_step
        self.delay = delay
        self.stops = 0
        self.commands: list[np.ndarray] = []

    def start(self):
        return self.poses()

    def poses(self):
        return np.vstack([self.xy.T, np.zeros(len(self.xy))])

    def drive(self, velocity):
        time.sleep(self.delay)
        self.commands.append(velocity.copy())
        self.xy += velocity.T * self.time_step

    def stop(self):
        self.stops += 1


def _team(root):
    return compile_team(load_scenario(root / "scenarios" / "default.yaml"))


def test_the_runtime_drives_hardware_in_metres_per_second(root):
    team = _team(root)
    n = team.world.n_agents
    robots = MockRobots(np.tile([20.0, 40.0], (n, 1)) + np.arange(n)[:, None])
    with HardwareTarget(robots) as target:
        Runtime(team, target, 1, [0]).run(5)
    assert len(robots.commands) == 5 and robots.commands[0].shape == (2, n)
    # m per step in, m/s out: the largest command is max_speed / time_step.
    top = max(float(np.hypot(*c).max()) for c in robots.commands)
    assert 0 < top <= team.motion.max_speed / robots.time_step + 1e-9
    assert robots.stops == 1  # leaving the block stops the robots


def test_the_watchdog_stops_stalled_robots_once_per_stall(root):
    team = _team(root)
    n = team.world.n_agents
    robots = MockRobots(np.tile([20.0, 40.0], (n, 1)) + np.arange(n)[:, None], delay=0.3)
    target = HardwareTarget(robots, watchdog=0.1)
    try:
        Runtime(team, target, 1, [0]).run(3)
        assert target.stops >= 2 and robots.stops == target.stops
    finally:
        target.close()
    assert robots.stops == target.stops + 1


def test_the_run_time_modules_import_without_pydantic(root, tmp_path):
    """What an exported script carries runs where pydantic is absent."""
    team = _team(root)
    data = program_data(team)
    again = load_program(data)
    assert [r.name for r in again.roles] == [r.name for r in team.roles]
    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('pydantic', 'yaml', 'jinja2', 'networkx'):\n"
        "            raise ImportError('blocked: ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "import pushpull.runtime.program, pushpull.runtime.engine, pushpull.runtime.smallteam, pushpull.targets.interface\n"
        "import pushpull.behaviors, pushpull.triggers, pushpull.targets.robotarium.robots\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
