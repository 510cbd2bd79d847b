"""The replay page: one self-contained HTML file that plays a run back in any browser.

The page is made from the jinja2 template in `pushpull/templates/replay/`; the run's data, the
script and the styles are all inlined, so the file needs no server and loads nothing from the
network. It can be mailed or attached as it is.

Every name in the page (role, state, region, label, the scenario's title) is data, never markup
or code, whatever text it holds:

- the template writes text only through Jinja2's autoescape;
- the run's data is one JSON block, `<script type="application/json">`, written by
  `escaping.json_for_script` and read by the page's script with `JSON.parse`; the script puts
  names into the page only as text (`textContent`, text nodes, `dataset`);
- each FSA diagram is matplotlib's SVG read into a tree, kept to the elements and attributes
  that draw (`SVG_ELEMENTS`, `SVG_ATTRIBUTES`: no script, no event handler, no link out of the
  diagram; styles as presentation attributes) and written again with `escaping.html` for
  every attribute value and text;
- and a Content-Security-Policy in the page lets only its own script and style element, by
  their SHA-256 hashes computed here, run or apply (no other script, no event handler, no
  style attribute, no load from anywhere): an escaping slip would still run nothing.
"""

from __future__ import annotations

import base64
import hashlib
import re
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pushpull.errors import Problem, SpecError, clip
from pushpull.escaping import html, json_for_script, printable, text_problem
from pushpull.outputs.trace import Trace, frame_steps
from pushpull.outputs.vectors import SUM_COLOR, term_colors
from pushpull.views.style import Style, default_style

TEMPLATES = Path(__file__).resolve().parents[1] / "templates" / "replay"


VECTOR_UNIT = 1000  # vectors are stored in thousandths (integers keep the file small)
VECTOR_BUDGET = 3_000_000  # numbers of vectors a page holds at most (about 15 MB)


def replay_data(trace: Trace, every: int = 1, style: Style | None = None) -> dict[str, Any]:
    """What the page needs, as JSON-ready data: world, colours, and the frames' positions/states.

    `pos` is flat: frame k, agent i, coordinate c at `pos[(k * n + i) * 2 + c]`, in centimetres
    (integers keep the file small); `state` is flat too, `state[k * n + i]` indexing the role's
    states. `vectors` (None when the run recorded none) is described in `vector_data`.
    """
    style = style or default_style()
    steps = frame_steps(trace.n_steps, every)
    role_states = trace.role_states()
    pos = np.round(trace.pos[steps] * 100).astype(np.int64)
    return {
        "title": trace.title,
        "world": trace.world,
        "roles": trace.agent_roles,
        "colors": style.palette(role_states),
        "markers": {r: style.marker(r) for r in role_states},
        "legend": [[r, s] for r, names in role_states.items() for s in names],
        "steps": steps,
        "last_step": trace.n_steps - 1,
        "n_agents": trace.n_agents,
        "pos": pos.ravel().tolist(),
        "state": trace.state[steps].ravel().tolist(),
        "initial": {r: fsa["graph"]["initial"] for r, fsa in trace.world.get("fsa", {}).items()},
        "vectors": vector_data(trace, steps),
    }


def vector_data(trace: Trace, steps: list[int]) -> dict[str, Any] | None:
    """The recorded robots' vectors at the shown steps, only the terms that their state sums.

    `terms[role][assemblage]` lists [label, colour] of the assemblage's terms; for recorded
    robot i, `values[i]` runs frame by frame through the terms of the assemblage its state
    runs at that frame, x then y, in thousandths; `total[i]` holds the sum's x and y per frame.
    """
    v = trace.vectors
    if v is None:
        return None
    colors = term_colors(v.terms)
    terms: dict[str, dict[str, list]] = {}
    for t in v.terms:
        terms.setdefault(t.role, {}).setdefault(t.assemblage, []).append([t.label, colors[t.label]])
    roles = trace.agent_roles
    states = trace.world["states"]
    values: dict[str, list[int]] = {}
    total: dict[str, list[int]] = {}
    kept: list[int] = []
    used = 0
    for r, agent in enumerate(v.agents.tolist()):
        role = roles[agent]
        widest = max((len(v.columns(role, s)) for s in states[role]), default=0)
        used += len(steps) * 2 * (widest + 1)
        if used > VECTOR_BUDGET:  # the page would grow too big: leave the rest out
            break
        kept.append(agent)
        cols = {s: v.columns(role, s) for s in states[role]}
        flat = [
            v.values[t, r, cols[states[role][int(trace.state[t, agent])]]].ravel() for t in steps
        ]
        joined = np.concatenate(flat) if flat else np.zeros(0)
        values[str(agent)] = np.round(joined * VECTOR_UNIT).astype(np.int64).tolist()
        total[str(agent)] = (
            np.round(v.total[steps, r] * VECTOR_UNIT).astype(np.int64).ravel().tolist()
        )
    return {
        "unit": VECTOR_UNIT,
        "agents": kept,
        "left_out": len(v.agents) - len(kept),
        "assemblages": v.assemblages,
        "terms": terms,
        "values": values,
        "total": total,
        "sum_color": SUM_COLOR,
    }


