"""Lay out, render and write diagrams of mission and team graphs."""

from __future__ import annotations

from pathlib import Path

import networkx as nx

from pushpull.diagram.geometry import Drawing, Label, Panel, rects_overlap
from pushpull.diagram.layout import LAYOUT_FUNCS, make_label, team
from pushpull.diagram.options import Options, format_of


def draw(g: nx.DiGraph, options: Options | None = None) -> Drawing:
    """Lay out a mission or team graph: the geometry every drawn format shares."""
    options = options or Options()
    style = options.style()
    direction = options.direction_for(g)
    if g.graph["kind"] == "team":
        d = team(g, style, options.layout, direction)
    else:
        d = LAYOUT_FUNCS[options.layout](g, style, direction)
    add_frames(d, g)
    if options.title:
        add_title(d, options.title)
    if options.colors and not options.grayscale:
        d.fills, d.frames = robot_colors(g, options.look)
    return d


def robot_colors(g: nx.DiGraph, look=None) -> tuple[dict[str, str], dict[str, str]]:
    """Each node's fill and each role's colour under the one colour rule of pushpull.style."""
    from pushpull.style import default_style

    look = look or default_style()
    if g.graph["kind"] == "team":
        roles = {
            r: [g.nodes[n]["state"] for n in g if g.nodes[n]["role"] == r] for r in g.graph["roles"]
        }
        palette = look.palette(roles)
        fills = {n: palette[g.nodes[n]["role"]][g.nodes[n]["state"]] for n in g}
    else:
        role = g.graph["role"]
        palette = look.palette({role: [g.nodes[n]["state"] for n in g]})
        fills = {n: palette[role][g.nodes[n]["state"]] for n in g}
        roles = {role: []}
    return fills, look.role_colors(list(roles))


FRAME_PAD = 5.0  # between a sub-mission's frame and its states (pt)


def add_frames(d: Drawing, g: nx.DiGraph) -> None:
    """A dashed frame around the states of each sub-mission, titled with its file."""
    from pushpull.diagram.formats import role_groups, sub_missions

    found = []
    for _, nodes in role_groups(g):
        found += sub_missions(g, nodes)
    # Inner frames first, so that the frame around them holds them and their titles.
    found.sort(key=lambda c: -g.nodes[c[0]]["path"].count("/"))
    for _, title, inside in found:
        members = [n for n in inside if n in d.nodes]
        if not members:
            continue
        rects = [d.nodes[n].rect for n in members]
        rects += [
            e.label.rect
            for e in d.edges
            if e.label is not None and e.source in members and e.target in members
        ]
        for c, inner in zip(d.clusters, d.members, strict=True):  # a frame inside this one
            if set(inner) <= set(members):
                rects += [c.rect, c.title.rect]
        x0 = min(r[0] for r in rects) - FRAME_PAD
        y0 = min(r[1] for r in rects) - FRAME_PAD
        x1 = max(r[2] for r in rects) + FRAME_PAD
        y1 = max(r[3] for r in rects) + FRAME_PAD
        lab: Label = make_label([title], d.style, d.style.label_size, "normal")
        # Above the frame's left or right end, below it, or beside its top: the first free place.
        spots = [
            (x0 + lab.w / 2 + 2.0, y1 + lab.h / 2 + 0.5),
            (x1 - lab.w / 2 - 2.0, y1 + lab.h / 2 + 0.5),
            (x0 + lab.w / 2 + 2.0, y0 - lab.h / 2 - 0.5),
            (x1 - lab.w / 2 - 2.0, y0 - lab.h / 2 - 0.5),
            (x0 - lab.w / 2 - 2.0, y1 - lab.h / 2),
            (x1 + lab.w / 2 + 2.0, y1 - lab.h / 2),
        ]
        panel = next((p.rect for p in d.panels if _within((x0, y0, x1, y1), p.rect)), None)
        for lab.x, lab.y in spots:
            if not _crowded(lab, d) and (panel is None or _within(lab.rect, panel)):
                break
        else:
            lab.x, lab.y = spots[0]
        d.clusters.append(Panel(lab, (x0, y0, x1, y1)))
        d.members.append(members)


def _within(inner: tuple, outer: tuple) -> bool:
    return (
        outer[0] <= inner[0]
        and outer[1] <= inner[1]
        and inner[2] <= outer[2]
        and inner[3] <= outer[3]
    )


def _crowded(lab: Label, d: Drawing, pad: float = 1.0) -> bool:
    """Whether a label would touch a state, another label or a line."""
    r = lab.rect
    if any(n.hits(r, pad) for n in d.nodes.values()):
        return True
    if any(rects_overlap(r, o.rect, pad) for _, o in d.labels() if o is not lab):
        return True
    return any(
        r[0] - pad < x < r[2] + pad and r[1] - pad < y < r[3] + pad
        for e in d.edges
        for x, y in e.points(8)
    )


def add_title(d: Drawing, text: str) -> None:
    """A bold title centred above the drawing."""
    x0, _, x1, y1 = d.bounds()
    lab: Label = make_label(text.split("\n"), d.style, d.style.size + 1.0, "bold")
    lab.x = (x0 + x1) / 2
    lab.y = y1 + 2.0 + lab.h / 2
    d.title = lab


def diagram_bytes(
    g: nx.DiGraph, fmt: str, options: Options | None = None, stem: str = "fsa"
) -> tuple[bytes, Drawing | None]:
    """The file's bytes in format `fmt`, and the drawing (None for DOT and Mermaid)."""
    options = options or Options()
    from pushpull.diagram import formats

    style = options.style()
    direction = options.direction_for(g)
    if fmt == "dot":
        text = formats.to_dot(g, style, options.layout, direction, options.title, stem)
        return text.encode(), None
    if fmt == "mmd":
        return formats.to_mermaid(g, style, direction, options.title).encode(), None
    d = draw(g, options)
    if fmt == "tex":
        return formats.to_tikz(d, g, stem).encode(), d
    from pushpull.diagram.draw import render

    return render(d, fmt, options.dpi), d


def write_diagram(
    g: nx.DiGraph, path: str | Path, options: Options | None = None
) -> Drawing | None:
    """Write the diagram to `path` (format from its suffix), whole or not at all."""
    from pushpull.output import write_atomic

    path = Path(path)
    data, d = diagram_bytes(g, format_of(path), options, path.stem)
    write_atomic(path, data)
    return d
