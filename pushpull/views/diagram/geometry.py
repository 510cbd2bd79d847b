"""A laid-out diagram as plain geometry, in points (1/72 in), shared by every drawing backend.

A layout turns a graph into a `Drawing`: node outlines with their text, edges as chains of cubic
Bézier segments with a label box each, panels (one per role in a team view) and a title. The
matplotlib and TikZ backends draw exactly this geometry, and `Drawing.problems()` checks it for
overlaps (a label on a state, on another label or on a line; a line through a state).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Literal

Pt = tuple[float, float]
Seg = tuple[Pt, Pt, Pt, Pt]  # a cubic Bézier segment: start, two controls, end
Rect = tuple[float, float, float, float]  # x0, y0, x1, y1
FontStyle = Literal["normal", "italic", "oblique"]  # a font's style, as matplotlib names it

ARROW = 18.0  # length of the initial-state arrow (pt)
LINE_SPACING = 1.3  # line height as a multiple of the font size
DOUBLE_GAP = 2.2  # gap between the two outlines of a final state (pt)
#: How much nearer a label must be to its own line than to any other, so that a reader pairs
#: it with the right arrow at a glance (pt).
LABEL_MARGIN = 2.0


@dataclass(frozen=True)
class Style:
    """How a diagram looks. Sizes are in points, at the size the figure is printed."""

    font: str = "DejaVu Sans"
    size: float = 9.0  # state names
    label_size: float = 8.0  # transition labels, behaviour rows
    detail: bool = False  # list each state's behaviours and gains
    grayscale: bool = False
    shape: str = "ellipse"  # ellipse | circle (the outline of a state without detail)
    line_width: float = 0.8

    @property
    def colors(self) -> dict[str, str]:
        """Colours by role of the element; the grayscale set prints the same on any printer."""
        if self.grayscale:
            return {
                "fill": "#FFFFFF",
                "stroke": "#000000",
                "edge": "#000000",
                "text": "#000000",
                "label": "#000000",
                "watch": "#555555",
                "panel": "#777777",
                "panel_fill": "#F4F4F4",
                "rule": "#777777",
            }
        return {
            "fill": "#EAF1FB",
            "stroke": "#1F3A5F",
            "edge": "#2B2B2B",
            "text": "#111111",
            "label": "#1A1A1A",
            "watch": "#B03A2E",
            "panel": "#9AA5B1",
            "panel_fill": "#F7F9FC",
            "rule": "#8FA3BF",
        }


@lru_cache(maxsize=4096)
def text_width(
    text: str, size: float, font: str, weight: str = "normal", style: FontStyle = "normal"
):
    """Width in points of one line of text, as matplotlib sets it."""
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import TextToPath

    prop = FontProperties(family=font, size=size, weight=weight, style=style)
    w, _, _ = TextToPath().get_text_width_height_descent(text, prop, ismath=False)
    return float(w)


def block_size(
    lines: list[str], size: float, font: str, weight: str = "normal", style: FontStyle = "normal"
):
    """(width, height) of lines of text set one under another."""
    w = max((text_width(s, size, font, weight, style) for s in lines), default=0.0)
    return w, len(lines) * size * LINE_SPACING


def make_label(
    lines: list[str], style: Style, size: float | None = None, weight: str = "normal"
) -> Label:
    """A label box for `lines`, sized for the style's font (placed later)."""
    size = size or style.label_size
    w, h = block_size(lines, size, style.font, weight)
    return Label(lines, 0.0, 0.0, w, h, size)


def pretty(text: str) -> str:
    """Typographic operators for print: '>=' becomes '≥' and so on."""
    return text.replace(">=", "≥").replace("<=", "≤").replace("!=", "≠")


