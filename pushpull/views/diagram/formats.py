"""The text formats, from jinja2 templates: Graphviz DOT, TikZ (automata library), Mermaid.

DOT and Mermaid describe the graph and leave the layout to Graphviz or Mermaid. TikZ draws the
same `Drawing` (coordinates in points) as the SVG/PDF/PNG output, so the LaTeX figure matches
the others and keeps their guarantee that nothing overlaps; its text is set in the document's
own font at the same sizes.
"""

from __future__ import annotations

import json
import re
from typing import Any

import networkx as nx
from jinja2 import Environment, PackageLoader, StrictUndefined

from pushpull.views.diagram.geometry import (
    ARROW,
    DOUBLE_GAP,
    LINE_SPACING,
    Drawing,
    Label,
    Style,
    edge_lines,
    fmt_gain,
    pretty,
)
from pushpull.views.diagram.graph import role_groups, sub_missions
from pushpull.views.diagram.nodes import node_content, node_subtitle, node_text, rule_offset

_ENV: Environment | None = None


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
        )
        _ENV.filters["q"] = dot_quote
    return _ENV


def header(g: nx.DiGraph) -> str:
    if g.graph["kind"] == "team":
        return f"FSAs of the team of scenario '{g.graph['name']}', drawn by pushpull"
    return f"FSA of the {g.graph['role']} mission ({g.graph['file']}), drawn by pushpull"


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
def dot_quote(text: str) -> str:
    """A DOT double-quoted string (newlines become centred line breaks)."""
    body = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{body}"'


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


def to_dot(g: nx.DiGraph, style: Style, layout: str, direction: str, title: str | None, stem="fsa"):
    """Graphviz DOT text of a mission or team graph."""
    col = style.colors
    clusters = []
    for role, nodes in role_groups(g):
        start = "__start" if role is None else f"__start.{role}"
        clusters.append(
            {
                "role": role or "",
                "frame": role is not None,
                "start": start,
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
            header=header(g),
            stem=stem,
            name=g.graph.get("role") or g.graph.get("name"),
            rankdir=direction,
            layout="circo" if layout == "circular" else None,
            title=title,
            font=style.font,
            size=_num(style.size),
            label_size=_num(style.label_size),
            shape="box" if style.detail else style.shape,
            node_style="rounded,filled" if style.detail else "filled",
            clusters=clusters,
            watches=watches,
            **col,
        )
    )


# --- Mermaid ---------------------------------------------------------------------------------
_MERMAID_ID = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_MERMAID_ENTITIES = {
    "#": "#35;",
    ";": "#59;",
    ":": "#58;",
    '"': "#quot;",
    "<": "#lt;",
    ">": "#gt;",
}
_MERMAID_RESERVED = {"state", "note", "end", "direction", "as", "classdef", "class", "style"}


def mermaid_text(text: str) -> str:
    """Text safe on a Mermaid line: the characters Mermaid reads as syntax become entities."""
    return "".join(_MERMAID_ENTITIES.get(ch, ch) for ch in text)


def _role_id(role: str) -> str:
    return "role_" + re.sub(r"\W", "_", role)


def to_mermaid(g: nx.DiGraph, style: Style, direction: str, title: str | None) -> str:
    """Mermaid stateDiagram-v2 text of a mission or team graph (renders in GitHub Markdown).

    A role of a team view, and a state that runs a sub-mission, is a composite state holding
    its states. Mermaid puts a state in the last composite block that names it, so a
    transition between states of different blocks (out of a sub-mission) is written at the top
    level, outside every block. Mermaid cannot draw an arrow into a composite state's inside
    from another's, so in a team view each cross-role link is written as a note on the
    watching role."""
    ids: dict[str, str] = {}
    for n in g.nodes:
        base = re.sub(r"\W", "_", n.replace(".", "_"))
        if not _MERMAID_ID.fullmatch(base) or base.lower() in _MERMAID_RESERVED:
            base = f"s_{base}"
        while base in ids.values():
            base += "_"
        ids[n] = base
    blocks = []
    crossing = []  # transitions between two blocks, written at the top level
    for role, nodes in role_groups(g):
        prefix = "" if role is None else f"{role}."
        scope = {n: prefix + g.nodes[n].get("cluster", "") for n in nodes}
        top: dict[str, Any] = {
            "title": mermaid_text(role or ""),
            "id": _role_id(role) if role else "",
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
                    "title": mermaid_text(f"{data['state']} · {data['runs']}"),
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
                    "name": mermaid_text(data["state"]),
                    # without a declaration, a description line would replace the name
                    "declare": ids[n] != data["state"] or bool(lines),
                    "lines": [mermaid_text(pretty(x)) for x in lines],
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
                "label": "<br>".join(mermaid_text(x) for x in edge_lines(d["label"])),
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
                watches.append({"role_id": _role_id(role), "text": mermaid_text(text)})
    return (
        env()
        .get_template("fsa.mmd.j2")
        .render(
            header=header(g),
            title=json.dumps(title, ensure_ascii=False) if title else None,
            direction=direction,
            blocks=blocks,
            crossing=crossing,
            watches=watches,
        )
    )


# --- TikZ ------------------------------------------------------------------------------------
_TEX_SPECIAL = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    "≥": r"$\geq$",
    "≤": r"$\leq$",
    "≠": r"$\neq$",
    "×": r"$\times$",
    "→": r"$\rightarrow$",
    "<": r"\textless{}",
    ">": r"\textgreater{}",
}


