"""GIF and MP4 animations: one frame per shown step, robots in their (role, state) colours."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from pushpull.cli.main import main
from pushpull.errors import SpecError
from pushpull.outputs.trace import Trace, frame_steps
from pushpull.views.animate import Animator, check_options, write_animation
from pushpull.views.style import default_style, load_style

# The default colours: each role's hue, its first state a tint and its last the full colour.
MARK_WANDER, MARK_FOLLOW = "#a0d4a0", "#2ca02c"
SHILL_WANDER, SHILL_GO = "#cbab95", "#8b4513"
PUSHER_PAUSE, PUSHER_PUSH, PUSHER_DONE = "#9ac2dd", "#5d9cc9", "#1f77b4"

WORLD = {
    "bounds": [0.0, 0.0, 100.0, 40.0],
    "regions": {
        "start": {"center": [15.0, 20.0], "radius": 8.0},
        "goal": {"center": [85.0, 20.0], "radius": 8.0},
    },
    "obstacles": [{"center": [50.0, 20.0], "radius": 2.0}],
    "roles": {"mark": [0, 2], "shill": [2, 3], "pusher": [3, 4]},
    "states": {
        "mark": ["AnchoredWander", "FollowShill"],
        "shill": ["AnchoredWander", "GoToGoal"],
        "pusher": ["Pause", "PushToGoal", "Done"],
    },
}
STEPS = 40


def known_trace() -> Trace:
    """Four robots moving right along separate lines, changing state at known steps.

    The pusher pauses until step 10, then pursues; the shill heads for the goal from step 10;
    mark 0 follows from step 20, mark 1 from step 25.
    """
    t = np.arange(STEPS, dtype=float)
    pos = np.zeros((STEPS, 4, 2))
    pos[:, 0] = np.stack([14 + 1.5 * t, np.full(STEPS, 8.0)], axis=1)
    pos[:, 1] = np.stack([14 + 1.5 * t, np.full(STEPS, 32.0)], axis=1)
    pos[:, 2] = np.stack([17 + 1.5 * t, np.full(STEPS, 16.0)], axis=1)
    pos[:, 3] = np.stack([4 + 1.5 * t, np.full(STEPS, 24.0)], axis=1)
    state = np.zeros((STEPS, 4), dtype=np.int64)
    state[20:, 0] = 1
    state[25:, 1] = 1
    state[10:, 2] = 1
    state[10:, 3] = 1
    return Trace(world=json.loads(json.dumps(WORLD)), pos=pos, state=state, title="known")


def expected_colors(t: int) -> list[str]:
    return [
        MARK_FOLLOW if t >= 20 else MARK_WANDER,
        MARK_FOLLOW if t >= 25 else MARK_WANDER,
        SHILL_GO if t >= 10 else SHILL_WANDER,
        PUSHER_PUSH if t >= 10 else PUSHER_PAUSE,
    ]


def rgb(hex_color: str) -> np.ndarray:
    return np.array([int(hex_color[k : k + 2], 16) for k in (1, 3, 5)])


def assert_robot_colors(picture: np.ndarray, anim: Animator, trace: Trace, t: int, tol: int):
    for i, want in enumerate(expected_colors(t)):
        col, row = anim.pixel_of(*trace.pos[t, i])
        got = picture[row, col].astype(int)
        assert np.abs(got - rgb(want)).max() <= tol, (t, i, got, want)


def test_frame_steps_cover_the_run_and_end_on_the_last_step():
    assert frame_steps(40) == list(range(40))
    assert frame_steps(40, 7) == [0, 7, 14, 21, 28, 35, 39]
    assert frame_steps(40, 13) == [0, 13, 26, 39]
    assert frame_steps(1, 5) == [0]
    with pytest.raises(ValueError):
        frame_steps(10, 0)


def test_default_style_colours_by_role_with_states_as_shades():
    trace = known_trace()
    colors = trace.colors(default_style())
    for t in (0, 9, 10, 19, 20, 24, 25, 39):
        assert list(colors[t]) == expected_colors(t)


def test_each_frame_shows_robots_in_their_state_colours():
    trace = known_trace()
    anim = Animator(trace)
    try:
        for t in (0, 10, 22, 39):
            assert_robot_colors(anim.frame(t), anim, trace, t, tol=0)
    finally:
        anim.close()


def test_gif_has_one_frame_per_shown_step_with_the_right_colours(tmp_path):
    trace = known_trace()
    out = tmp_path / "run.gif"
    assert write_animation(trace, out, every=7) == 7
    gif = Image.open(out)
    assert gif.n_frames == len(frame_steps(STEPS, 7)) == 7
    anim = Animator(trace)
    assert gif.size == anim.size
    try:
        for k, t in enumerate(frame_steps(STEPS, 7)):
            gif.seek(k)
            picture = np.asarray(gif.convert("RGB"))
            assert_robot_colors(picture, anim, trace, t, tol=8)
    finally:
        anim.close()


def test_every_step_is_a_frame_by_default(tmp_path):
    out = tmp_path / "all.gif"
    assert write_animation(known_trace(), out) == STEPS
    assert Image.open(out).n_frames == STEPS


def test_trails_draw_the_path_behind_each_robot_in_its_state_colour():
    trace = known_trace()
    plain, trails = Animator(trace), Animator(trace, trails=True)
    try:
        # Where the pusher was at step 20, well behind where it is at step 39.
        col, row = plain.pixel_of(*trace.pos[20, 3])
        ground = plain.frame(39)[row, col].astype(int)
        trail = trails.frame(39)[row, col].astype(int)
        assert (ground >= 245).all()  # the empty arena
        r, g, b = trail
        assert b > g > r and b - r > 60  # the pusher's pursuing blue: it was pursuing then
        # Before the robot got there, there is no trail.
        assert (trails.frame(15)[row, col].astype(int) >= 245).all()
    finally:
        plain.close()
        trails.close()


def test_mp4_has_one_frame_per_shown_step(tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    trace = known_trace()
    out = tmp_path / "run.mp4"
    assert write_animation(trace, out, every=3) == len(frame_steps(STEPS, 3))
    n, _ = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert n == len(frame_steps(STEPS, 3))
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    w, h = meta["size"]
    first = np.frombuffer(next(reader), dtype=np.uint8).reshape(h, w, 3)
    reader.close()
    anim = Animator(trace)
    try:
        assert (w, h) == anim.size
        assert_robot_colors(first, anim, trace, 0, tol=40)  # lossy video: colours come close
    finally:
        anim.close()


def test_a_style_file_overrides_colours_and_markers(write):
    style_file = write(
        "style.yaml",
        """
        colors:
          pusher: {Pause: red}
          "*": {AnchoredWander: "#000080"}
        markers: {shill: "^"}
        """,
    )
    style = load_style(style_file)
    colors = known_trace().colors(style)
    assert colors[0, 3] == "#ff0000"
    assert colors[0, 0] == "#000080" and colors[0, 2] == "#000080"
    assert colors[39, 3] == PUSHER_PUSH  # the rest of the defaults stand
    assert style.marker("shill") == "^" and style.marker("pusher") == "s"


def test_roles_no_entry_names_get_colours_of_their_own():
    style = default_style()
    palette = style.palette(
        {"scout": ["Search", "Report", "AnchoredWander"], "relay": ["Report", "Hold"], "mark": []}
    )
    assert palette["scout"]["AnchoredWander"] == "#9467bd"  # a role's last state: its colour
    assert palette["relay"]["Hold"] == "#17becf"
    assert palette["relay"]["Report"] != palette["scout"]["Report"]  # the hue is the role's
    everything = [c for table in palette.values() for c in table.values()]
    assert len(set(everything)) == 5
    assert not set(everything) & set(style.roles.values())
    many = style.palette({"r": [f"S{k}" for k in range(40)]})["r"]
    assert len(set(many.values())) == 40
    roles = style.role_colors([f"role{k}" for k in range(30)])
    assert len(set(roles.values())) == 30


def test_a_style_file_sets_a_roles_colour_and_its_states_follow(write):
    style = load_style(write("style.yaml", 'roles: {mark: "#ff0000"}\n'))
    palette = style.palette(WORLD["states"])
    assert palette["mark"] == {"AnchoredWander": "#ff8c8c", "FollowShill": "#ff0000"}
    assert palette["pusher"]["PushToGoal"] == PUSHER_PUSH


@pytest.mark.parametrize(
    ("text", "line", "needle"),
    [
        ("colors:\n  pusher: {Pause: bleu}\n", 2, "'bleu' is not a colour"),
        ("colors:\n  pusher: {Pause: 0.5}\n", 2, "grey level in quotes"),
        ("colours:\n  pusher: {Pause: red}\n", 1, "did you mean 'colors'"),
        ("markers: {mark: star}\n", 1, "not a marker shape"),
        ("- red\n", 1, "must be a YAML mapping"),
    ],
)
def test_a_bad_style_file_is_a_located_error(write, text, line, needle):
    path = write("bad.yaml", text)
    with pytest.raises(SpecError) as err:
        load_style(path)
    p = err.value.problems[0]
    assert p.file == str(path) and p.line == line and needle in p.message


def test_unknown_animation_formats_are_refused_before_any_work(tmp_path):
    with pytest.raises(SpecError) as err:
        check_options(tmp_path / "run.avi")
    assert ".gif, .mp4, .html" in err.value.problems[0].message


def test_mission_run_animates_a_short_run(root, tmp_path, capsys):
    out = tmp_path / "run.gif"
    rc = main(
        [
            "mission",
            "run",
            str(root / "missions/mark.yaml"),
            "--steps",
            "30",
            "--animate",
            str(out),
            "--every",
            "10",
            "--trails",
            "--quiet",
        ]
    )
    assert rc == 0
    assert f"wrote      {out} (4 frames)" in capsys.readouterr().out
    assert Image.open(out).n_frames == 4  # steps 0, 10, 20, 30


def test_the_frame_rate_sets_each_frame_time(tmp_path):
    trace = known_trace()
    gif = tmp_path / "slow.gif"
    write_animation(trace, gif, every=10, fps=10)
    image = Image.open(gif)
    for k in range(image.n_frames):
        image.seek(k)
        assert image.info["duration"] == 100  # ms
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    mp4 = tmp_path / "slow.mp4"
    frames = write_animation(trace, mp4, every=2, fps=12)
    n, seconds = imageio_ffmpeg.count_frames_and_secs(str(mp4))
    assert n == frames and seconds == pytest.approx(frames / 12, abs=0.1)


@pytest.mark.parametrize(
    ("name", "fps", "needle"),
    [
        ("run.gif", 60, "--fps 60: a .gif plays at 1 to 50 frames a second"),
        ("run.html", 10, "--fps 10: the replay page has its own speed control"),
    ],
)
def test_a_frame_rate_a_format_cannot_play_is_refused_before_any_work(
    root, tmp_path, capsys, name, fps, needle
):
    with pytest.raises(SpecError) as err:
        check_options(tmp_path / name, fps=fps)
    assert needle in err.value.problems[0].message
    out = tmp_path / name
    args = ["mission", "run", str(root / "missions/mark.yaml"), "--animate", str(out)]
    assert main([*args, "--fps", str(fps)]) == 2
    assert f"{out}:0:0: error: {needle}" in capsys.readouterr().err
    assert not out.exists()


def test_mission_run_refuses_a_bad_animation_option(root, tmp_path, capsys):
    rc = main(["mission", "run", str(root / "missions/mark.yaml"), "--animate", "x.avi"])
    assert rc == 2
    assert "x.avi:0:0: error: cannot write an animation as '.avi'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as stop:
        main(
            [
                "mission",
                "run",
                str(root / "missions/mark.yaml"),
                "--animate",
                "x.gif",
                "--every",
                "0",
            ]
        )
    assert stop.value.code == 2
    assert "--every: must be a whole number of at least 1" in capsys.readouterr().err


def test_trace_animate_reads_a_run_folder(root, tmp_path, capsys):
    run = tmp_path / "run"
    assert (
        main(
            ["mission", "run", str(root / "missions/mark.yaml"), "--steps", "20", "--out", str(run)]
        )
        == 0
    )
    out = tmp_path / "again.gif"
    assert main(["trace", "animate", str(run), "-o", str(out), "--every", "5", "--quiet"]) == 0
    assert "(5 frames)" in capsys.readouterr().out
    assert Image.open(out).n_frames == 5


def test_gif_bytes_are_a_gif(tmp_path):
    out = tmp_path / "x.gif"
    write_animation(known_trace(), out, every=20)
    assert Path(out).read_bytes()[:6] == b"GIF89a"
    assert Image.open(io.BytesIO(out.read_bytes())).format == "GIF"


def test_the_style_example_in_the_docs_is_a_valid_style_file(root, tmp_path):
    import re

    text = (root / "docs/watching.md").read_text()
    block = next(b for b in re.findall(r"```yaml\n(.*?)```", text, flags=re.S) if "colors:" in b)
    (tmp_path / "style.yaml").write_text(block)
    style = load_style(tmp_path / "style.yaml")
    palette = style.palette(WORLD["states"])
    assert palette["mark"] == {"AnchoredWander": "#f2c500", "FollowShill": "#2ca02c"}
    assert palette["shill"] == {"AnchoredWander": "#f2c500", "GoToGoal": "#8b4513"}
    assert palette["pusher"] == {"Pause": "#1f77b4", "PushToGoal": "#ffa500", "Done": "#808080"}
    assert style.marker("shill") == "o" and style.marker("pusher") == "s"


def test_a_role_without_robots_is_left_out(tmp_path):
    trace = known_trace()
    trace.world["roles"]["scout"] = [4, 4]
    trace.world["states"]["scout"] = ["Search"]
    assert list(trace.colors(default_style())[0]) == expected_colors(0)
    assert "scout" not in trace.role_states()
    assert write_animation(trace, tmp_path / "x.gif", every=20) == 3
    assert write_animation(trace, tmp_path / "x.html", every=20) == 3


def test_gif_text_is_at_least_11_pixels_tall(tmp_path):
    """Every text of a frame (legend, counter, title, ticks, regions) is 11 pixels tall."""
    trace = known_trace()
    out = tmp_path / "run.gif"
    write_animation(trace, out, every=20)
    gif = Image.open(out)
    picture = np.asarray(gif.convert("RGB")).astype(int)
    anim = Animator(trace)
    try:
        from matplotlib.text import Text

        anim.frame(0)  # the counter as the first frame shows it
        renderer = anim.fig.canvas.get_renderer()
        ticks = set()  # tick labels beyond the axes' limits are not drawn
        for axis in (anim.ax.xaxis, anim.ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            ticks |= {id(t.label1) for t in axis.get_major_ticks() if not lo <= t.get_loc() <= hi}
        texts = [
            t
            for t in anim.fig.findobj(Text)
            if t.get_text().strip() and t.get_visible() and id(t) not in ticks
        ]
        assert len(anim.legend.get_texts()) == 7
        assert {"known", "step 0 / 39", "x (m)", "start", "mark FollowShill"} <= {
            t.get_text() for t in texts
        }
        height = anim.size[1]
        for text in texts:
            box = text.get_window_extent(renderer)
            top, bottom = int(height - box.y1), int(np.ceil(height - box.y0))
            left, right = int(box.x0), int(np.ceil(box.x1))
            ink = (picture[top:bottom, left:right] < 180).all(axis=2).any(axis=1)
            rows = np.flatnonzero(ink)
            assert len(rows), text.get_text()
            assert text.get_fontsize() >= 11
            # Capitals, digits and tall letters ink the height of the type (lower case less).
            if any(c.isupper() or c.isdigit() or c in "bdhkl" for c in text.get_text()):
                assert rows[-1] - rows[0] + 1 >= 11, (text.get_text(), rows[-1] - rows[0] + 1)
    finally:
        anim.close()
