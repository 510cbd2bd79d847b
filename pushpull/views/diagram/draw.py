"""Draw a `Drawing` with matplotlib: SVG and PDF (vector) or PNG, at its natural size.

One data unit is one point, and the figure is exactly as large as the drawing, so fonts come out
at the sizes of the `Style`. Text stays text in SVG (searchable, editable) and PDF fonts are
embedded as TrueType (Type 42), which publishers ask for instead of Type 3.
"""

from __future__ import annotations

import io
import math
from typing import TYPE_CHECKING, Any

from pushpull.views.diagram.geometry import (
    DOUBLE_GAP,
    LINE_SPACING,
    Drawing,
    EdgeShape,
    Label,
    Pt,
    Seg,
    bezier,
)
from pushpull.views.diagram.nodes import node_text, rule_offset

if TYPE_CHECKING:
    from matplotlib.typing import RcKeyType

HEAD_LENGTH = 5.5  # arrowheads (pt)
HEAD_WIDTH = 2.3  # half width (pt)

RC: dict[RcKeyType, Any] = {
    "svg.fonttype": "none",
    "svg.hashsalt": "pushpull-diagram",
    "pdf.fonttype": 42,
    "ps.fonttype": 42,
    "path.simplify": False,
    # names are text, never markup: not LaTeX (whatever a user's matplotlibrc says) and not
    # mathtext (each text is drawn with parse_math=False)
    "text.usetex": False,
}
METADATA = {
    "svg": {"Date": None, "Creator": "pushpull"},
    "pdf": {"CreationDate": None, "ModDate": None, "Creator": "pushpull"},
    "png": {"Software": "pushpull"},
}


def render(d: Drawing, fmt: str, dpi: int = 300) -> bytes:
    """The drawing as an SVG, PDF or PNG file's bytes."""
    import matplotlib as mpl
    from matplotlib.figure import Figure

    x0, y0, x1, y1 = d.bounds()
    # a generic family last: SVG viewers without the font fall back to a similar one
    with mpl.rc_context({**RC, "font.family": [d.style.font, _generic(d.style.font)]}):
        fig = Figure(figsize=((x1 - x0) / 72, (y1 - y0) / 72))
        ax = fig.add_axes((0, 0, 1, 1))
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_axis_off()
        _draw(ax, d)
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=dpi, metadata=METADATA[fmt])
    return buf.getvalue()


def _generic(font: str) -> str:
    low = font.lower()
    serif = ("serif" in low and "sans" not in low) or low.startswith(("stix", "cmr", "times"))
    return "serif" if serif else "sans-serif"


def _draw(ax, d: Drawing) -> None:
    from matplotlib.patches import Ellipse, FancyBboxPatch, PathPatch, Polygon

    st = d.style
    col = st.colors
    lw = st.line_width
    for p in d.panels:
        x0, y0, x1, y1 = p.rect
        frame = d.frames.get(p.title.lines[0])
        ax.add_patch(
            FancyBboxPatch(
                (x0, y0),
                x1 - x0,
                y1 - y0,
                boxstyle="round,pad=0,rounding_size=5",
                fc=col["panel_fill"],
                ec=frame or col["panel"],
                lw=1.2 if frame else 0.6,
                zorder=0,
            )
        )
        _text(ax, p.title, col["text"], weight="bold")
    for c in d.clusters:
        x0, y0, x1, y1 = c.rect
        box = FancyBboxPatch(
            (x0, y0),
            x1 - x0,
            y1 - y0,
            boxstyle="round,pad=0,rounding_size=5",
            fc="none",
            ec=col["panel"],
            lw=0.6,
            zorder=1,
        )
        box.set_linestyle((0, (3.0, 2.0)))
        ax.add_patch(box)
        _text(ax, c.title, col["text"])
    for e in d.edges:
        color = col["watch"] if e.kind == "watch" else col["edge"]
        segs, head = _with_head(e)
        patch = PathPatch(_path(segs), fc="none", ec=color, lw=lw, capstyle="butt", zorder=2)
        if e.kind == "watch":
            patch.set_linestyle((0, (3.0, 2.0)))
        # ids, so that a page can find an edge or a state in the SVG (the replay lights them)
        patch.set_gid(f"{e.kind}:{e.source}:{e.target}")
        ax.add_patch(patch)
        tip = ax.add_patch(Polygon(head, closed=True, fc=color, ec="none", zorder=2))
        tip.set_gid(f"{e.kind}:{e.source}:{e.target}:head")
        if e.label is not None:
            _text(ax, e.label, col["label"])
    for key, n in d.nodes.items():
        fill = d.fills.get(key, col["fill"])
        # a final state gets a second outline inside the first, the gap filled like the state
        for k, inset in enumerate([0.0, DOUBLE_GAP] if n.final else [0.0]):
            w, h = n.w - 2 * inset, n.h - 2 * inset
            outline: FancyBboxPatch | Ellipse
            if n.shape == "box":
                outline = FancyBboxPatch(
                    (n.x - w / 2, n.y - h / 2),
                    w,
                    h,
                    boxstyle=f"round,pad=0,rounding_size={max(1.0, 4.0 - inset)}",
                    fc=fill,
                    ec=col["stroke"],
                    lw=lw,
                    zorder=3,
                )
            else:
                outline = Ellipse((n.x, n.y), w, h, fc=fill, ec=col["stroke"], lw=lw, zorder=3)
            outline.set_gid(f"state:{key}" + (":inner" if k else ""))
            ax.add_patch(outline)
        rule = rule_offset(n, st)
        if rule is not None:
            half = n.w / 2 - (DOUBLE_GAP if n.final else 0.0)
            ax.plot(
                [n.x - half, n.x + half],
                [n.y + rule, n.y + rule],
                color=col["rule"],
                lw=0.5,
                zorder=4,
                solid_capstyle="butt",
            )
        ink = _ink_on(fill, col["text"])
        for it in node_text(n, st):
            ax.text(
                n.x + it.dx,
                n.y + it.dy,
                it.text,
                ha=it.ha,
                va="center",
                fontsize=it.size,
                fontweight=it.weight,
                fontstyle=it.style,
                color=ink,
                zorder=5,
                parse_math=False,
            )
            ax.texts[-1].set_gid(f"state:{key}:text")
    if d.title is not None:
        _text(ax, d.title, col["text"], weight="bold")


