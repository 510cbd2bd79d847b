"""Reading a run's trace back, and its figure: paths over the arena and a state timeline."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from matplotlib.colors import to_hex
from test_animate import STEPS, expected_colors, known_trace

from pushpull.cli.main import main
from pushpull.outputs.trace import Trace
from pushpull.views.traceplot import plot_trace, state_runs


def write_run_folder(folder, trace: Trace):
    """summary.json and trace.csv as `mission run --out` writes them."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "summary.json").write_text(
        json.dumps({"scenario": "known", "seed": 3, "trial": 0, "world": trace.world})
    )
    with open(folder / "trace.csv", "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["step", "agent", "role", "x", "y", "state"])
        for t in range(trace.n_steps):
            for i, role in enumerate(trace.agent_roles):
                x, y = trace.pos[t, i]
                w.writerow([t, i, role, f"{x:.4f}", f"{y:.4f}", trace.state_name(t, i)])
    return folder


def test_a_run_folder_reads_back_as_the_trace(tmp_path):
    trace = known_trace()
    folder = write_run_folder(tmp_path / "run", trace)
    for path in (folder, folder / "trace.csv"):
        back = Trace.load(path)
        assert back.n_steps == STEPS and back.n_agents == 4
        np.testing.assert_allclose(back.pos, trace.pos, atol=1e-4)
        np.testing.assert_array_equal(back.state, trace.state)
        assert back.title == "known: seed 3, trial 0"


def test_a_recorded_run_reads_back_as_it_ran(root, tmp_path):
    from pushpull.targets.simulate import scenario_with_mission, simulate

    scenario = scenario_with_mission(root / "missions/mark.yaml", None)
    team, result = simulate(scenario, steps=80, record=True)
    live = Trace.from_run(team, result)
    run = tmp_path / "run"
    assert (
        main(
            ["mission", "run", str(root / "missions/mark.yaml"), "--steps", "80", "--out", str(run)]
        )
        == 0
    )
    back = Trace.load(run)
    np.testing.assert_allclose(back.pos, live.pos, atol=1e-4)
    np.testing.assert_array_equal(back.state, live.state)
    # The pusher waits out its pause, then pushes.
    pusher = back.world["roles"]["pusher"][0]
    names = [back.state_name(t, pusher) for t in range(back.n_steps)]
    assert names[0] == "Pause" and names[-1] == "PushToGoal"


def test_state_runs_split_a_sequence_where_the_state_changes():
    assert state_runs(np.array([0, 0, 1, 1, 1, 2])) == [(0, 2), (2, 5), (5, 5)]
    assert state_runs(np.array([4])) == [(0, 0)]


def test_the_figure_has_paths_and_a_state_timeline_in_state_colours():
    trace = known_trace()
    fig = plot_trace(trace)
    try:
        arena, timeline = fig.axes
        # One path piece per stretch in one state; the pusher's: pale blue, then its blue.
        lines = [ln for ln in arena.lines if len(ln.get_xdata()) > 1]
        assert len(lines) == sum(len(state_runs(trace.state[:, i])) for i in range(4))
        pusher = [to_hex(ln.get_color()) for ln in lines if ln.get_ydata()[0] == 24.0]
        assert pusher == ["#9ac2dd", "#5d9cc9"]
        # Timeline rows, top to bottom: robot 0 first; each bar in its state's colour.
        bars = timeline.collections
        assert len(bars) == 4
        for i, bar in enumerate(bars):
            colours = [to_hex(c) for c in bar.get_facecolors()]
            starts = [a for a, _ in state_runs(trace.state[:, i])]
            assert colours == [expected_colors(t)[i] for t in starts]
        labels = [t.get_text() for t in timeline.get_yticklabels()]
        assert labels == ["pusher 3", "shill 2", "mark 1", "mark 0"]
    finally:
        fig.clear()


@pytest.mark.parametrize(
    ("suffix", "magic"), [("png", b"\x89PNG"), ("svg", b"<?xml"), ("pdf", b"%PDF")]
)
def test_trace_plot_writes_png_svg_and_pdf(tmp_path, capsys, suffix, magic):
    folder = write_run_folder(tmp_path / "run", known_trace())
    out = tmp_path / f"fig.{suffix}"
    assert main(["trace", "plot", str(folder), "-o", str(out)]) == 0
    assert out.read_bytes().startswith(magic)
    assert f"wrote {out}" in capsys.readouterr().out


def test_trace_plot_takes_a_style_file(tmp_path, write):
    folder = write_run_folder(tmp_path / "run", known_trace())
    style = write("style.yaml", "colors:\n  pusher: {Pause: '#123456'}\n")
    out = tmp_path / "fig.svg"
    assert main(["trace", "plot", str(folder), "-o", str(out), "--style", str(style)]) == 0
    assert "#123456" in out.read_text()


def _break(folder, old: str, new: str) -> None:
    p = folder / "trace.csv"
    p.write_text(p.read_text().replace(old, new, 1))


def _drop_line(folder, number: int) -> None:
    p = folder / "trace.csv"
    lines = p.read_text().splitlines(keepends=True)
    p.write_text("".join(lines[: number - 1] + lines[number:]))


@pytest.mark.parametrize(
    ("damage", "where", "needle"),
    [
        (lambda f: (f / "summary.json").unlink(), "summary.json:0", "no summary.json beside"),
        (lambda f: (f / "summary.json").write_text("{"), "summary.json:1", "not JSON"),
        (lambda f: (f / "summary.json").write_text("{}"), "summary.json:1", "no 'world' block"),
        (lambda f: _break(f, "step,agent", "stp,agent"), "trace.csv:1", "the header must be"),
        (
            lambda f: _break(f, "GoToGoal", "GoHome"),
            "trace.csv:",
            "'GoHome' is not a state of shill",
        ),
        (lambda f: _break(f, "\n0,3,pusher", "\n0,3,mark"), "trace.csv:5", "agent 3 is a pusher"),
        (
            lambda f: _break(f, "\n0,1,mark,", "\n0,9,mark,"),
            "trace.csv:3",
            "agent 9 is not in the team",
        ),
        (
            lambda f: _break(f, "\n0,1,mark,", "\n0,0,mark,"),
            "trace.csv:3",
            "a second row for agent 0",
        ),
        (lambda f: _drop_line(f, 3), "trace.csv:0", "no row for agent 1 at step 0"),
        (lambda f: _break(f, ",24.0000,", ",far,"), "trace.csv:", "could not convert"),
    ],
)
def test_a_broken_run_folder_is_a_located_error(tmp_path, capsys, damage, where, needle):
    folder = write_run_folder(tmp_path / "run", known_trace())
    damage(folder)
    assert main(["trace", "plot", str(folder), "-o", str(tmp_path / "fig.png")]) == 2
    err = capsys.readouterr().err
    assert where in err and needle in err and "Traceback" not in err
    assert not (tmp_path / "fig.png").exists()


def test_trace_plot_refuses_a_missing_folder_and_a_bad_format(tmp_path, capsys):
    assert main(["trace", "plot", str(tmp_path / "nope"), "-o", str(tmp_path / "f.png")]) == 2
    assert "no such file or folder" in capsys.readouterr().err
    folder = write_run_folder(tmp_path / "run", known_trace())
    assert main(["trace", "plot", str(folder), "-o", str(tmp_path / "f.jpg")]) == 2
    assert "name a file ending in .png, .svg, .pdf" in capsys.readouterr().err


def test_a_large_team_timeline_labels_each_role_block():
    rng = np.random.default_rng(0)
    n, steps = 60, 30
    world = json.loads(json.dumps(known_trace().world))
    world["roles"] = {"mark": [0, 50], "shill": [50, 55], "pusher": [55, 60]}
    state = np.zeros((steps, n), dtype=np.int64)
    state[10:, :55] = 1
    trace = Trace(world, rng.uniform(0, 40, (steps, n, 2)), state)
    fig = plot_trace(trace)
    try:
        timeline = fig.axes[1]
        labels = [t.get_text() for t in timeline.get_yticklabels()]
        assert labels == ["mark 0-49", "shill 50-54", "pusher 55-59"]
        assert fig.get_size_inches()[1] < 12  # the panel's height is capped
    finally:
        fig.clear()
