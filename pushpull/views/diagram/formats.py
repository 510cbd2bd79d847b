"""The text formats, from jinja2 templates: Graphviz DOT, TikZ (automata library), Mermaid.

DOT and Mermaid describe the graph and leave the layout to Graphviz or Mermaid. TikZ draws the
same `Drawing` (coordinates in points) as the SVG/PDF/PNG output, so the LaTeX figure matches
the others and keeps their guarantee that nothing overlaps; its text is set in the document's
own font at the same sizes.

Every name of a mission or scenario file (states, roles, missions, assemblages, behaviours,
trigger labels and values, sub-mission files) is data in these files, never syntax: it reaches
a template only written by the format's function of `pushpull.escaping` (`dot_string`,
`mermaid_text`, `tikz_text`; `printable` in comments), and identifiers are made by pushpull.
The templates cannot forget this: they print only `Escaped` text (what those functions and
pushpull's own syntax return) and numbers, and any other string is an error (`_finalize`).
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Iterable
from typing import Any

import networkx as nx
from jinja2 import Environment, PackageLoader, StrictUndefined

from pushpull import escaping
from pushpull.views.diagram.geometry import (
    ARROW,
    DOUBLE_GAP,
    LINE_SPACING,
    Drawing,
    Label,
    Style,
    edge_lines,
    pretty,
)
from pushpull.views.diagram.graph import role_groups, sub_missions
from pushpull.views.diagram.nodes import node_content, node_subtitle, node_text, rule_offset
from pushpull.views.diagram.options import DIRECTIONS, SHAPES

_ENV: Environment | None = None


class Escaped(str):
    """Text already written in a diagram format's syntax: the output of that format's escaping
    function, or syntax pushpull writes itself. The only kind of string a template prints."""

    __slots__ = ()


def _finalize(value: object) -> object:
    """What a template's `{{ ... }}` prints: `Escaped` text, a number or indentation; anything
    else is a bug (a name that skipped its escaping function) and stops the rendering."""
    if isinstance(value, Escaped):
        return value
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return value
    if isinstance(value, str) and value.strip(" ") == "":  # indentation
        return value
    raise TypeError(
        f"a diagram template printed {type(value).__name__} text that no escaping function "
        "wrote: pass it through pushpull.escaping"
    )


def env() -> Environment:
    """The jinja2 environment of the diagram templates (pushpull/templates/diagram)."""
    global _ENV
    if _ENV is None:
        _ENV = Environment(
            loader=PackageLoader("pushpull", "templates/diagram"),
            undefined=StrictUndefined,
            autoescape=False,
            trim_blocks=True,
            lstrip_blocks=True,
            keep_trailing_newline=True,
            finalize=_finalize,
        )
        _ENV.filters["q"] = dot_quote
        _ENV.filters["ql"] = dot_quote_label
    return _ENV


_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _ident(text: str) -> Escaped:
    """An identifier pushpull made (a TikZ node, a Mermaid state or block, a colour's name)."""
    if not _IDENT.fullmatch(text):
        raise ValueError(f"not an identifier pushpull makes: {escaping.printable(text)!r}")
    return Escaped(text)


def _code(text: str) -> Escaped:
    """Syntax pushpull writes itself from numbers and constants (a path, a font, a style);
    never text from a file."""
    return Escaped(text)


def _choice(value: str | None, allowed: Iterable[str]) -> Escaped:
    """An option's value, one of `allowed` (it is written unquoted)."""
    allowed = tuple(allowed)
    if value not in allowed:
        shown = escaping.printable(str(value))
        raise ValueError(f"'{shown}' is not one of {', '.join(allowed)}")
    return Escaped(value)


def _hex(color: str) -> Escaped:
    """A colour as TikZ's HTML model reads it: six hex digits."""
    digits = str(color).lstrip("#")
    if not re.fullmatch(r"[0-9A-Fa-f]{6}", digits):
        raise ValueError(f"not a colour #RRGGBB: '{escaping.printable(str(color))}'")
    return Escaped(digits)


def _comment(text: str) -> Escaped:
    """Text for the rest of a comment line (DOT `//`, TeX `%`): one line, nothing that would
    end the line or act on a terminal (`escaping.printable`)."""
    return Escaped(escaping.printable(text))


def header(g: nx.DiGraph, name: Callable[[str], str] = str) -> str:
    """The first line's words, each name from the files written by `name`."""
    if g.graph["kind"] == "team":
        return f"FSAs of the team of scenario '{name(g.graph['name'])}', drawn by pushpull"
    return (
        f"FSA of the {name(g.graph['role'])} mission ({name(g.graph['file'])}), drawn by pushpull"
    )


def _initial(g: nx.DiGraph, role: str | None) -> str:
    return g.graph["initial"] if role is None else g.graph["initial"][role]


def _transitions(g: nx.DiGraph, nodes: list[str]):
    keep = set(nodes)
    for u, v, data in g.edges(data=True):
        if u in keep and v in keep and data.get("kind", "transition") in ("transition", "enter"):
            yield u, v, data


def _watch_text(g: nx.DiGraph, u: str, v: str, data: dict) -> list[str]:
    """Sentences for a watch edge: which transition waits on which state of another role."""
    out = []
    src = g.nodes[u]
    for a, b in data["transitions"]:
        out.append(
            f"{g.nodes[a]['state']} → {g.nodes[b]['state']} watches {src['role']} in {src['state']}"
        )
    return out


# --- DOT -------------------------------------------------------------------------------------
def dot_quote(text: str) -> Escaped:
    """A DOT double-quoted string (an ID or a label; newlines become centred line breaks)."""
    return Escaped(escaping.dot_string(text))


def dot_quote_label(text: str) -> Escaped:
    """A DOT double-quoted label or tooltip (entities written as text)."""
    return Escaped(escaping.dot_label(text))


def node_lines(data: dict, style: Style) -> list[str]:
    """A state's text as plain lines: name, assemblage (if it differs), detail rows."""
    lines = [data["state"]]
    subtitle = node_subtitle(data)
    if subtitle is not None:
        lines.append(subtitle)
    rows, notes = node_content(data, style)
    lines += [f"{name} × {gain}" for name, gain in rows]
    lines += notes
    return lines


def _start_id(g: nx.DiGraph, role: str | None) -> str:
    """The invisible node the initial arrow starts from: a name no state has."""
    start = "__start" if role is None else f"__start.{role}"
    while start in g:
        start = "_" + start
    return start


def to_dot(g: nx.DiGraph, style: Style, layout: str, direction: str, title: str | None, stem="fsa"):
    """Graphviz DOT text of a mission or team graph.

    Every ID and label is a quoted string (`dot_quote`, the template's `q` filter): node IDs
    are the graph's node names, quoted, so that a name can hold any text."""
    col = style.colors
    clusters = []
    for role, nodes in role_groups(g):
        clusters.append(
            {
                "role": role or "",
                "frame": role is not None,
                "start": _start_id(g, role),
                "initial": _initial(g, role),
                "nodes": [
                    {
                        "id": n,
                        "label": "\n".join(node_lines(g.nodes[n], style)),
                        "final": g.nodes[n]["final"],
                    }
                    for n in nodes
                ],
                "edges": [
                    {"u": u, "v": v, "label": "\n".join(edge_lines(d["label"]))}
                    for u, v, d in _transitions(g, nodes)
                ],
                "subs": [
                    {"id": f"cluster_{c}", "label": title, "nodes": inside}
                    for c, title, inside in sub_missions(g, nodes)
                ],
            }
        )
    watches = [
        # from the watching transition's state to the state it watches, as drawn
        {"u": v, "v": u, "tooltip": "; ".join(_watch_text(g, u, v, d))}
        for u, v, d in g.edges(data=True)
        if d.get("kind") == "watch"
    ]
    return (
        env()
        .get_template("fsa.dot.j2")
        .render(
            header=_comment(header(g)),
            # the command to render it, to copy into a shell: file names quoted for one
            dot_file=_comment(escaping.shell_word(f"{stem}.dot")),
            pdf_file=_comment(escaping.shell_word(f"{stem}.pdf")),
            name=g.graph.get("role") or g.graph.get("name"),
            rankdir=_choice(direction, DIRECTIONS),
            layout=_code("circo") if layout == "circular" else None,
            title=title,
            font=style.font,
            size=_num(style.size),
            title_size=_num(style.size + 1),
            label_size=_num(style.label_size),
            shape=_choice("box" if style.detail else style.shape, ("box", *SHAPES)),
            node_style="rounded,filled" if style.detail else "filled",
            clusters=clusters,
            watches=watches,
            **col,
        )
    )


# --- Mermaid ---------------------------------------------------------------------------------
#: Label text for Mermaid (its numeric entities, `#34;`, are shown as the characters).
mermaid_text = escaping.mermaid_text

_MERMAID_PLAIN = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
# Words Mermaid's state diagram reads as keywords, in any case ("default" even as a prefix).
_MERMAID_RESERVED = {
    "accdescr", "acctitle", "as", "bt", "call", "callback", "choice", "class", "classdef",
    "click", "concurrent", "default", "direction", "end", "fork", "hide", "href", "join",
    "left", "link", "lr", "note", "of", "right", "rl", "scale", "state", "statediagram",
    "style", "tb", "title",
}  # fmt: skip
_GENERATED = re.compile(r"(s|role)[0-9]+")


def _plain_id(key: str) -> str | None:
    """The Mermaid ID of a node or role named `key` when every part of the name is a plain
    identifier (the part separators "." and "/" written "_"), else None: a generated ID."""
    base = key.replace(".", "_").replace("/", "_")
    low = base.lower()
    if (
        not _MERMAID_PLAIN.fullmatch(base)
        or low in _MERMAID_RESERVED
        or low.startswith("default")
        or _GENERATED.fullmatch(base)
    ):
        return None
    return base


def mermaid_ids(g: nx.DiGraph) -> tuple[dict[str, str], dict[str, str]]:
    """The Mermaid IDs of the graph's nodes and of its roles' blocks: the name itself where it
    is a plain identifier (so that the file reads well), `s0`, `s1`, ... (`role0`, ...) where it
    is not. No name that is not a plain identifier becomes one, and no two IDs are equal."""
    used: set[str] = set()

    def unique(base: str) -> str:
        while base in used:
            base += "_"
        used.add(base)
        return base

    roles = {}
    for i, role in enumerate(g.graph.get("roles", [])):
        plain = _plain_id(role)
        roles[role] = unique(f"role_{plain}" if plain else escaping.mermaid_id(i, "role"))
    nodes = {}
    for i, n in enumerate(g.nodes):
        plain = _plain_id(n)
        nodes[n] = unique(plain if plain else escaping.mermaid_id(i))
    return nodes, roles


def _note_form(text: str) -> str:
    """How a note is written: over lines ("block"), unless its text holds the words that end
    such a note, when it goes on one line after `:` (which `mermaid_text` escapes)."""
    return "line" if "note" in text.lower() else "block"


def to_mermaid(g: nx.DiGraph, style: Style, direction: str, title: str | None) -> str:
    """Mermaid stateDiagram-v2 text of a mission or team graph (renders in GitHub Markdown).

    A role of a team view, and a state that runs a sub-mission, is a composite state holding
    its states. Mermaid puts a state in the last composite block that names it, so a
    transition between states of different blocks (out of a sub-mission) is written at the top
    level, outside every block. Mermaid cannot draw an arrow into a composite state's inside
    from another's, so in a team view each cross-role link is written as a note on the
    watching role.

    Names are only ever labels (`mermaid_text`, inside quotes or after ` : `); IDs are
    pushpull's (`mermaid_ids`)."""
    node_ids, role_ids = mermaid_ids(g)
    ids = {n: _ident(i) for n, i in node_ids.items()}

    def label(text: str) -> Escaped:
        return Escaped(mermaid_text(text))

    def tail(text: str) -> Escaped:  # after an edge or a state ID: its label, if any
        return Escaped(f" : {text}" if text else "")

    blocks = []
    crossing = []  # transitions between two blocks, written at the top level
    for role, nodes in role_groups(g):
        prefix = "" if role is None else f"{role}."
        scope = {n: prefix + g.nodes[n].get("cluster", "") for n in nodes}
        top: dict[str, Any] = {
            "title": label(role or ""),
            "id": _ident(role_ids[role]) if role else Escaped(""),
            "frame": role is not None,
            "initial": ids[_initial(g, role)],
            "entries": [],
            "edges": [],
            "finals": [],
        }
        block = {prefix: top}  # a scope (the running state's node, or the role) -> its block
        for n in nodes:
            data = g.nodes[n]
            inner = block[scope[n]]
            if data.get("runs"):
                sub = {
                    "title": label(f"{data['state']} · {data['runs']}"),
                    "id": ids[n],
                    "frame": True,
                    "initial": None,
                    "entries": [],
                    "edges": [],
                    "finals": [],
                }
                block[n] = sub
                inner["entries"].append({"block": sub})
                continue
            lines = node_lines(data, style)[1:]
            inner["entries"].append(
                {
                    "block": None,
                    "id": ids[n],
                    "name": label(data["state"]),
                    # without a declaration, a description line would replace the name
                    "declare": ids[n] != data["state"] or bool(lines),
                    "lines": [label(pretty(x)) for x in lines],
                }
            )
            if data["final"]:
                inner["finals"].append(ids[n])
        for u, v, d in _transitions(g, nodes):
            if d.get("kind") == "enter":  # into the sub-mission: its initial state
                block[u]["initial"] = ids[v]
                continue
            edge = {
                "u": ids[u],
                "v": ids[v],
                "tail": tail("<br>".join(mermaid_text(x) for x in edge_lines(d["label"]))),
            }
            if scope[u] == scope[v]:
                block[scope[u]]["edges"].append(edge)
            else:
                crossing.append(edge)
        blocks.append(top)
    watches = []
    for u, v, d in g.edges(data=True):
        if d.get("kind") == "watch":
            role = g.nodes[v]["role"]
            for text in _watch_text(g, u, v, d):
                shown = mermaid_text(text)
                watches.append(
                    {
                        "role_id": _ident(role_ids[role]),
                        "text": Escaped(shown),
                        "form": _note_form(shown),
                    }
                )
    return (
        env()
        .get_template("fsa.mmd.j2")
        .render(
            header=Escaped(escaping.printable(header(g, mermaid_text))),
            # YAML front matter: a JSON string is a YAML double-quoted one, ASCII and one line
            title=Escaped(json.dumps(title, ensure_ascii=True)) if title else None,
            direction=_choice(direction, DIRECTIONS),
            blocks=blocks,
            crossing=crossing,
            watches=watches,
        )
    )


# --- TikZ ------------------------------------------------------------------------------------
# pushpull's own operators (`pretty`, the detail rows' ×, the watch notes' →) in math mode, so
# that any LaTeX sets them; all other text is `escaping.tikz_text`.
_TEX_MATH = {
    "≥": r"$\geq$",
    "≤": r"$\leq$",
    "≠": r"$\neq$",
    "×": r"$\times$",
    "→": r"$\rightarrow$",
}
_TEX_MATH_SPLIT = re.compile("([" + "".join(_TEX_MATH) + "])")


def tex(text: str) -> Escaped:
    """Text for LaTeX: each line `escaping.tikz_text`, with pushpull's operators in math mode
    (lines stay apart, as the lines of a label are written)."""
    return Escaped("\n".join(_tex_line(line) for line in str(text).split("\n")))


def _tex_line(text: str) -> Escaped:
    """One line of text for LaTeX (a name's line breaks written as spaces)."""
    parts = _TEX_MATH_SPLIT.split(" ".join(str(text).splitlines()))
    return Escaped(
        "".join(_TEX_MATH[p] if i % 2 else escaping.tikz_text(p) for i, p in enumerate(parts))
    )


def _num(x: float) -> Escaped:
    s = f"{float(x):.2f}".rstrip("0").rstrip(".")
    return Escaped("0" if s == "-0" else s)


def _font(size: float, weight: str = "normal", style: str = "normal") -> Escaped:
    f = f"\\fontsize{{{_num(size)}pt}}{{{_num(size * LINE_SPACING)}pt}}\\selectfont"
    if weight == "bold":
        f = "\\bfseries" + f
    if style == "italic":
        f = "\\itshape" + f
    return _code(f)


_ALIGN = {"left": "west", "center": "center", "right": "east"}


def _tex_label(lab: Label) -> dict:
    return {
        "x": _num(lab.anchor_x()),
        "y": _num(lab.y),
        "align": _choice(lab.align, _ALIGN),
        "anchor": _code(_ALIGN[lab.align]),
        "text": Escaped("\\\\".join(_tex_line(s) for s in lab.lines)),
    }


def to_tikz(d: Drawing, g: nx.DiGraph, stem: str = "fsa") -> str:
    """A tikzpicture (automata library) drawing `d` exactly, ready to \\input."""
    x0, y0, x1, y1 = d.bounds()
    d.translate(-x0, -y0)
    try:
        return _tikz(d, g, stem, x1 - x0, y1 - y0)
    finally:
        d.translate(x0, y0)


_TIKZ_SHAPES = {"ellipse": "ellipse", "circle": "circle", "box": "rectangle, rounded corners=4pt"}


def _tikz(d: Drawing, g: nx.DiGraph, stem: str, width: float, height: float) -> str:
    st = d.style
    ids = {n: _ident(escaping.mermaid_id(i)) for i, n in enumerate(d.nodes)}  # s0, s1, ...
    where = {}
    for e in d.edges:
        if e.kind == "initial":
            tail = e.segs[0][0]
            n = d.nodes[e.target]
            dx, dy = tail[0] - n.x, tail[1] - n.y
            if abs(dx) >= abs(dy):
                where[e.target] = _code("left" if dx < 0 else "right")
            else:
                where[e.target] = _code("below" if dy < 0 else "above")
    nodes = []
    for n in d.nodes.values():
        inset = DOUBLE_GAP / 2 if n.final else 0.0
        entry: dict[str, Any] = {
            "id": ids[n.id],
            "x": _num(n.x),
            "y": _num(n.y),
            "w": _num(n.w - 2 * inset),
            "h": _num(n.h - 2 * inset),
            "shape": _code(_TIKZ_SHAPES[n.shape]),
            "initial": where.get(n.id),
            "final": n.final,
            "text": Escaped(""),
            "texts": [],
            "rule": None,
        }
        if n.shape == "box":
            for it in node_text(n, st):
                entry["texts"].append(
                    {
                        "x": _num(n.x + it.dx),
                        "y": _num(n.y + it.dy),
                        "anchor": _code(_ALIGN[it.ha]),
                        "font": _font(it.size, it.weight, it.style),
                        "text": _tex_line(pretty(it.text)),
                    }
                )
            rule = rule_offset(n, st)
            if rule is not None:
                half = n.w / 2 - (DOUBLE_GAP if n.final else 0.0)
                entry["rule"] = (_num(n.x - half), _num(n.x + half), _num(n.y + rule))
        else:
            text = _tex_line(n.title)
            if n.subtitle:
                sub = _font(st.label_size, style="italic")
                text = Escaped(f"{text}\\\\{{{sub} {_tex_line(n.subtitle)}}}")
            entry["text"] = text
        nodes.append(entry)
    edges = []
    labels = []
    for e in d.edges:
        if e.kind == "initial":
            continue
        parts = [f"({_num(e.segs[0][0][0])}, {_num(e.segs[0][0][1])})"]
        for s in e.segs:
            c1, c2, p = s[1], s[2], s[3]
            parts.append(
                f".. controls ({_num(c1[0])}, {_num(c1[1])}) and ({_num(c2[0])}, {_num(c2[1])}) "
                f".. ({_num(p[0])}, {_num(p[1])})"
            )
        edges.append(
            {
                "style": _code("pp watch" if e.kind == "watch" else "pp edge"),
                "path": _code(" ".join(parts)),
            }
        )
        if e.label is not None:
            labels.append(_tex_label(e.label))
    panels = [
        {
            "x0": _num(p.rect[0]),
            "y0": _num(p.rect[1]),
            "x1": _num(p.rect[2]),
            "y1": _num(p.rect[3]),
            "x": _num(p.title.x),
            "y": _num(p.title.y),
            "text": _tex_line(p.title.lines[0]),
        }
        for p in d.panels
    ]
    frames = [
        {
            "x0": _num(c.rect[0]),
            "y0": _num(c.rect[1]),
            "x1": _num(c.rect[2]),
            "y1": _num(c.rect[3]),
            **_tex_label(c.title),
        }
        for c in d.clusters
    ]
    title = None
    if d.title is not None:
        title = {
            **_tex_label(d.title),
            "size": _num(d.title.size),
            "skip": _num(d.title.size * LINE_SPACING),
        }
    col = st.colors
    colors = [
        ("ppfill", col["fill"]),
        ("ppstroke", col["stroke"]),
        ("ppedge", col["edge"]),
        ("pptext", col["text"]),
        ("pplabel", col["label"]),
        ("ppwatch", col["watch"]),
        ("pppanel", col["panel"]),
        ("pppanelfill", col["panel_fill"]),
        ("pprule", col["rule"]),
    ]
    return (
        env()
        .get_template("fsa.tex.j2")
        .render(
            header=_comment(header(g)),
            input_file=_comment(f"{stem}.tex"),
            width=_num(width),
            height=_num(height),
            lw=_num(st.line_width),
            size=_num(st.size),
            size_skip=_num(st.size * LINE_SPACING),
            label_size=_num(st.label_size),
            label_skip=_num(st.label_size * LINE_SPACING),
            double=_num(DOUBLE_GAP - st.line_width),
            arrow=_num(ARROW),
            colors=[(_ident(k), _hex(v)) for k, v in colors],
            nodes=nodes,
            edges=edges,
            labels=labels,
            panels=panels,
            frames=frames,
            title=title,
        )
    )
