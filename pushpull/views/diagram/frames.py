"""Frames around the states of each sub-mission, titled with its file."""

from __future__ import annotations

import networkx as nx

from pushpull.views.diagram.geometry import Drawing, Label, Panel, make_label, rects_overlap
from pushpull.views.diagram.graph import role_groups, sub_missions

FRAME_PAD = 5.0  # between a sub-mission's frame and its states (pt)
TITLE_CLEAR = 6.0  # between a frame's title and any other label (pt)


def add_frames(d: Drawing, g: nx.DiGraph, nodes: list[str] | None = None) -> None:
    """A dashed frame around the states of each sub-mission (among `nodes`, all by default),
    titled with its file."""
    found = []
    for _, group in role_groups(g) if nodes is None else [(None, nodes)]:
        found += sub_missions(g, group)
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
    """Whether a label would touch a state or a line, or stand so near another label that
    the two read as one."""
    r = lab.rect
    if any(n.hits(r, pad) for n in d.nodes.values()):
        return True
    if any(rects_overlap(r, o.rect, TITLE_CLEAR) for _, o in d.labels() if o is not lab):
        return True
    return any(
        r[0] - pad < x < r[2] + pad and r[1] - pad < y < r[3] + pad
        for e in d.edges
        for x, y in e.points(8)
    )