# --- the FSA diagrams, inline ---------------------------------------------------------------

_SVG = "{http://www.w3.org/2000/svg}"
_XLINK = "{http://www.w3.org/1999/xlink}"

#: The SVG elements a diagram is drawn with; any other element matplotlib might write
#: (metadata, and anything that could run, load or link: script, a, image, foreignObject) is
#: left out with what it holds.
SVG_ELEMENTS = frozenset(
    {
        "svg", "g", "defs", "clipPath", "path", "rect", "circle", "ellipse", "line",
        "polyline", "polygon", "text", "tspan", "use",
    }
)  # fmt: skip
#: The CSS properties matplotlib writes in `style` attributes that SVG also takes as
#: attributes (presentation attributes): the page writes them so, and holds no style
#: attribute, which its policy could allow only by the hash of each ('unsafe-hashes').
PRESENTATION = frozenset(
    {
        "fill", "fill-opacity", "fill-rule", "stroke", "stroke-width", "stroke-linecap",
        "stroke-linejoin", "stroke-miterlimit", "stroke-opacity", "stroke-dasharray",
        "stroke-dashoffset", "opacity", "clip-path", "clip-rule", "font-family", "font-size",
        "font-style", "font-variant", "font-weight", "font-stretch", "text-anchor",
        "dominant-baseline", "visibility",
    }
)  # fmt: skip
#: The attributes kept (as named here); event handlers and links out are not among them, and
#: a `use` may only point into its own diagram (`#id`).
SVG_ATTRIBUTES = {
    **{
        name: name
        for name in (
            "id", "d", "x", "y", "x1", "y1", "x2", "y2", "cx", "cy", "r", "rx", "ry", "dx", "dy",
            "width", "height", "viewBox", "version", "transform", "points", *PRESENTATION,
        )
    },
    _XLINK + "href": "xlink:href",
    "href": "href",
}  # fmt: skip
_REFERENCE = re.compile(r"url\(#([^)]*)\)")
_EVERY_ELEMENT = re.compile(r"\s*\*\s*\{([^{}]*)\}\s*")  # matplotlib's one rule: *{...}


@dataclass
class InlineSvg:
    """One diagram for the page: its markup (built from a tree, every value escaped) and what
    was left out of matplotlib's file (only its metadata, for the diagrams pushpull draws)."""

    markup: str
    left_out: set[str] = field(default_factory=set)