def wrap_trigger(text: str, width: int = 26) -> list[str]:
    """Break a long trigger text before its top-level 'or' / 'and' (outside parentheses)."""
    if len(text) <= width:
        return [text]
    depth, cuts = 0, []
    for i, ch in enumerate(text):
        depth += (ch == "(") - (ch == ")")
        if depth == 0 and (text.startswith(" or ", i) or text.startswith(" and ", i)):
            cuts.append(i)
    if not cuts:
        return [text]
    lines, start = [], 0
    for c in cuts:
        lines.append(text[start:c].strip())
        start = c
    lines.append(text[start:].strip())
    return lines


def edge_lines(label: str) -> list[str]:
    """The lines drawn on an edge: one per trigger, long ones wrapped, operators set for print."""
    return [pretty(part) for line in label.split("\n") for part in wrap_trigger(line)]


def fmt_gain(gain: float) -> str:
    return f"{gain:g}"


# --- shapes ----------------------------------------------------------------------------------
@dataclass
class Label:
    """A block of text centred at (x, y), with its size."""

    lines: list[str]
    x: float = 0.0
    y: float = 0.0
    w: float = 0.0
    h: float = 0.0
    size: float = 8.0
    align: str = "center"  # how the lines line up: left | center | right

    @property
    def rect(self) -> Rect:
        return (self.x - self.w / 2, self.y - self.h / 2, self.x + self.w / 2, self.y + self.h / 2)

    def anchor_x(self) -> float:
        """Where the lines are aligned: the left edge, the centre or the right edge."""
        return {"left": self.rect[0], "center": self.x, "right": self.rect[2]}[self.align]


@dataclass
class NodeShape:
    """A state: its outline (ellipse, circle or rounded box) centred at (x, y), and its text."""

    id: str
    title: str
    subtitle: str | None
    rows: list[tuple[str, str]]  # detail: (behaviour, gain)
    notes: list[str]  # detail: extra italic lines ("urges")
    shape: str
    w: float
    h: float
    initial: bool = False
    final: bool = False
    x: float = 0.0
    y: float = 0.0

    @property
    def rect(self) -> Rect:
        return (self.x - self.w / 2, self.y - self.h / 2, self.x + self.w / 2, self.y + self.h / 2)

    def boundary(self, dx: float, dy: float) -> Pt:
        """The point of the outline in direction (dx, dy) from the centre."""
        n = math.hypot(dx, dy) or 1.0
        ux, uy = dx / n, dy / n
        a, b = self.w / 2, self.h / 2
        if self.shape == "box":
            t = min(a / abs(ux) if ux else math.inf, b / abs(uy) if uy else math.inf)
        else:
            t = 1.0 / math.sqrt((ux / a) ** 2 + (uy / b) ** 2)
        return (self.x + ux * t, self.y + uy * t)

    def contains(self, p: Pt, pad: float = 0.0) -> bool:
        a, b = self.w / 2 + pad, self.h / 2 + pad
        dx, dy = p[0] - self.x, p[1] - self.y
        if self.shape == "box":
            return abs(dx) < a and abs(dy) < b
        return (dx / a) ** 2 + (dy / b) ** 2 < 1.0

    def hits(self, r: Rect, pad: float = 0.0) -> bool:
        """Whether the outline (grown by `pad`) overlaps the rectangle."""
        if self.shape == "box":
            return rects_overlap(self.rect, r, pad)
        a, b = self.w / 2 + pad, self.h / 2 + pad
        # the rectangle's point closest to the centre, in coordinates where the ellipse is a circle
        cx = min(max(self.x, r[0]), r[2])
        cy = min(max(self.y, r[1]), r[3])
        return ((cx - self.x) / a) ** 2 + ((cy - self.y) / b) ** 2 < 1.0


@dataclass
class EdgeShape:
    """A line of Bézier segments from `source` to `target` (arrowhead at the end)."""

    source: str
    target: str
    segs: list[Seg]
    label: Label | None = None
    kind: str = "transition"  # transition | watch | initial
    loop: bool = False
    to_label: str | None = None  # a watch link ends at this edge's label ("source->target")

    def points(self, per_seg: int = 24) -> list[Pt]:
        out: list[Pt] = []
        for seg in self.segs:
            out.extend(bezier(seg, i / per_seg) for i in range(per_seg + 1))
        return out


