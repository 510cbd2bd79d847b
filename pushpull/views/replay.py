"""The replay page: one self-contained HTML file that plays a run back in any browser.

The page is made from the jinja2 template in `pushpull/templates/replay/`; the run's data, the
script and the styles are all inlined, so the file needs no server and loads nothing from the
network. It can be mailed or attached as it is.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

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


def fsa_svgs(trace: Trace, style: Style) -> dict[str, str]:
    """Each role's mission drawn by the diagram module, in the robots' colours, as SVG text."""
    from pushpull.views.diagram import Options, diagram_bytes
    from pushpull.views.diagram.graph import graph_from_data

    out = {}
    for role, fsa in trace.world.get("fsa", {}).items():
        if role not in trace.role_states():
            continue
        svg, _ = diagram_bytes(graph_from_data(fsa), "svg", Options(colors=True, look=style))
        text = svg.decode("utf-8")
        text = text[text.index("<svg") :]  # inline: no XML prologue or doctype
        # HTML knows the SVG namespace; the metadata block only names the file's creator.
        text = re.sub(r"<metadata>.*?</metadata>\s*", "", text, flags=re.S)
        text = re.sub(r'\s+xmlns(:xlink)?="[^"]*"', "", text)
        # One page holds every role's SVG: give each its own ids (states, edges, clip paths).
        prefix = f"fsa-{role}-"
        text = re.sub(r'\bid="', f'id="{prefix}', text)
        text = text.replace("url(#", f"url(#{prefix}").replace('href="#', f'href="#{prefix}')
        out[role] = text
    return out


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
    return template.render(
        title=trace.title or "pushpull replay",
        data=replay_data(trace, every, style),
        fsa={role: Markup(svg) for role, svg in fsa_svgs(trace, style).items()},
        script=Markup((TEMPLATES / "replay.js").read_text(encoding="utf-8")),
        css=Markup((TEMPLATES / "replay.css").read_text(encoding="utf-8")),
    )


def write_replay(trace: Trace, out: str | Path, every: int = 1, style: Style | None = None) -> Path:
    """Write the replay page to `out`."""
    from pushpull.outputs.files import write_atomic

    out = Path(out)
    write_atomic(out, render_replay(trace, every, style).encode("utf-8"))
    return out


__all__ = ["render_replay", "replay_data", "write_replay"]