def inline_svg(svg: bytes, role: str, index: int) -> InlineSvg:
    """matplotlib's SVG file as markup for the page, for role number `index` called `role`.

    Each id gets its diagram's prefix, so that one page holds every role's diagram: the ids the
    page's script looks up (states and edges, `fsa-ROLE-state:NAME`) by the role's name, and the
    ids the diagram itself refers to (clip paths, `url(#...)`) by the role's number. Styles
    become presentation attributes: each element's `style` its own, and the file's one rule for
    every element (`*{...}`) the root's, which every element inherits or sets itself.
    """
    root = ET.fromstring(_keep_whitespace(svg.decode("utf-8")))
    out = InlineSvg("")
    referred = {
        m.group(1) for el in root.iter() for v in el.attrib.values() for m in _REFERENCE.finditer(v)
    }
    referred |= {
        v[1:]
        for el in root.iter()
        for k, v in el.attrib.items()
        if k in (_XLINK + "href", "href") and v.startswith("#")
    }

    def new_id(old: str) -> str:
        return f"fsa{index}-{old}" if old in referred else f"fsa-{role}-{old}"

    def value(name: str, v: str) -> str | None:
        if name == "id":
            return new_id(v)
        if name in ("xlink:href", "href"):
            return "#" + new_id(v[1:]) if v.startswith("#") else None
        if "url(" in _REFERENCE.sub("", v).lower():  # a reference out of the diagram
            return None
        return _REFERENCE.sub(lambda m: f"url(#{new_id(m.group(1))})", v)

    def declarations(css: str, what: str) -> dict[str, str]:
        found = {}
        for part in css.split(";"):
            prop, colon, v = part.partition(":")
            prop = prop.strip()
            if not colon or prop not in PRESENTATION:
                if part.strip():
                    out.left_out.add(f"{what}:{prop}")
                continue
            found[prop] = v.strip()
        return found

    inherited: dict[str, str] = {}
    for el in root.iter(_SVG + "style"):
        rule = _EVERY_ELEMENT.fullmatch(el.text or "")
        if rule is None:
            out.left_out.add("style:" + (el.text or "").strip())
        else:
            inherited.update(declarations(rule.group(1), "style"))
    parts: list[str] = []

    def write(el: ET.Element, extra: dict[str, str]) -> None:
        tag = el.tag[len(_SVG) :] if el.tag.startswith(_SVG) else None
        if tag not in SVG_ELEMENTS:
            if el.tag not in _EXPECTED_LEFT_OUT:
                out.left_out.add(el.tag)
        else:
            given: dict[str, str] = {**extra}
            styled: dict[str, str] = {}
            for key, v in el.attrib.items():
                if key == "style":  # a style outweighs the attributes
                    styled.update(declarations(v, tag))
                elif key in SVG_ATTRIBUTES:
                    given[SVG_ATTRIBUTES[key]] = v
                else:
                    out.left_out.add(f"{tag}@{key}")
            attrs: dict[str, str] = {}
            for name, v in {**given, **styled}.items():
                kept = value(name, v)
                if kept is None:
                    out.left_out.add(f"{tag}@{name}")
                else:
                    attrs[name] = kept
            parts.append("<" + tag + "".join(f' {k}="{html(v)}"' for k, v in attrs.items()))
            children = [c for c in el if isinstance(c.tag, str)]
            if not children and not el.text:
                parts.append("/>")
            else:
                parts.append(">" + html(el.text or ""))
                for child in children:
                    write(child, {})
                parts.append(f"</{tag}>")
        parts.append(html(el.tail or ""))

    root.tail = None
    write(root, inherited)
    out.markup = "".join(parts)
    return out


#: What the diagram files hold that the page leaves out without a word: the file's metadata
#: (its creator) and its style rule (written as the root's attributes).
_EXPECTED_LEFT_OUT = frozenset({_SVG + "metadata", _SVG + "style"})


def _keep_whitespace(svg: str) -> str:
    """The file with tabs and line breaks inside its attribute values written as character
    references, so that the XML parser keeps them (it reads them as spaces otherwise) and a
    state whose name holds one still has its own id."""

    def tag(m: re.Match[str]) -> str:
        return _QUOTED.sub(lambda q: _WHITESPACE.sub(_reference, q.group(0)), m.group(0))

    return re.sub(r"<[^>]*>", tag, svg)  # matplotlib writes every `>` in text as `&gt;`


_QUOTED = re.compile(r""""[^"]*"|'[^']*'""")
_WHITESPACE = re.compile(r"[\t\n\r]")


def _reference(m: re.Match[str]) -> str:
    return f"&#{ord(m.group(0))};"


def inline_svgs(trace: Trace, style: Style) -> dict[str, InlineSvg]:
    """Each role's mission drawn by the diagram module, in the robots' colours, for the page.

    A role whose names cannot be drawn or cannot be in an SVG file (matplotlib refuses some
    `$...$` as mathematics; XML has no U+FFFE or U+FFFF) has no diagram: the page lists its
    states instead.
    """
    from pushpull.views.diagram import Options, diagram_bytes
    from pushpull.views.diagram.graph import graph_from_data

    out = {}
    for index, (role, fsa) in enumerate(trace.world.get("fsa", {}).items()):
        if role not in trace.role_states():
            continue
        try:
            svg, _ = diagram_bytes(graph_from_data(fsa), "svg", Options(colors=True, look=style))
            out[role] = inline_svg(svg, role, index)
        except (ValueError, ET.ParseError):
            continue
    return out


