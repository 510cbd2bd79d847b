"""`pushpull trace compare`: a run against itself, against a Robotarium run file, bad files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pushpull.cli.main import main
from pushpull.cli.tracecompare import load_run

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios/robotarium.yaml"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sim") / "run"
    code = main(
        ["mission", "run", str(ROOT / "missions/mark.yaml"), "--scenario", str(SCENARIO),
         "--steps", "200", "--out", str(out), "--quiet"]
    )  # fmt: skip
    assert code == 0
    return out


def _robot_file(run_dir: Path, path: Path, **change) -> Path:
    """The run as an exported script would have written it, with `change` applied."""
    run = load_run(run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    poses = np.concatenate([run.trace.pos, np.zeros((*run.trace.pos.shape[:2], 1))], axis=2)
    data = {
        "format": "pushpull-robotarium-run",
        "version": 1,
        "world": summary["world"],
        "measure": {"role": "mark", "region": "goal"},
        "poses": poses.tolist(),
        "states": run.trace.state.tolist(),
        "library_report": ["No errors or warnings in your simulation!  Your script will run."],
        **change,
    }
    path.write_text(json.dumps(data))
    return path


def test_a_run_against_itself_differs_by_nothing(run_dir, tmp_path, capsys):
    fig = tmp_path / "self.png"
    assert main(["trace", "compare", str(run_dir), str(run_dir), "--json", "-o", str(fig)]) == 0
    c = json.loads(capsys.readouterr().out)
    assert c["compared_steps"] == 201 and c["max_error"] == 0.0
    assert all(e["max"] == 0.0 for e in c["position_error"]) and len(c["position_error"]) == 5
    assert c["sim"]["time_in_state"] == c["run"]["time_in_state"]
    assert sum(c["sim"]["time_in_state"]["mark"].values()) == 3 * 200
    assert c["sim"]["verdict"].startswith("none")
    assert fig.stat().st_size > 10_000


def test_a_robot_file_is_compared_step_by_step(run_dir, tmp_path, capsys):
    run = load_run(run_dir)
    moved = run.trace.pos.copy()
    moved[100:, 2, 0] += 0.05  # the third mark drifts 5 cm from step 100 on
    poses = np.concatenate([moved, np.zeros((*moved.shape[:2], 1))], axis=2)
    robot = _robot_file(run_dir, tmp_path / "pushpull_run.json", poses=poses.tolist())
    fig = str(tmp_path / "c.png")
    assert main(["trace", "compare", str(run_dir), str(robot), "-o", fig]) == 0
    text = capsys.readouterr().out
    assert "robot  2 mark" in text and "verdict run: No errors or warnings" in text
    assert main(["trace", "compare", str(run_dir), str(robot), "-o", fig, "--json", "--force"]) == 0
    c = json.loads(capsys.readouterr().out)
    e = c["position_error"]
    assert e[2]["max"] == pytest.approx(0.05, abs=1e-6) and e[2]["max_step"] >= 100
    assert e[2]["mean"] == pytest.approx(0.05 * 101 / 201, abs=1e-6)
    assert all(e[i]["max"] == 0.0 for i in (0, 1, 3, 4))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"format": "something-else"}, "not a pushpull Robotarium run file"),
        ({"version": 7}, "newer pushpull"),
        ({"poses": [[[0.0, 0.0]]]}, "'poses' must be a T x 5 x 3 array"),
        ({"poses": [[[0.0, 0.0, 0.0]] * 5, [[0.0, 0.0]] * 5]}, "'poses' must be"),
        ({"states": [[99] * 5]}, "'states' must be a"),
        ({"world": {"bounds": [0, 0, 1, 1]}}, "no 'world' block"),
        ({"measure": {"role": "mark", "region": "nowhere"}}, "region 'nowhere'"),
    ],
)
def test_bad_robot_files_are_located_errors(run_dir, tmp_path, capsys, change, message):
    robot = _robot_file(run_dir, tmp_path / "pushpull_run.json", **change)
    code = main(["trace", "compare", str(run_dir), str(robot), "-o", str(tmp_path / "c.png")])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err
    assert f"{robot}:1:1: error" in err or "pushpull_run.json:1:1: error" in err
    assert not (tmp_path / "c.png").exists()


def test_states_outside_their_role_and_other_teams_are_refused(run_dir, tmp_path, capsys):
    run = load_run(run_dir)
    states = run.trace.state.copy()
    states[3, 4] = 9  # the pusher has three states
    robot = _robot_file(run_dir, tmp_path / "a.json", states=states.tolist())
    assert main(["trace", "compare", str(run_dir), str(robot), "-o", str(tmp_path / "c.png")]) == 2
    assert "states[3][4] is not a state of pusher" in capsys.readouterr().err
    summary = json.loads((run_dir / "summary.json").read_text())
    world = {**summary["world"], "roles": {"mark": [0, 4], "shill": [4, 4], "pusher": [4, 5]}}
    robot = _robot_file(run_dir, tmp_path / "b.json", world=world)
    assert main(["trace", "compare", str(run_dir), str(robot), "-o", str(tmp_path / "c.png")]) == 2
    assert "compare runs of one scenario" in capsys.readouterr().err


def test_not_json_and_a_bad_figure_name_are_refused(run_dir, tmp_path, capsys):
    bad = tmp_path / "pushpull_run.json"
    bad.write_text("{not json")
    assert main(["trace", "compare", str(run_dir), str(bad), "-o", str(tmp_path / "c.png")]) == 2
    assert "not JSON" in capsys.readouterr().err
    assert (
        main(["trace", "compare", str(run_dir), str(run_dir), "-o", str(tmp_path / "c.txt")]) == 2
    )
    assert "must end in .png" in capsys.readouterr().err
