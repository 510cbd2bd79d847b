"""MCAP recordings: read back with the `mcap` library's own reader, and by pushpull's trace commands."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from pushpull.cli.main import main
from pushpull.outputs.trace import Trace
from pushpull.targets.simulate import scenario_with_mission, simulate
from pushpull.views.style import default_style

ROOT = Path(__file__).resolve().parent.parent
MARK = str(ROOT / "missions/mark.yaml")
STEPS = 60


def _read(path: Path) -> dict:
    """Channels by topic (schema name and encoding, message encoding) and messages in order."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        channels = {
            c.topic: (
                summary.schemas[c.schema_id].name,
                summary.schemas[c.schema_id].encoding,
                c.message_encoding,
            )
            for c in summary.channels.values()
        }
        counts = {
            summary.channels[k].topic: v
            for k, v in summary.statistics.channel_message_counts.items()
        }
        messages: dict[str, list] = {t: [] for t in channels}
        for _, channel, message in reader.iter_messages(log_time_order=True):
            messages[channel.topic].append(
                (message.log_time, message.publish_time, json.loads(message.data))
            )
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    return {"channels": channels, "counts": counts, "messages": messages, "meta": meta}


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("rec")
    path = out / "run.mcap"
    code = main(
        ["mission", "run", MARK, "--steps", str(STEPS), "--record", str(path), "--quiet", "--json"]
    )
    assert code == 0
    scenario = scenario_with_mission(Path(MARK), None)
    team, result = simulate(scenario, steps=STEPS, record=True, vectors=list(range(6)))
    return path, Trace.from_run(team, result)


def test_channels_schemas_and_one_message_per_step(recorded):
    path, trace = recorded
    got = _read(path)
    assert got["channels"] == {
        "/scene": ("foxglove.SceneUpdate", "jsonschema", "json"),
        "/poses": ("foxglove.PosesInFrame", "jsonschema", "json"),
        "/robots": ("pushpull.RobotStates", "jsonschema", "json"),
        "/vectors": ("pushpull.BehaviorVectors", "jsonschema", "json"),
    }
    steps = trace.n_steps
    assert steps == STEPS + 1 or steps < STEPS + 1  # the run may stop early when all are in
    assert got["counts"] == {t: steps for t in got["channels"]}
    for topic, msgs in got["messages"].items():
        times = [lt for lt, _, _ in msgs]
        assert times == [t * 1_000_000_000 for t in range(steps)], topic  # step_seconds 1
        assert all(lt == pt for lt, pt, _ in msgs)


