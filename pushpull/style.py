"""How robots look in figures, animations and the replay page: a table keyed by (role, state).

The default table follows the paper's videos: every robot is yellow while in its anchored wander,
the pusher is blue while it pauses and orange once it pursues, shills turn brown when they head
for the goal and marks turn green once they follow the shills. A style file (YAML, the same
shape as `DEFAULT_STYLE`) overrides entries; states that no entry names get a colour of their
own, derived so that different state names never share one.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pushpull.errors import Problem, SpecError, did_you_mean
from pushpull.yamlio import Located, load_document

ANY_ROLE = "*"

# The marker shapes every renderer can draw: circle, square, diamond, triangles up and down.
MARKERS = ("o", "s", "D", "^", "v")

DEFAULT_STYLE: dict[str, Any] = {
    "colors": {
        ANY_ROLE: {"AnchoredWander": "#f2c500"},
        "pusher": {"Pause": "#1f77b4", "PushToGoal": "#ff7f0e", "Done": "#7f7f7f"},
        "shill": {"GoToGoal": "#8b4513"},
        "mark": {"FollowShill": "#2ca02c"},
    },
    "markers": {ANY_ROLE: "o", "mark": "o", "shill": "D", "pusher": "s"},
}

# Colours handed to states that the table does not name, in this order (then derived by hue).
FALLBACK_COLORS = (
    "#9467bd",
    "#17becf",
    "#e377c2",
    "#bcbd22",
    "#d62728",
    "#393b79",
    "#637939",
    "#8c6d31",
    "#843c39",
    "#7b4173",
    "#3182bd",
    "#e6550d",
)


def to_hex(color: str) -> str:
    """A matplotlib colour (name, '#rrggbb', 'C0', '0.5' grey) as '#rrggbb'; ValueError if not."""
    from matplotlib.colors import to_hex as _to_hex

    return _to_hex(color, keep_alpha=False)


@dataclass(frozen=True)
class Style:
    """Colours by (role, state) and marker shapes by role; `ANY_ROLE` entries apply to all roles."""

    colors: dict[str, dict[str, str]] = field(default_factory=dict)
    markers: dict[str, str] = field(default_factory=dict)

    def color(self, role: str, state: str) -> str | None:
        """The table's colour for a role's state, or None when no entry names it."""
        for key in (role, ANY_ROLE):
            if state in self.colors.get(key, {}):
                return self.colors[key][state]
        return None

    def marker(self, role: str) -> str:
        """The marker shape of a role's robots."""
        return self.markers.get(role, self.markers.get(ANY_ROLE, "o"))

    def palette(self, states: dict[str, list[str]]) -> dict[str, dict[str, str]]:
        """A colour for every state of every role (role -> state -> '#rrggbb').

        States the table does not name get colours not used elsewhere, one per state name, so a
        state shared by several roles keeps one colour (as the anchored wander does).
        """
        out: dict[str, dict[str, str]] = {}
        used = {c for table in self.colors.values() for c in table.values()}
        derived: dict[str, str] = {}
        spare = (c for c in _fallback_colors() if c not in used)
        for role, names in states.items():
            out[role] = {}
            for s in names:
                c = self.color(role, s)
                if c is None:
                    if s not in derived:
                        derived[s] = next(spare)
                    c = derived[s]
                out[role][s] = c
        return out


def _fallback_colors():
    yield from FALLBACK_COLORS
    k = 0
    while True:  # hues spread by the golden ratio, never repeating
        h = (0.13 + 0.618034 * k) % 1.0
        r, g, b = colorsys.hsv_to_rgb(h, 0.75, 0.8 if k % 2 else 0.6)
        yield f"#{round(r * 255):02x}{round(g * 255):02x}{round(b * 255):02x}"
        k += 1


def _check(doc: Located, problems: list[Problem]) -> dict[str, Any]:
    data = doc.data
    if not isinstance(data, dict):
        problems.append(doc.problem((), "a style file must be a mapping with colors and markers"))
        return {}
    out: dict[str, Any] = {"colors": {}, "markers": {}}
    for key in data:
        if key not in out:
            problems.append(
                doc.problem((key,), f"unknown key '{key}'{did_you_mean(key, out)}", key=True)
            )
    colors = data.get("colors", {})
    if not isinstance(colors, dict):
        problems.append(doc.problem(("colors",), "colors must map a role (or '*') to states"))
        colors = {}
    for role, table in colors.items():
        if not isinstance(table, dict):
            problems.append(
                doc.problem(("colors", role), f"colors.{role} must map state names to colours")
            )
            continue
        for state, value in table.items():
            try:
                if not isinstance(value, str):
                    raise ValueError
                out["colors"].setdefault(role, {})[state] = to_hex(value)
            except ValueError:
                problems.append(
                    doc.problem(
                        ("colors", role, state),
                        f"{value!r} is not a colour; use a name ('orange'), a hex code "
                        "('#ff7f0e') or a grey level in quotes ('0.5')",
                    )
                )
    markers = data.get("markers", {})
    if not isinstance(markers, dict):
        problems.append(doc.problem(("markers",), "markers must map a role (or '*') to a shape"))
        markers = {}
    for role, value in markers.items():
        if value not in MARKERS:
            problems.append(
                doc.problem(
                    ("markers", role),
                    f"{value!r} is not a marker shape; use one of {', '.join(MARKERS)}",
                )
            )
        else:
            out["markers"][role] = value
    return out


def default_style() -> Style:
    """The paper's colours."""
    return Style(
        colors={r: dict(t) for r, t in DEFAULT_STYLE["colors"].items()},
        markers=dict(DEFAULT_STYLE["markers"]),
    )


def load_style(path: str | Path | None = None) -> Style:
    """The default style with the entries of a style file laid over it; SpecError if invalid."""
    style = default_style()
    if path is None:
        return style
    problems: list[Problem] = []
    user = _check(load_document(path, "style", ("colors", "markers")), problems)
    if problems:
        raise SpecError(problems)
    colors = style.colors
    for role, table in user["colors"].items():
        colors.setdefault(role, {}).update(table)
    return Style(colors=colors, markers={**style.markers, **user["markers"]})


__all__ = ["ANY_ROLE", "DEFAULT_STYLE", "MARKERS", "Style", "default_style", "load_style", "to_hex"]