@dataclass
class Panel:
    """A frame around one role's FSA in a team view, with the role's name."""

    title: Label
    rect: Rect


@dataclass
class Drawing:
    """Everything a backend draws, in points."""

    nodes: dict[str, NodeShape]
    edges: list[EdgeShape]
    style: Style
    panels: list[Panel] = field(default_factory=list)
    title: Label | None = None
    margin: float = 4.0
    fills: dict[str, str] = field(default_factory=dict)  # node -> fill, over the style's
    frames: dict[str, str] = field(default_factory=dict)  # role -> its panel's frame colour
    #: Frames around the states of each sub-mission, titled with its file, and the states
    #: inside each (in the same order).
    clusters: list[Panel] = field(default_factory=list)
    members: list[list[str]] = field(default_factory=list)
    ranks: list[float] = field(default_factory=list)  # layered layout: each rank's coordinate

    def labels(self) -> list[tuple[str, Label]]:
        out = [
            (f"{e.source}->{e.target}", e.label)
            for e in self.edges
            if e.label is not None and any(e.label.lines)
        ]
        out += [(f"panel {p.title.lines[0]}", p.title) for p in self.panels]
        out += [(f"frame {c.title.lines[0]}", c.title) for c in self.clusters]
        if self.title is not None:
            out.append(("title", self.title))
        return out

    def bounds(self) -> Rect:
        xs: list[float] = []
        ys: list[float] = []
        for n in self.nodes.values():
            xs += [n.rect[0], n.rect[2]]
            ys += [n.rect[1], n.rect[3]]
        for e in self.edges:
            for p in e.points(8):
                xs.append(p[0])
                ys.append(p[1])
        for _, lab in self.labels():
            xs += [lab.rect[0], lab.rect[2]]
            ys += [lab.rect[1], lab.rect[3]]
        for box in [*self.panels, *self.clusters]:
            xs += [box.rect[0], box.rect[2]]
            ys += [box.rect[1], box.rect[3]]
        m = self.margin
        return (min(xs) - m, min(ys) - m, max(xs) + m, max(ys) + m)

    def translate(self, dx: float, dy: float) -> None:
        for n in self.nodes.values():
            n.x += dx
            n.y += dy
        for e in self.edges:
            e.segs = [tuple((p[0] + dx, p[1] + dy) for p in s) for s in e.segs]  # type: ignore[misc]
        for _, lab in self.labels():
            lab.x += dx
            lab.y += dy
        for p in [*self.panels, *self.clusters]:
            x0, y0, x1, y1 = p.rect
            p.rect = (x0 + dx, y0 + dy, x1 + dx, y1 + dy)

    def problems(self, pad: float = 1.0) -> list[str]:
        """Every overlap that would spoil the figure; empty when the drawing is clean."""
        out: list[str] = []
        labels = [(k, lab) for k, lab in self.labels() if not k.startswith("panel")]
        nodes = list(self.nodes.values())
        for i, a in enumerate(nodes):
            for b in nodes[i + 1 :]:
                if rects_overlap(a.rect, b.rect, pad) and (a.hits(b.rect) or b.hits(a.rect)):
                    out.append(f"states {a.id} and {b.id} overlap")
        for i, (ka, la) in enumerate(labels):
            for kb, lb in labels[i + 1 :]:
                if rects_overlap(la.rect, lb.rect, pad):
                    out.append(f"labels of {ka} and {kb} overlap")
            for n in nodes:
                if n.hits(la.rect, pad):
                    out.append(f"label of {ka} overlaps state {n.id}")
        for e in self.edges:
            pts = e.points()
            name = f"{e.source}->{e.target}"
            # a cross-role link, drawn over the panels, keeps clear of every label but its own
            near = max(pad, LABEL_MARGIN) if e.kind == "watch" else pad
            for k, lab in labels:
                if k == e.to_label:
                    continue
                r = lab.rect
                if any(
                    r[0] - near < x < r[2] + near and r[1] - near < y < r[3] + near for x, y in pts
                ):
                    out.append(f"line {name} crosses the label of {k}")
            for n in nodes:
                if n.id in (e.source, e.target):
                    continue
                if any(n.contains(p, pad) for p in pts):
                    out.append(f"line {name} crosses state {n.id}")
        out += self._misplaced_labels()
        for c, inside in zip(self.clusters, self.members, strict=True):
            title = c.title.lines[0]
            for n in nodes:
                if n.id not in inside and rects_overlap(n.rect, c.rect, -pad):
                    out.append(f"state {n.id} lies in the frame of {title}")
        return out

    def _misplaced_labels(self, margin: float = LABEL_MARGIN) -> list[str]:
        """Labels that are not clearly nearer their own line than any other, so a reader may
        pair them wrongly: another line is less than `margin` points farther from the label's
        box than its own (distances to the nearest point of each line, 0 when it touches)."""
        out = []
        lines = [e for e in self.edges if e.kind in ("transition", "enter")]
        points = {id(e): e.points() for e in lines}
        for e in lines:
            if e.label is None or not any(e.label.lines):
                continue
            o = nearer_line(e.label, e, lines, points, margin)
            if o is not None:
                out.append(
                    f"the label of {e.source}->{e.target} lies nearer the line "
                    f"{o.source}->{o.target} than its own"
                )
        return out


