"""Recording each behaviour's weighted vector: the run is unchanged, the numbers are the model's."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import FOLLOW_SHILL_TERMS

from pushpull.cli.args import robot_list
from pushpull.cli.main import main
from pushpull.outputs.runfolder import write_run
from pushpull.outputs.trace import Trace
from pushpull.outputs.vectors import Vectors
from pushpull.runtime.engine import to_velocity
from pushpull.targets.simulate import scenario_with_mission, simulate, summarize

ROOT = Path(__file__).resolve().parent.parent
MARK = ROOT / "missions" / "mark.yaml"


@functools.cache
def default_run(vectors: tuple[int, ...] | None = None):
    scenario = scenario_with_mission(MARK, None)
    return simulate(scenario, record=True, vectors=None if vectors is None else list(vectors))


def test_recording_vectors_leaves_the_run_unchanged():
    _, plain = default_run()
    team, rec = default_run(tuple(range(6)))
    assert plain.trace_terms is None and plain.vector_agents is None
    assert np.array_equal(plain.trace_pos, rec.trace_pos)
    assert np.array_equal(plain.trace_state, rec.trace_state)
    assert np.array_equal(plain.steps_run, rec.steps_run)
    t = rec.trace_pos.shape[0]
    k = sum(len(a.behaviors) for r in team.roles for a in r.assemblages)
    assert rec.trace_terms.shape == (t, 1, 6, k, 2)
    assert rec.trace_total.shape == (t, 1, 6, 2)


def test_the_terms_sum_to_the_vector_that_moved_the_robot():
    team, result = default_run(tuple(range(6)))
    v = Vectors.from_run(team, result)
    assert np.allclose(v.values.sum(axis=2), v.total, atol=1e-5)
    pos = result.trace_pos[:, 0].astype(float)
    moved = pos[1:] - pos[:-1]
    want = to_velocity(v.total[:-1], team.scenario.spec.motion)
    # Away from the arena's edges (where the simulator clamps) the displacement is the sum's.
    xmin, ymin, xmax, ymax = team.world.bounds
    inner = (
        (pos[1:, :, 0] > xmin)
        & (pos[1:, :, 0] < xmax)
        & (pos[1:, :, 1] > ymin)
        & (pos[1:, :, 1] < ymax)
    )
    assert inner.mean() > 0.9
    assert np.allclose(moved[inner], want[inner], atol=1e-4)
    assert np.all(v.total[-1] == 0)  # no motion after the last step


def _gain(assemblage: str, label: str) -> float:
    """The gain a shipped assemblage gives the behaviour of this label."""
    data = yaml.safe_load((ROOT / "assemblages" / assemblage).read_text())
    return next(b["gain"] for b in data["behaviors"] if b.get("label", b["behavior"]) == label)


def test_only_the_running_assemblage_has_vectors_and_follow_shill_is_the_papers():
    team, result = default_run(tuple(range(6)))
    v = Vectors.from_run(team, result)
    names = [t.name for t in v.terms]
    follow = names.index("mark.FollowShill.FollowShill")
    pusher = names.index("mark.FollowShill.Repel(pusher)")
    wander = names.index("mark.AnchoredWander.Wander")
    states = team.roles[0].state_names
    pos = result.trace_pos[:, 0].astype(float)
    shill, push = team.world.roles["shill"].start, team.world.roles["pusher"].start
    checked = 0
    for m in range(team.world.roles["mark"].stop):
        st = result.trace_state[:-1, 0, m]
        in_follow = st == states.index("FollowShill")
        assert in_follow.any()
        # A term of the state not running is zero; the running one's wander is never zero.
        assert np.all(v.values[:-1][in_follow, m, wander] == 0)
        assert np.all(v.values[:-1][~in_follow, m, follow] == 0)
        # FollowShill (Appendix I): d / R_S toward the shill within R_S = 10 m, else zero.
        rel = pos[:-1, shill] - pos[:-1, m]
        d = np.hypot(rel[:, 0], rel[:, 1])
        want = np.where((d <= 10.0)[:, None], rel / 10.0, 0.0)
        assert np.allclose(v.values[:-1][in_follow, m, follow], want[in_follow], atol=1e-4)
        # Repel(pusher): (R - d) / R away from the pusher within R = 10 m, times its gain.
        rel = pos[:-1, m] - pos[:-1, push]
        d = np.hypot(rel[:, 0], rel[:, 1])
        unit = rel / np.where(d > 0, d, 1.0)[:, None]
        want = np.where((d <= 10.0)[:, None], unit * ((10.0 - d) / 10.0)[:, None], 0.0)
        want *= _gain("follow_shill.yaml", "Repel(pusher)")
        assert np.allclose(v.values[:-1][in_follow, m, pusher], want[in_follow], atol=1e-4)
        checked += int(in_follow.sum())
    assert checked > 1000


def test_chosen_robots_only(tmp_path):
    team, result = default_run((1, 4))
    assert result.vector_agents == [1, 4]
    v = Vectors.from_run(team, result)
    _, everyone = default_run(tuple(range(6)))
    assert np.array_equal(v.values, everyone.trace_terms[:, 0, [1, 4]].astype(float))


def test_the_run_folder_keeps_the_vectors_and_the_trace_reads_them(tmp_path):
    team, result = default_run(tuple(range(6)))
    write_run(tmp_path, summarize(team, result), team, result)
    trace = Trace.load(tmp_path)
    assert trace.vectors is not None
    assert np.allclose(trace.vectors.values, result.trace_terms[:, 0], atol=0)
    assert trace.vectors.columns("mark", "FollowShill") == [
        k for k, t in enumerate(trace.vectors.terms) if t.assemblage == "FollowShill"
    ]
    labels = [trace.vectors.terms[k].label for k in trace.vectors.columns("mark", "FollowShill")]
    assert labels == FOLLOW_SHILL_TERMS
    # A run written again without vectors leaves no stale vectors.npz behind.
    _, plain = default_run()
    write_run(tmp_path, summarize(team, plain), team, plain)
    assert not (tmp_path / "vectors.npz").exists()
    assert Trace.load(tmp_path).vectors is None


def test_a_broken_vectors_file_is_a_located_error(tmp_path, capsys):
    team, result = default_run(tuple(range(6)))
    write_run(tmp_path, summarize(team, result), team, result)
    (tmp_path / "vectors.npz").write_bytes(b"not a zip")
    code = main(["trace", "plot", str(tmp_path), "-o", str(tmp_path / "f.png")])
    err = capsys.readouterr().err
    assert code == 2
    assert f"{tmp_path / 'vectors.npz'}" in err and "not a vectors file" in err
    assert "Traceback" not in err
    assert not (tmp_path / "f.png").exists()
    # A file from another run (other steps) is refused too.
    _, short = simulate(scenario_with_mission(MARK, None), steps=20, record=True, vectors=[0])
    (tmp_path / "vectors.npz").write_bytes(Vectors.from_run(team, short).to_bytes())
    assert main(["trace", "plot", str(tmp_path), "-o", str(tmp_path / "f.png")]) == 2
    assert "values has shape" in capsys.readouterr().err


def test_robot_list():
    import argparse

    assert robot_list("all") == "all"
    assert robot_list("None") == []
    assert robot_list("3, 1,3") == [1, 3]
    with pytest.raises(argparse.ArgumentTypeError, match="robot numbers like 0,3,5"):
        robot_list("1-3")


def test_mission_run_records_vectors_by_default_and_checks_the_robots(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["mission", "run", str(MARK), "--steps", "30", "--out", str(out), "--quiet"]) == 0
    assert "vectors.npz" in capsys.readouterr().out
    assert Trace.load(out).vectors.agents.tolist() == list(range(6))
    args = ["mission", "run", str(MARK), "--steps", "30", "--out", str(out), "--quiet", "--force"]
    assert main([*args, "--vectors", "2"]) == 0
    assert Trace.load(out).vectors.agents.tolist() == [2]
    assert main([*args, "--vectors", "none"]) == 0
    assert Trace.load(out).vectors is None
    assert main([*args, "--vectors", "6"]) == 2
    assert "no robot 6 in this team (robots are numbered 0 to 5)" in capsys.readouterr().err
    assert main(["mission", "run", str(MARK), "--steps", "5", "--vectors", "1"]) == 2
    assert "add --out DIR or --animate FILE.html" in capsys.readouterr().err
    gif = tmp_path / "run.gif"  # a GIF draws no vectors: none are recorded for it
    assert (
        main(["mission", "run", str(MARK), "--steps", "5", "--animate", str(gif), "--vectors", "1"])
        == 2
    )
    assert not gif.exists()


def test_trace_plot_vectors_draws_a_following_marks_terms(tmp_path, capsys):
    from matplotlib.colors import to_hex

    from pushpull.outputs.vectors import SUM_COLOR, term_colors
    from pushpull.views.vectorplot import choose_steps, plot_vectors

    team, result = default_run(tuple(range(6)))
    write_run(tmp_path, summarize(team, result), team, result)
    trace = Trace.load(tmp_path)
    steps = choose_steps(trace, 0)
    assert len(steps) == 4 and steps == sorted(steps)
    assert {trace.state_name(t, 0) for t in steps} == {"AnchoredWander", "FollowShill"}
    follow = next(t for t in steps if trace.state_name(t, 0) == "FollowShill")
    fig = plot_vectors(trace, 0, [follow])
    try:
        snapshot = next(ax for ax in fig.axes if ax.get_title().startswith("(a) step"))
        assert snapshot.get_title() == f"(a) step {follow}: FollowShill"
        arrows = [a for a in snapshot.texts if getattr(a, "arrow_patch", None) is not None]
        v = trace.vectors
        cols = v.columns("mark", "FollowShill")
        vecs = [*v.values[follow, 0, cols], v.total[follow, 0]]
        colours = term_colors(v.terms)
        want = [colours[v.terms[c].label] for c in cols] + [SUM_COLOR]
        drawn = [(c, vec) for c, vec in zip(want, vecs, strict=True) if np.hypot(*vec) > 0]
        assert len(arrows) == len(drawn) >= 5  # FollowShill, Repel(pusher), ..., the sum
        for a, (colour, vec) in zip(arrows, drawn, strict=True):
            assert to_hex(a.arrow_patch.get_edgecolor()) == colour
            (x0, y0), (x1, y1) = a.xyann, a.xy
            assert np.arctan2(y1 - y0, x1 - x0) == pytest.approx(
                np.arctan2(vec[1], vec[0]), abs=1e-6
            )
        bars = fig.axes[fig.axes.index(snapshot) + 1]
        assert [t.get_text() for t in bars.get_yticklabels()] == [*FOLLOW_SHILL_TERMS, "sum"]
    finally:
        fig.clear()
    out = tmp_path / "why.pdf"
    assert main(["trace", "plot", str(tmp_path), "--vectors", "0", "-o", str(out)]) == 0
    assert out.read_bytes()[:4] == b"%PDF"
    assert (
        main(
            [
                "trace",
                "plot",
                str(tmp_path),
                "--vectors",
                "0",
                "--steps",
                f"{follow},3",
                "-o",
                str(out),
                "--force",
            ]
        )
        == 0
    )
    capsys.readouterr()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--vectors", "9"], "robots are numbered 0 to 5"),
        (["--vectors", "0", "--steps", "99999"], "--steps: step 99999 is not a step with motion"),
        (["--vectors", "0", "--steps", "1,2,3,4,5,6,7"], "give 1 to 6 steps"),
        (["--steps", "3"], "--steps chooses the steps of --vectors ROBOT"),
    ],
)
def test_trace_plot_vectors_refuses_what_it_cannot_draw(tmp_path, capsys, args, needle):
    team, result = default_run(tuple(range(6)))
    write_run(tmp_path, summarize(team, result), team, result)
    out = tmp_path / "why.png"
    assert main(["trace", "plot", str(tmp_path), *args, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert not out.exists()


def test_trace_plot_vectors_names_the_fix_when_nothing_was_recorded(tmp_path, capsys):
    team, result = default_run((2,))
    write_run(tmp_path, summarize(team, result), team, result)
    out = tmp_path / "why.png"
    assert main(["trace", "plot", str(tmp_path), "--vectors", "0", "-o", str(out)]) == 2
    assert "robot 0's vectors were not recorded (recorded: 2)" in capsys.readouterr().err
    _, plain = default_run()
    write_run(tmp_path, summarize(team, plain), team, plain)
    assert main(["trace", "plot", str(tmp_path), "--vectors", "0", "-o", str(out)]) == 2
    assert "this run has no vectors.npz" in capsys.readouterr().err
    assert not out.exists()


def test_a_run_folder_replays_with_its_vectors_and_its_fsas(tmp_path, capsys):
    from pushpull.views.replay import fsa_svgs, replay_data
    from pushpull.views.style import default_style

    out = tmp_path / "run"
    assert main(["mission", "run", str(MARK), "--steps", "80", "--out", str(out), "--quiet"]) == 0
    html = tmp_path / "run.html"
    assert main(["trace", "animate", str(out), "-o", str(html), "--quiet"]) == 0
    capsys.readouterr()
    trace = Trace.load(out)
    data = replay_data(trace)
    assert data["vectors"]["agents"] == list(range(6))
    assert data["initial"] == {
        "mark": "AnchoredWander",
        "shill": "AnchoredWander",
        "pusher": "Pause",
    }
    # frame by frame, the terms of the state's assemblage: 4 while a mark wanders, 5 following
    values = data["vectors"]["values"]["0"]
    n_terms = [4 if trace.state_name(t, 0) == "AnchoredWander" else 5 for t in range(trace.n_steps)]
    assert len(values) == 2 * sum(n_terms)
    svgs = fsa_svgs(trace, default_style())
    assert set(svgs) == {"mark", "shill", "pusher"}
    assert 'id="fsa-mark-state:FollowShill"' in svgs["mark"]
    assert 'id="fsa-pusher-transition:Pause:PushToGoal"' in svgs["pusher"]
    text = html.read_text()
    assert text.count("<svg") == 3 and '"vectors":{' in text


def test_big_teams_record_no_vectors_unless_asked(tmp_path, capsys):
    scale = ROOT / "scenarios" / "scale.yaml"
    out = tmp_path / "big"
    args = [
        "mission",
        "run",
        str(MARK),
        "--scenario",
        str(scale),
        "--steps",
        "2",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    assert (
        "a team of 1025 robots records no behaviour vectors unless asked" in capsys.readouterr().err
    )
    assert not (out / "vectors.npz").exists()
    assert main([*args, "--force", "--vectors", "3,1020", "--quiet"]) == 0
    assert Trace.load(out).vectors.agents.tolist() == [3, 1020]


def test_a_page_holds_the_vectors_of_as_many_robots_as_its_budget_allows(monkeypatch):
    from pushpull.views import replay

    team, result = default_run(tuple(range(6)))
    trace = Trace.from_run(team, result)
    whole = replay.vector_data(trace, list(range(trace.n_steps)))
    assert whole["agents"] == list(range(6)) and whole["left_out"] == 0
    monkeypatch.setattr(replay, "VECTOR_BUDGET", 2 * trace.n_steps * 6 * 2 + 10)
    part = replay.vector_data(trace, list(range(trace.n_steps)))
    assert part["agents"] == [0, 1] and part["left_out"] == 4
    assert set(part["values"]) == {"0", "1"}
