"""State outlines sized to their text, and where that text goes inside them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import networkx as nx

from pushpull.views.diagram.geometry import (
    DOUBLE_GAP,
    LINE_SPACING,
    FontStyle,
    NodeShape,
    Style,
    fmt_gain,
    text_width,
)

PAD = 5.0  # inner padding of a detail box (pt)
ROW_GAP = 10.0  # between a behaviour's name and its gain (pt)
RULE_GAP = 3.0  # space around the rule under a detail box's heading (pt)


@dataclass
class TextItem:
    """One line of text inside a state, positioned relative to the state's centre."""

    text: str
    dx: float
    dy: float
    ha: str  # left | center | right
    size: float
    weight: str = "normal"
    style: str = "normal"


def node_subtitle(data: dict) -> str | None:
    """The line under a state's name: its assemblage, or the file of the sub-mission it runs."""
    if data.get("runs"):
        return data["runs"]  # the sub-mission's file, drawn in a frame of its own
    return data["assemblage"] if data["assemblage"] != data["state"] else None


def node_content(data: dict, style: Style) -> tuple[list[tuple[str, str]], list[str]]:
    """The detail rows (behaviour, gain) and notes of a state, empty without --detail."""
    if not style.detail:
        return [], []
    rows = [(label, fmt_gain(gain)) for label, gain in data["behaviors"]]
    notes = [] if rows or data.get("runs") else ["no behaviours"]
    if data["urges"]:
        notes.append("urges others")
    return rows, notes


def node_shapes(g: nx.DiGraph, style: Style) -> dict[str, NodeShape]:
    """One outline per state of `g`, large enough for its text, at the origin."""
    out = {}
    for n, data in g.nodes(data=True):
        rows, notes = node_content(data, style)
        shape = NodeShape(
            id=n,
            title=data["state"],
            subtitle=node_subtitle(data),
            rows=rows,
            notes=notes,
            shape="box" if style.detail else style.shape,
            w=0.0,
            h=0.0,
            initial=bool(data["initial"]),
            final=bool(data["final"]),
        )
        w = max(
            text_width(text, size, style.font, weight, fstyle) + (ROW_GAP + _gain_w(gain, style))
            if kind == "row"
            else text_width(text, size, style.font, weight, fstyle)
            for text, gain, size, weight, fstyle, kind in _lines(shape, style)
        )
        if shape.rows:
            name_w = max(text_width(r[0], style.label_size, style.font) for r in shape.rows)
            gain_w = max(_gain_w(r[1], style) for r in shape.rows)
            w = max(w, name_w + ROW_GAP + gain_w)
        h = _text_height(shape, style)
        extra = DOUBLE_GAP if shape.final else 0.0
        if shape.shape == "box":
            shape.w = w + 2 * PAD + 2 * extra
            shape.h = h + 2 * PAD + 2 * extra
        else:
            p, q = w / 2 + 4.0, h / 2
            if shape.shape == "circle":
                a = b = max(math.hypot(p, q) + 1.0, 14.0)
            else:
                b = max(q + 7.0, 13.0)
                a = max(p / math.sqrt(1.0 - (q / b) ** 2), b)
            shape.w = 2 * (a + extra)
            shape.h = 2 * (b + extra)
        out[n] = shape
    return out


def _gain_w(gain: str, style: Style) -> float:
    return text_width(gain, style.label_size, style.font)


Line = tuple[str, str, float, str, FontStyle, str]  # text, gain, size, weight, style, kind


def _lines(shape: NodeShape, style: Style) -> list[Line]:
    """(text, gain, size, weight, style, kind) top to bottom; kind is title|sub|row|note."""
    s = style.label_size
    bold = "bold" if shape.shape == "box" else "normal"
    lines: list[Line] = [(shape.title, "", style.size, bold, "normal", "title")]
    if shape.subtitle:
        lines.append((shape.subtitle, "", s, "normal", "italic", "sub"))
    lines += [(name, gain, s, "normal", "normal", "row") for name, gain in shape.rows]
    lines += [(note, "", s, "normal", "italic", "note") for note in shape.notes]
    return lines


def _has_rule(shape: NodeShape) -> bool:
    return shape.shape == "box" and bool(shape.rows or shape.notes)


def _text_height(shape: NodeShape, style: Style) -> float:
    h = sum(ln[2] * LINE_SPACING for ln in _lines(shape, style))
    return h + (2 * RULE_GAP if _has_rule(shape) else 0.0)


def rule_offset(shape: NodeShape, style: Style) -> float | None:
    """Vertical offset (from the centre) of the rule under a detail box's heading, if any."""
    if not _has_rule(shape):
        return None
    head = sum(ln[2] * LINE_SPACING for ln in _lines(shape, style) if ln[5] in ("title", "sub"))
    return _text_height(shape, style) / 2 - head - RULE_GAP


def node_text(shape: NodeShape, style: Style) -> list[TextItem]:
    """The lines of text of a state, each placed relative to the state's centre."""
    y = _text_height(shape, style) / 2
    half = shape.w / 2 - PAD - (DOUBLE_GAP if shape.final else 0.0)
    items = []
    in_head = True
    for text, gain, size, weight, fstyle, kind in _lines(shape, style):
        if in_head and kind in ("row", "note"):
            y -= 2 * RULE_GAP
            in_head = False
        mid = y - size * LINE_SPACING / 2
        if kind == "row":
            items.append(TextItem(text, -half, mid, "left", size))
            items.append(TextItem(gain, half, mid, "right", size))
        else:
            items.append(TextItem(text, 0.0, mid, "center", size, weight, fstyle))
        y -= size * LINE_SPACING
    return items
