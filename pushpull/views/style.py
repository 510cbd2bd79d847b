"""How robots look in every view (replay page, GIF/MP4, trace figures, trajectories.png, the
FSA diagrams): one rule, colour by role and shade by state.

Each role has a colour (pusher blue, shill brown, mark green); its states are shades of it, from
a light tint for the mission's first state to the role's full colour for its last, so a robot's
hue says what it is and its shade what it is doing, and its marker shape (mark circle, shill
diamond, pusher square) tells roles apart in grey print too. A style file (YAML, the shape of
`DEFAULT_STYLE`) can set a role's colour, a single state's exact colour, or a marker; roles
without a colour get one of their own from `FALLBACK_COLORS`.
"""

from __future__ import annotations

import colorsys
import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from pushpull.errors import Problem, SpecError, did_you_mean
from pushpull.spec.yamlio import Located, load_document

ANY_ROLE = "*"

# The marker shapes every renderer can draw: circle, square, diamond, triangles up and down.
MARKERS = ("o", "s", "D", "^", "v")

DEFAULT_STYLE: dict[str, Any] = {
    "roles": {"pusher": "#1f77b4", "shill": "#8b4513", "mark": "#2ca02c"},
    "colors": {},
    "markers": {ANY_ROLE: "o", "mark": "o", "shill": "D", "pusher": "s"},
}
LIGHTEST = 0.55  # the first state's share of white mixed into the role's colour

# Colours handed to roles that the table does not name, in this order (then derived by hue).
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


_Draw = TypeVar("_Draw", bound=Callable[..., Any])


def plain_text(draw: _Draw) -> _Draw:
    """Run a figure-drawing function with matplotlib's mathtext and TeX off, so that every name
    it draws (text from users' files) is drawn as the text it is: `$x^$` is not parsed, and a
    user's matplotlibrc cannot turn names into LaTeX. Each text keeps the setting it was made
    with, so a figure returned and saved later draws the same."""

    @functools.wraps(draw)
    def plain(*args: Any, **kwargs: Any) -> Any:
        import matplotlib as mpl

        with mpl.rc_context({"text.parse_math": False, "text.usetex": False}):
            return draw(*args, **kwargs)

    return plain  # type: ignore[return-value]


def to_hex(color: str) -> str:
    """A matplotlib colour (name, '#rrggbb', 'C0', '0.5' grey) as '#rrggbb'; ValueError if not."""
    from matplotlib.colors import to_hex as _to_hex

    return _to_hex(color, keep_alpha=False)


def shade(color: str, k: int, n: int) -> str:
    """State k of n of a role coloured `color`: a tint (white mixed in) fading to the colour."""
    from matplotlib.colors import to_rgb

    white = LIGHTEST * (1 - k / (n - 1)) if n > 1 else 0.0
    r, g, b = (c + (1 - c) * white for c in to_rgb(color))
    return f"#{round(r * 255):02x}{round(g * 255):02x}{round(b * 255):02x}"


@dataclass(frozen=True)
class Style:
    """Colours by role (states shaded), exact colours by (role, state), markers by role.

    `ANY_ROLE` entries of `colors` and `markers` apply to all roles.
    """

    colors: dict[str, dict[str, str]] = field(default_factory=dict)
    markers: dict[str, str] = field(default_factory=dict)
    roles: dict[str, str] = field(default_factory=dict)

    def color(self, role: str, state: str) -> str | None:
        """The table's exact colour for a role's state, or None when no entry names it."""
        for key in (role, ANY_ROLE):
            if state in self.colors.get(key, {}):
                return self.colors[key][state]
        return None

    def marker(self, role: str) -> str:
        """The marker shape of a role's robots."""
        return self.markers.get(role, self.markers.get(ANY_ROLE, "o"))

    def role_colors(self, roles: list[str]) -> dict[str, str]:
        """Each role's colour: the table's, or one not used by another role."""
        used = set(self.roles.values())
        spare = (c for c in _fallback_colors() if c not in used)
        return {r: self.roles[r] if r in self.roles else next(spare) for r in roles}

    def palette(self, states: dict[str, list[str]]) -> dict[str, dict[str, str]]:
        """A colour for every state of every role (role -> state -> '#rrggbb').

        A state's colour is its exact entry in `colors`, if any; otherwise its shade of the
        role's colour, by its place in the mission (first lightest, last the full colour).
        """
        base = self.role_colors(list(states))
        return {
            role: {
                s: self.color(role, s) or shade(base[role], k, len(names))
                for k, s in enumerate(names)
            }
            for role, names in states.items()
        }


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
        problems.append(
            doc.problem((), "a style file must be a mapping with roles, colors and markers")
        )
        return {}
    out: dict[str, Any] = {"roles": {}, "colors": {}, "markers": {}}
    for key in data:
        if key not in out:
            problems.append(
                doc.problem((key,), f"unknown key '{key}'{did_you_mean(key, out)}", key=True)
            )
    roles = data.get("roles", {})
    if not isinstance(roles, dict):
        problems.append(doc.problem(("roles",), "roles must map a role to its colour"))
        roles = {}
    for role, value in roles.items():
        try:
            if not isinstance(value, str):
                raise ValueError
            out["roles"][role] = to_hex(value)
        except ValueError:
            problems.append(doc.problem(("roles", role), _not_a_colour(value)))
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
                problems.append(doc.problem(("colors", role, state), _not_a_colour(value)))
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


def _not_a_colour(value: Any) -> str:
    return (
        f"{value!r} is not a colour; use a name ('orange'), a hex code ('#ff7f0e') or a grey "
        "level in quotes ('0.5')"
    )


def default_style() -> Style:
    """The default look: pusher blue, shill brown, mark green, states as shades."""
    return Style(
        colors={r: dict(t) for r, t in DEFAULT_STYLE["colors"].items()},
        markers=dict(DEFAULT_STYLE["markers"]),
        roles=dict(DEFAULT_STYLE["roles"]),
    )


def load_style(path: str | Path | None = None) -> Style:
    """The default style with the entries of a style file laid over it; SpecError if invalid."""
    style = default_style()
    if path is None:
        return style
    problems: list[Problem] = []
    user = _check(load_document(path, "style", ("roles", "colors", "markers")), problems)
    if problems:
        raise SpecError(problems)
    colors = style.colors
    for role, table in user["colors"].items():
        colors.setdefault(role, {}).update(table)
    return Style(
        colors=colors,
        markers={**style.markers, **user["markers"]},
        roles={**style.roles, **user["roles"]},
    )


__all__ = [
    "ANY_ROLE",
    "DEFAULT_STYLE",
    "MARKERS",
    "Style",
    "default_style",
    "load_style",
    "shade",
    "to_hex",
]