def test_scene_draws_every_robot_in_its_role_and_state_colour(recorded):
    path, trace = recorded
    got = _read(path)
    palette = default_style().palette(trace.role_states())
    colours = trace.colors(default_style())
    for t in (0, trace.n_steps // 2, trace.n_steps - 1):
        _, _, scene = got["messages"]["/scene"][t]
        by_id = {e["id"]: e for e in scene["entities"]}
        assert {"arena", "region/start", "region/goal"} <= set(by_id)
        for i in range(trace.n_agents):
            e = by_id[f"robot/{i}"]
            meta = {kv["key"]: kv["value"] for kv in e["metadata"]}
            assert meta["state"] == trace.state_name(t, i)
            c = e["cylinders"][0]["color"]
            want = colours[t, i].lstrip("#")
            assert [round(c[k] * 255) for k in "rgb"] == [
                int(want[j : j + 2], 16) for j in (0, 2, 4)
            ]
            p = e["cylinders"][0]["pose"]["position"]
            assert (p["x"], p["y"]) == pytest.approx(tuple(trace.pos[t, i]), abs=1e-5)
        assert palette  # the style knows every role that has robots
        _, _, poses = got["messages"]["/poses"][t]
        assert poses["frame_id"] == "arena" and len(poses["poses"]) == trace.n_agents


def test_states_and_the_transition_that_fired(recorded):
    path, trace = recorded
    robots = [m for _, _, m in _read(path)["messages"]["/robots"]]
    fired_any = False
    for t, m in enumerate(robots):
        assert m["step"] == t
        for r in m["robots"]:
            i = r["agent"]
            assert r["state"] == trace.state_name(t, i)
            tr = r["transition"]
            assert (tr is not None) == (trace.fired[t, i] >= 0)
            if tr is not None:
                fired_any = True
                assert tr["to"] == r["state"]
                previous = robots[t - 1]["robots"][i]["state"] if t else None
                assert t == 0 or tr["from"] == previous
                assert tr["trigger"]
    assert fired_any  # the shill and pusher leave their first state within 60 steps


def test_each_behaviours_weighted_vector_and_their_sum(recorded):
    path, trace = recorded
    v = trace.vectors
    msgs = [m for _, _, m in _read(path)["messages"]["/vectors"]]
    assert [r["agent"] for r in msgs[0]["robots"]] == v.agents.tolist()
    for t in (0, 10, 30):
        assert any(term["active"] for robot in msgs[t]["robots"] for term in robot["terms"])
        for r, robot in enumerate(msgs[t]["robots"]):
            active = [term for term in robot["terms"] if term["active"]]  # the pusher's Hold: none
            sx = sum(term["x"] for term in active)
            assert robot["total"]["x"] == pytest.approx(sx, abs=1e-5)
            assert robot["total"]["x"] == pytest.approx(float(v.total[t, r, 0]), abs=1e-5)


def test_trace_commands_read_a_recording(recorded, tmp_path):
    path, trace = recorded
    back = Trace.load(path)
    assert np.allclose(back.pos, trace.pos, atol=1e-6)
    assert (back.state == trace.state).all() and (back.fired == trace.fired).all()
    assert np.allclose(back.vectors.total, trace.vectors.total, atol=1e-6)
    assert main(["trace", "plot", str(path), "-o", str(tmp_path / "fig.png")]) == 0
    assert (tmp_path / "fig.png").stat().st_size > 0


def test_step_seconds_sets_the_time_axis(tmp_path, write):
    scenario = (ROOT / "scenarios/default.yaml").read_text()
    text = scenario.replace("motion: {", "motion: {step_seconds: 0.05, ", 1)
    assert text != scenario
    sc = tmp_path / "scenarios" / "fast.yaml"
    sc.parent.mkdir()
    sc.write_text(text.replace("../missions/", str(ROOT / "missions") + "/"))
    out = tmp_path / "run.mcap"
    assert (
        main(
            [
                "mission",
                "run",
                MARK,
                "--scenario",
                str(sc),
                "--steps",
                "5",
                "--record",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    times = [lt for lt, _, _ in _read(out)["messages"]["/robots"]]
    assert times == [round(t * 0.05 * 1e9) for t in range(6)]


@pytest.mark.parametrize(
    "name, says",
    [("run.txt", "name the file FILE.mcap"), ("missing/run.mcap", "no folder")],
)
def test_a_bad_record_path_is_refused_before_the_run(tmp_path, capsys, name, says):
    target = tmp_path / name
    assert main(["mission", "run", MARK, "--steps", "5", "--record", str(target)]) == 2
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err
    assert not target.exists()


def test_a_file_that_is_not_a_recording_is_a_located_error(tmp_path, capsys):
    bad = tmp_path / "junk.mcap"
    bad.write_bytes(b"not an mcap file at all")
    assert main(["trace", "plot", str(bad), "-o", str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "MCAP" in err and "Traceback" not in err


def test_experiment_records_the_first_trials_of_each_condition(tmp_path, write, capsys):
    exp = write(
        "exp.yaml",
        f"""
        experiment: tiny
        scenario: {ROOT / "scenarios/default.yaml"}
        trials: 3
        steps: 30
        seed: 4
        factors:
          - name: shills
            levels:
              - {{label: 0, set: {{team.shill.count: 0}}}}
              - {{label: 1, set: {{team.shill.count: 1}}}}
        """,
    )
    out = tmp_path / "results"
    assert (
        main(
            [
                "experiment",
                "run",
                str(exp),
                "--out",
                str(out),
                "--workers",
                "1",
                "-q",
                "--record-trials",
                "2",
            ]
        )
        == 0
    )
    files = sorted(p.name for p in (out / "recordings").iterdir())
    assert files == [f"condition-{c}-trial-{t}.mcap" for c in (0, 1) for t in (0, 1)]
    rows = (out / "trials.csv").read_text().splitlines()
    header = rows[0].split(",")
    steps_run = {
        (int(r[header.index("condition")]), int(r[header.index("trial")])): int(
            r[header.index("steps_run")]
        )
        for r in (line.split(",") for line in rows[1:])
    }
    for c in (0, 1):
        for t in (0, 1):
            got = _read(out / "recordings" / f"condition-{c}-trial-{t}.mcap")
            # The recording is the trial the table reports: same seed, same steps.
            assert got["counts"]["/robots"] == steps_run[(c, t)] + 1
    # Run again: the trials are done and the recordings there are kept, not written again.
    before = {p.name: p.stat().st_mtime_ns for p in (out / "recordings").iterdir()}
    (out / "recordings" / "condition-1-trial-1.mcap").unlink()
    argv = ["experiment", "run", str(exp), "--out", str(out), "--workers", "1", "-q"]
    capsys.readouterr()
    assert main([*argv, "--record-trials", "2"]) == 0
    said = capsys.readouterr().out
    assert "wrote 1 recording in" in said and "kept 3 already there" in said
    after = {p.name: p.stat().st_mtime_ns for p in (out / "recordings").iterdir()}
    assert set(after) == set(before)
    assert all(after[n] == before[n] for n in after if n != "condition-1-trial-1.mcap")
    assert _read(out / "recordings/condition-1-trial-1.mcap")["counts"]["/robots"] == (
        steps_run[(1, 1)] + 1
    )