def fsa_svgs(trace: Trace, style: Style) -> dict[str, str]:
    """Each role's mission drawn by the diagram module, in the robots' colours, as SVG markup."""
    return {role: svg.markup for role, svg in inline_svgs(trace, style).items()}


# --- the page -----------------------------------------------------------------------------------


def source_hash(text: str) -> str:
    """A CSP source allowing the inline script or style whose text is `text`."""
    digest = hashlib.sha256(text.encode("utf-8")).digest()
    return "'sha256-" + base64.b64encode(digest).decode("ascii") + "'"


def content_security_policy(scripts: Iterable[str], styles: Iterable[str]) -> str:
    """The page's policy: nothing loads from anywhere (`default-src 'none'`); only the given
    inline scripts and `<style>` elements run or apply, by their hashes (so no other script,
    no event handler and no style attribute); images only as `data:` URLs; and HTML written
    from strings (`innerHTML`) is refused by the browser as well (Trusted Types)."""

    def sources(texts: Iterable[str]) -> list[str]:
        return list(dict.fromkeys(source_hash(t) for t in texts)) or ["'none'"]

    directives = {
        "default-src": ["'none'"],
        "script-src": sources(scripts),
        "style-src": sources(styles),
        "img-src": ["data:"],
        "base-uri": ["'none'"],
        "form-action": ["'none'"],
        "require-trusted-types-for": ["'script'"],
        "trusted-types": ["'none'"],
    }
    return "; ".join(f"{k} {' '.join(v)}" for k, v in directives.items())


def render_replay(trace: Trace, every: int = 1, style: Style | None = None) -> str:
    """The replay page's HTML text."""
    import jinja2
    from markupsafe import Markup

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )
    template = env.get_template("replay.html.j2")
    style = style or default_style()
    check_names(trace)
    data = replay_data(trace, every, style)
    try:
        data_json = json_for_script(data)
    except ValueError:  # NaN or infinity: JSON has no such number
        raise SpecError(
            [Problem(_WHERE, 0, 0, "the run's world holds a value that is not a finite number")]
        ) from None
    svgs = inline_svgs(trace, style)
    script = _inline((TEMPLATES / "replay.js").read_text(encoding="utf-8"), "script")
    css = _inline((TEMPLATES / "replay.css").read_text(encoding="utf-8"), "style")
    csp = content_security_policy(scripts=[script], styles=[css])
    return template.render(
        title=trace.title or "pushpull replay",
        data=data,
        data_json=Markup(data_json),
        fsa={role: Markup(svg.markup) for role, svg in svgs.items()},
        script=Markup(script),
        css=Markup(css),
        csp=csp,
    )


_WHERE = "the run's trace"


def check_names(trace: Trace) -> None:
    """Every name of the trace is text a file may hold (`escaping.text_problem`): a trace read
    from files pushpull did not write might hold a control character or a lone surrogate."""

    def strings(x: Any) -> Iterable[str]:
        if isinstance(x, str):
            yield x
        elif isinstance(x, dict):
            for k, v in x.items():
                yield from strings(k)
                yield from strings(v)
        elif isinstance(x, list | tuple):
            for v in x:
                yield from strings(v)

    v = trace.vectors
    terms = [(t.role, t.assemblage, t.label) for t in v.terms] if v is not None else []
    every = [trace.title, trace.world, terms, v.assemblages if v is not None else {}]
    for text in strings(every):
        problem = text_problem(text)
        if problem:
            shown = printable(clip(text, 60))
            raise SpecError([Problem(_WHERE, 0, 0, f"the name '{shown}' {problem}")])


def _inline(text: str, element: str) -> str:
    """The page's own script or styles, checked to be whole inside their element."""
    if f"</{element}" in text.lower() or "<!--" in text:
        raise RuntimeError(f"the replay page's {element} cannot be inlined as it is")
    return text


def write_replay(trace: Trace, out: str | Path, every: int = 1, style: Style | None = None) -> Path:
    """Write the replay page to `out`."""
    from pushpull.outputs.files import write_atomic

    out = Path(out)
    write_atomic(out, render_replay(trace, every, style).encode("utf-8"))
    return out


__all__ = [
    "PRESENTATION",
    "SVG_ATTRIBUTES",
    "SVG_ELEMENTS",
    "content_security_policy",
    "inline_svg",
    "render_replay",
    "replay_data",
    "source_hash",
    "write_replay",
]