# --- helpers ---------------------------------------------------------------------------------
def nearer_line(
    lab: Label,
    own: EdgeShape,
    lines: list[EdgeShape],
    points: dict[int, list[Pt]] | None = None,
    margin: float = LABEL_MARGIN,
) -> EdgeShape | None:
    """The first of `lines` (other than `own` and lines between the same two states) that is
    not at least `margin` farther from the label's box than `own`; None if every one is."""
    points = points if points is not None else {}

    def pts(e: EdgeShape) -> list[Pt]:
        if id(e) not in points:
            points[id(e)] = e.points()
        return points[id(e)]

    mine = _rect_distance(lab.rect, pts(own))
    for o in lines:
        if o is own or (o.source, o.target) == (own.source, own.target):
            continue
        if _rect_distance(lab.rect, pts(o)) < mine + margin:
            return o
    return None


def _rect_distance(r: Rect, pts: list[Pt]) -> float:
    """The distance from the box `r` to the nearest of `pts` (0 for a point inside)."""
    best = math.inf
    for x, y in pts:
        dx = max(r[0] - x, 0.0, x - r[2])
        dy = max(r[1] - y, 0.0, y - r[3])
        best = min(best, math.hypot(dx, dy))
    return best


def rects_overlap(a: Rect, b: Rect, pad: float = 0.0) -> bool:
    return a[0] < b[2] + pad and b[0] < a[2] + pad and a[1] < b[3] + pad and b[1] < a[3] + pad


def bezier(seg: Seg, t: float) -> Pt:
    (x0, y0), (x1, y1), (x2, y2), (x3, y3) = seg
    u = 1 - t
    a, b, c, d = u**3, 3 * u * u * t, 3 * u * t * t, t**3
    return (a * x0 + b * x1 + c * x2 + d * x3, a * y0 + b * y1 + c * y2 + d * y3)


def line_seg(p: Pt, q: Pt) -> Seg:
    """A straight line as a cubic segment."""
    return (p, lerp(p, q, 1 / 3), lerp(p, q, 2 / 3), q)


def lerp(p: Pt, q: Pt, t: float) -> Pt:
    return (p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t)


def add(p: Pt, q: Pt, s: float = 1.0) -> Pt:
    return (p[0] + s * q[0], p[1] + s * q[1])


def unit(angle_deg: float) -> Pt:
    a = math.radians(angle_deg)
    return (math.cos(a), math.sin(a))


def reverse(segs: list[Seg]) -> list[Seg]:
    return [(s[3], s[2], s[1], s[0]) for s in reversed(segs)]
