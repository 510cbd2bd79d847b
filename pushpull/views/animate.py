"""Animations of a run: GIF (Pillow), MP4 (imageio-ffmpeg) or the HTML replay page.

Each frame shows the arena, its regions and obstacles, every robot coloured by its role and FSA
state (see `pushpull.views.style`), a legend and a step counter; trails optionally draw each robot's
path so far. The still parts are drawn once and each frame only redraws the robots, so long
runs render quickly.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pushpull.errors import Problem, SpecError
from pushpull.outputs.files import format_from_suffix
from pushpull.outputs.progress import Progress
from pushpull.outputs.trace import Trace, frame_steps
from pushpull.views.style import Style, default_style, plain_text
from pushpull.views.traceplot import (
    ARENA_COLOR,
    draw_arena,
    figure_aspect,
    legend_handles,
    path_order,
    state_runs,
)

if TYPE_CHECKING:
    from matplotlib.lines import Line2D

FORMATS = ("gif", "mp4", "html")
WIDTH_PX = 800  # frame width; the height follows the arena's shape
DPI = 100
FPS = 30
GIF_MAX_FPS = 50  # GIF frame times are in hundredths of a second; browsers slow faster ones
MP4_MAX_FPS = 120
ROBOT_SIZE = 60.0  # marker area in points^2
TEXT_PT = 11.0  # every text of a frame: at 100 dpi its capitals and digits are 11 px tall
TRAIL_WIDTH = 1.6  # points
TRAIL_ALPHA = 0.85
CLEAR = 255  # the GIF palette index left free (the palette has 255 colours) for "unchanged"


def check_animation_path(path: str | Path) -> str:
    """The animation format named by the file's suffix; SpecError for one we cannot write."""
    fmt = format_from_suffix(path, FORMATS, "an animation")
    if fmt == "mp4":
        _ffmpeg(str(path))
    return fmt


def check_options(
    path: str | Path, style_file: str | Path | None = None, fps: int | None = None
) -> Style:
    """Check an animation's file name, frame rate and style file before any work.

    Returns the style to draw with. `fps` (None: the default) applies to GIF and MP4; a GIF
    holds at most 50 frames a second, since it stores each frame's time in hundredths of a
    second and browsers slow faster GIFs down.
    """
    from pushpull.views.style import load_style

    fmt = check_animation_path(path)
    if fps is not None:
        top = {"gif": GIF_MAX_FPS, "mp4": MP4_MAX_FPS}.get(fmt)
        if top is None:
            why = "the replay page has its own speed control; leave out --fps"
        elif not 1 <= fps <= top:
            why = f"a .{fmt} plays at 1 to {top} frames a second"
        else:
            why = ""
        if why:
            raise SpecError([Problem(str(path), 0, 0, f"--fps {fps}: {why}")])
    return load_style(style_file)


def _ffmpeg(path: str) -> str:
    try:
        import imageio_ffmpeg
    except ImportError:
        raise SpecError(
            [
                Problem(
                    path,
                    0,
                    0,
                    "writing MP4 needs the imageio-ffmpeg package: pip install 'pushpull-robotics[animate]' "
                    "(or write a .gif or .html instead)",
                )
            ]
        ) from None
    return imageio_ffmpeg.get_ffmpeg_exe()