def _ink_on(fill: str, dark: str) -> str:
    """Text colour for a state's fill: the style's dark text, or white on a dark fill."""
    from matplotlib.colors import to_rgb

    r, g, b = to_rgb(fill)
    return "#FFFFFF" if 0.2126 * r + 0.7152 * g + 0.0722 * b < 0.4 else dark


def _text(ax, lab: Label, color: str, weight: str = "normal") -> None:
    """A label's lines, each centred, one under another inside the label's box."""
    top = lab.y + lab.h / 2
    step = lab.size * LINE_SPACING
    for i, line in enumerate(lab.lines):
        ax.text(
            lab.anchor_x(),
            top - (i + 0.5) * step,
            line,
            ha=lab.align,
            va="center",
            fontsize=lab.size,
            fontweight=weight,
            color=color,
            zorder=5,
            parse_math=False,
        )


def _path(segs: list[Seg]):
    from matplotlib.path import Path

    verts = [segs[0][0]]
    codes = [Path.MOVETO]
    for s in segs:
        verts += [s[1], s[2], s[3]]
        codes += [Path.CURVE4] * 3
    return Path(verts, codes)


def _with_head(e: EdgeShape) -> tuple[list[Seg], list[Pt]]:
    """The edge cut short where its arrowhead begins, and the arrowhead's outline."""
    last = e.segs[-1]
    tip = last[3]
    # direction at the tip from a point just before it on the curve
    t = 1.0
    while t > 0 and math.dist(bezier(last, t), tip) < HEAD_LENGTH:
        t -= 0.01
    t = max(t, 0.0)
    back = bezier(last, t)
    dx, dy = tip[0] - back[0], tip[1] - back[1]
    n = math.hypot(dx, dy) or 1.0
    ux, uy = dx / n, dy / n
    base = (tip[0] - ux * HEAD_LENGTH, tip[1] - uy * HEAD_LENGTH)
    notch = (tip[0] - ux * HEAD_LENGTH * 0.75, tip[1] - uy * HEAD_LENGTH * 0.75)
    head = [
        tip,
        (base[0] - uy * HEAD_WIDTH, base[1] + ux * HEAD_WIDTH),
        notch,
        (base[0] + uy * HEAD_WIDTH, base[1] - ux * HEAD_WIDTH),
    ]
    cut = t + (1.0 - t) * 0.3  # stop the line inside the head, short of the tip
    return [*e.segs[:-1], _split(last, cut)], head


def _split(seg: Seg, t: float) -> Seg:
    """The part of a cubic segment from 0 to t (de Casteljau)."""
    p0, p1, p2, p3 = seg

    def mix(a: Pt, b: Pt) -> Pt:
        return (a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t)

    a, b, c = mix(p0, p1), mix(p1, p2), mix(p2, p3)
    ab, bc = mix(a, b), mix(b, c)
    return (p0, a, ab, mix(ab, bc))