def tex(text: str) -> str:
    """Text for LaTeX: specials escaped, operators in math mode."""
    return "".join(_TEX_SPECIAL.get(ch, ch) for ch in text)


def _num(x: float) -> str:
    s = f"{x:.2f}".rstrip("0").rstrip(".")
    return "0" if s == "-0" else s


def _font(size: float, weight: str = "normal", style: str = "normal") -> str:
    f = f"\\fontsize{{{_num(size)}pt}}{{{_num(size * LINE_SPACING)}pt}}\\selectfont"
    if weight == "bold":
        f = "\\bfseries" + f
    if style == "italic":
        f = "\\itshape" + f
    return f


def _tex_label(lab: Label) -> dict:
    anchor = {"left": "west", "center": "center", "right": "east"}[lab.align]
    return {
        "x": _num(lab.anchor_x()),
        "y": _num(lab.y),
        "align": lab.align,
        "anchor": anchor,
        "text": "\\\\".join(tex(s) for s in lab.lines),
    }


def to_tikz(d: Drawing, g: nx.DiGraph, stem: str = "fsa") -> str:
    """A tikzpicture (automata library) drawing `d` exactly, ready to \\input."""
    x0, y0, x1, y1 = d.bounds()
    d.translate(-x0, -y0)
    try:
        return _tikz(d, g, stem, x1 - x0, y1 - y0)
    finally:
        d.translate(x0, y0)


def _tikz(d: Drawing, g: nx.DiGraph, stem: str, width: float, height: float) -> str:
    st = d.style
    ids = {n: f"s{i}" for i, n in enumerate(d.nodes)}
    where = {}
    for e in d.edges:
        if e.kind == "initial":
            tail = e.segs[0][0]
            n = d.nodes[e.target]
            dx, dy = tail[0] - n.x, tail[1] - n.y
            if abs(dx) >= abs(dy):
                where[e.target] = "left" if dx < 0 else "right"
            else:
                where[e.target] = "below" if dy < 0 else "above"
    nodes = []
    for n in d.nodes.values():
        shape = {"ellipse": "ellipse", "circle": "circle", "box": "rectangle, rounded corners=4pt"}
        inset = DOUBLE_GAP / 2 if n.final else 0.0
        entry: dict[str, Any] = {
            "id": ids[n.id],
            "x": _num(n.x),
            "y": _num(n.y),
            "w": _num(n.w - 2 * inset),
            "h": _num(n.h - 2 * inset),
            "shape": shape[n.shape],
            "initial": where.get(n.id),
            "final": n.final,
            "text": "",
            "texts": [],
            "rule": None,
        }
        if n.shape == "box":
            for it in node_text(n, st):
                anchor = {"left": "west", "right": "east", "center": "center"}[it.ha]
                entry["texts"].append(
                    {
                        "x": _num(n.x + it.dx),
                        "y": _num(n.y + it.dy),
                        "anchor": anchor,
                        "font": _font(it.size, it.weight, it.style),
                        "text": tex(pretty(it.text)),
                    }
                )
            rule = rule_offset(n, st)
            if rule is not None:
                half = n.w / 2 - (DOUBLE_GAP if n.final else 0.0)
                entry["rule"] = (_num(n.x - half), _num(n.x + half), _num(n.y + rule))
        else:
            text = tex(n.title)
            if n.subtitle:
                sub = _font(st.label_size, style="italic")
                text += f"\\\\{{{sub} {tex(n.subtitle)}}}"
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
            {"style": "pp watch" if e.kind == "watch" else "pp edge", "path": " ".join(parts)}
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
            "text": tex(p.title.lines[0]),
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
            header=header(g),
            stem=stem,
            width=_num(width),
            height=_num(height),
            lw=_num(st.line_width),
            size=_num(st.size),
            size_skip=_num(st.size * LINE_SPACING),
            label_size=_num(st.label_size),
            label_skip=_num(st.label_size * LINE_SPACING),
            double=_num(DOUBLE_GAP - st.line_width),
            arrow=_num(ARROW),
            colors=[(k, v.lstrip("#")) for k, v in colors],
            nodes=nodes,
            edges=edges,
            labels=labels,
            panels=panels,
            frames=frames,
            title=title,
            fmt_gain=fmt_gain,
        )
    )