class Animator:
    """A figure of the arena whose robots can be put at any step and read back as an image."""

    @plain_text
    def __init__(
        self,
        trace: Trace,
        style: Style | None = None,
        trails: bool = False,
        width_px: int = WIDTH_PX,
        dpi: int = DPI,
    ):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.colors import to_rgba_array
        from matplotlib.figure import Figure

        self.trace = trace
        self.style = style or default_style()
        self.colors = trace.colors(self.style)
        self._rgba = to_rgba_array(self.colors.ravel()).reshape(*self.colors.shape, 4)
        world = trace.world
        handles = legend_handles(trace, self.style)
        ncol = min(len(handles), 3)
        rows = math.ceil(len(handles) / max(ncol, 1))
        w_in = width_px / dpi
        h_in = 0.9 * w_in * figure_aspect(world["bounds"]) + 1.2 + 0.24 * rows
        h_px = 16 * math.ceil(h_in * dpi / 16)  # video encoders want sizes in blocks of 16
        # A Figure of its own on an Agg canvas: pyplot's global state is left alone.
        self.fig = Figure(figsize=(w_in, h_px / dpi), dpi=dpi, layout="constrained")
        self._canvas = FigureCanvasAgg(self.fig)  # the figure's canvas, as its Agg self
        self.ax = ax = self.fig.add_subplot()
        draw_arena(ax, world, fontsize=TEXT_PT)
        ax.set_xlabel("x (m)", fontsize=TEXT_PT)
        ax.tick_params(labelsize=TEXT_PT)
        ax.set_title(trace.title, loc="left", fontsize=TEXT_PT)
        self.legend = self.fig.legend(
            handles=handles,
            loc="outside lower center",
            ncol=ncol,
            fontsize=TEXT_PT,
            frameon=False,
            handletextpad=0.3,
            columnspacing=1.2,
        )
        self._groups = []  # (agent indices, scatter) per role
        for role, (a, b) in world["roles"].items():
            if b > a:
                sc = ax.scatter(
                    trace.pos[0, a:b, 0],
                    trace.pos[0, a:b, 1],
                    s=ROBOT_SIZE,
                    marker=self.style.marker(role),
                    edgecolors="black",
                    linewidths=0.6,
                    zorder=4,
                    animated=True,
                )
                self._groups.append((np.arange(a, b), sc))
        # Trails: one polyline per stretch an agent spends in one state, in that state's colour.
        self._trails: list[tuple[int, int, int, Line2D]] = []  # (agent, first, last step, line)
        if trails:  # the most numerous role underneath, so that it hides no lone robot's trail
            for i in path_order(trace):
                for a, b in state_runs(trace.state[:, i]):
                    (line,) = ax.plot(
                        [],
                        [],
                        lw=TRAIL_WIDTH,
                        alpha=TRAIL_ALPHA,
                        color=self.colors[a, i],
                        solid_capstyle="round",
                        zorder=3,
                        animated=True,
                    )
                    self._trails.append((i, int(a), int(b), line))
        self._counter = ax.text(
            1.0,
            1.02,
            "",
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontsize=TEXT_PT,
            animated=True,
        )
        self.fig.canvas.draw()
        self.fig.set_layout_engine("none")  # freeze the layout: every frame lines up
        self._background = self._canvas.copy_from_bbox(self.fig.bbox)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of a frame in pixels."""
        w, h = self.fig.canvas.get_width_height()
        return int(w), int(h)

    def pixel_of(self, x: float, y: float) -> tuple[int, int]:
        """(column, row) of an arena point in a frame."""
        dx, dy = self.ax.transData.transform((x, y))
        return round(float(dx) - 0.5), round(self.size[1] - float(dy) - 0.5)

    def frame(self, t: int) -> np.ndarray:
        """[height, width, 3] uint8: the picture at step `t`."""
        canvas, trace = self._canvas, self.trace
        canvas.restore_region(self._background)
        for i, a, b, line in self._trails:
            if a < t:
                line.set_data(
                    trace.pos[a : min(b, t) + 1, i, 0], trace.pos[a : min(b, t) + 1, i, 1]
                )
                self.ax.draw_artist(line)
        for idx, sc in self._groups:
            sc.set_offsets(trace.pos[t, idx])
            sc.set_facecolor(self._rgba[t, idx])
            self.ax.draw_artist(sc)
        self._counter.set_text(f"step {t} / {trace.n_steps - 1}")
        self.ax.draw_artist(self._counter)
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    def swatch(self, rows: int = 12) -> np.ndarray:
        """[rows * 6, width, 3] uint8 patches of every state colour, full and faded on the arena."""
        from matplotlib.colors import to_rgb

        width = self.size[0]
        ground = np.array(to_rgb(ARENA_COLOR))
        colours = sorted({c for c in self.colors.ravel()})
        cell = max(width // max(len(colours), 1), 1)
        strip = np.tile(ground, (rows * 6, width, 1))
        for k, c in enumerate(colours):
            for j, alpha in enumerate((1.0, TRAIL_ALPHA, 0.6, 0.45, 0.3, 0.15)):
                mix = alpha * np.array(to_rgb(c)) + (1 - alpha) * ground
                strip[j * rows : (j + 1) * rows, k * cell : (k + 1) * cell] = mix
        return np.round(strip * 255).astype(np.uint8)

    def close(self) -> None:
        """Let go of the figure and its saved background."""
        self._background = None
        self.fig.clear()


def _partial(out: Path) -> Path:
    """A new file beside `out` to write into and rename when complete: its own name, so that
    neither a file of the user's nor another run's partial file is ever replaced."""
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(
        dir=out.parent, prefix=f".{out.stem}.", suffix=f".partial{out.suffix}"
    )
    os.close(fd)
    os.chmod(name, 0o644)  # as any other file written (mkstemp's own is private)
    return Path(name)


def _write_gif(frames, out: Path, fps: int, swatch: np.ndarray) -> None:
    """Write frames to a looping GIF with Pillow, one frame at a time.

    One palette serves every frame: it is made from the first frame (whose legend holds every
    state colour) and `swatch` (those colours faded, as trails draw them), so colours stay the
    same from frame to frame. Each frame after the first stores only the rectangle that
    changed, and nothing is kept in memory but the frame before, so long runs cost no more
    memory than short ones.
    """
    from PIL import GifImagePlugin, Image

    duration = round(1000 / fps)
    tmp = _partial(out)
    try:
        with open(tmp, "wb") as fp:
            palette = previous = None
            for rgb in frames:
                if palette is None:
                    source = np.concatenate([rgb, swatch[:, : rgb.shape[1]]], axis=0)
                    palette = Image.fromarray(source).quantize(
                        colors=255, method=Image.Quantize.MEDIANCUT
                    )
                frame = Image.fromarray(rgb).quantize(palette=palette, dither=Image.Dither.NONE)
                index = np.asarray(frame)
                extra: dict[str, int]  # GIF options of this frame's part
                if previous is None:
                    info = {"loop": 0, "duration": duration, "optimize": False}
                    header, _ = GifImagePlugin.getheader(frame, info=info)
                    fp.write(b"".join(header))
                    box = (0, 0, *frame.size)
                    part, extra = frame, {}
                else:
                    box = _changed_box(previous, index)
                    part, extra = frame.crop(box), {}
                    left, top, right, bottom = box
                    same = previous[top:bottom, left:right] == index[top:bottom, left:right]
                    if same.any() and not (index == CLEAR).any():
                        # Unchanged pixels become see-through: they compress to almost nothing.
                        part.paste(CLEAR, mask=Image.fromarray(same.astype(np.uint8) * 255))
                        extra = {"transparency": CLEAR}
                data = GifImagePlugin.getdata(
                    part, offset=box[:2], duration=duration, disposal=1, **extra
                )
                fp.write(b"".join(data))
                previous = index
            fp.write(b";")
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _changed_box(before: np.ndarray, after: np.ndarray) -> tuple[int, int, int, int]:
    """(left, top, right, bottom) around the pixels that differ; one pixel if none do."""
    changed = before != after
    rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
    if not len(rows):
        return (0, 0, 1, 1)
    return (int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1)


def _write_mp4(frames, out: Path, size: tuple[int, int], fps: int) -> None:
    import imageio_ffmpeg

    _ffmpeg(str(out))
    tmp = _partial(out)
    writer = imageio_ffmpeg.write_frames(
        str(tmp),
        size,
        fps=fps,
        codec="libx264",
        pix_fmt_in="rgb24",
        pix_fmt_out="yuv420p",
        quality=7,
        macro_block_size=16,
        ffmpeg_log_level="error",
    )
    try:
        writer.send(None)
        for rgb in frames:
            writer.send(np.ascontiguousarray(rgb))
        writer.close()
        os.replace(tmp, out)
    except BaseException:
        writer.close()
        tmp.unlink(missing_ok=True)
        raise


def write_animation(
    trace: Trace,
    out: str | Path,
    every: int = 1,
    trails: bool = False,
    style: Style | None = None,
    fps: int | None = None,
    quiet: bool = False,
) -> int:
    """Write the trace as a .gif, .mp4 or .html file (by suffix); returns the number of frames.

    `fps` is the frame rate of a GIF or MP4 (None: FPS).
    """
    out = Path(out)
    fps = fps or FPS
    fmt = check_animation_path(out)
    steps = frame_steps(trace.n_steps, every)
    if fmt == "html":
        from pushpull.views.replay import write_replay

        write_replay(trace, out, every=every, style=style)
        return len(steps)
    from pushpull.spec.admission import admit_figure

    admit_figure(trace, out, paths=trails)  # a trail per stretch in one state: sized by the trace
    anim = Animator(trace, style, trails=trails)
    progress = Progress(len(steps), label=f"drawing {out.name}", unit="frames", quiet=quiet)

    def frames():
        for t in steps:
            yield anim.frame(t)
            progress.update()

    try:
        if fmt == "gif":
            _write_gif(frames(), out, fps, anim.swatch())
        else:
            _write_mp4(frames(), out, anim.size, fps)
    finally:
        progress.close()
        anim.close()
    return len(steps)


__all__ = ["FORMATS", "Animator", "check_animation_path", "write_animation"]
