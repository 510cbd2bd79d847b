"""Lay out, render and write diagrams of mission and team graphs."""

from __future__ import annotations

from pathlib import Path

import networkx as nx

from pushpull.views.diagram.frames import add_frames
from pushpull.views.diagram.geometry import Drawing, Label, make_label
from pushpull.views.diagram.layout import LAYOUT_FUNCS, team
from pushpull.views.diagram.options import Options, format_of


def draw(g: nx.DiGraph, options: Options | None = None) -> Drawing:
    """Lay out a mission or team graph: the geometry every drawn format shares."""
    options = options or Options()
    style = options.style()
    direction = options.direction_for(g)
    if g.graph["kind"] == "team":
        d = team(g, style, options.layout, direction)
    else:
        d = LAYOUT_FUNCS[options.layout](g, style, direction)
    if g.graph["kind"] != "team":  # the team view frames each role's part in its panel
        add_frames(d, g)
    if options.title:
        add_title(d, options.title)
    if options.colors and not options.grayscale:
        d.fills, d.frames = robot_colors(g, options.look)
    return d


def robot_colors(g: nx.DiGraph, look=None) -> tuple[dict[str, str], dict[str, str]]:
    """Each node's fill and each role's colour under the one colour rule of pushpull.views.style."""
    from pushpull.views.style import default_style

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
    from pushpull.views.diagram import formats

    check_text(g, options.title)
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
    from pushpull.views.diagram.draw import render

    return render(d, fmt, options.dpi), d


def check_text(g: nx.DiGraph, title: str | None = None) -> None:
    """Refuse text no diagram can hold: a lone surrogate (no file or font can), a control
    character (no XML file may), a bidirectional control (`escaping.text_problem`). The loaders
    refuse these in files, with their line; this guards graphs made otherwise, and the title
    given on the command line. Any other text is drawn as it is and escaped where written."""
    from pushpull.errors import Problem, SpecError, UsageError
    from pushpull.escaping import printable, text_problem

    if title is not None and (why := text_problem(title)):
        raise UsageError(f"the title '{printable(title)}' {why}")
    for text in _texts([g.graph, *g.nodes, *g.nodes.values(), *g.edges.values()]):
        if why := text_problem(text):
            where = str(g.graph.get("file") or g.graph.get("name") or "")
            raise SpecError([Problem(printable(where), 0, 0, f"'{printable(text)}' {why}")])


def _texts(value: object):
    """Every string in nested containers (keys included)."""
    if isinstance(value, str):
        yield value
    elif isinstance(value, dict):
        for k, v in value.items():
            yield from _texts(k)
            yield from _texts(v)
    elif isinstance(value, (list, tuple, set, frozenset)):
        for v in value:
            yield from _texts(v)


def write_diagram(
    g: nx.DiGraph, path: str | Path, options: Options | None = None
) -> Drawing | None:
    """Write the diagram to `path` (format from its suffix), whole or not at all."""
    from pushpull.outputs.files import write_atomic

    path = Path(path)
    data, d = diagram_bytes(g, format_of(path), options, path.stem)
    write_atomic(path, data)
    return d
