"""The choices a diagram offers (formats, layouts, ...), light to import for the command line."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import networkx as nx

    from pushpull.views.diagram.geometry import Style

FORMATS = {
    ".svg": "svg",
    ".pdf": "pdf",
    ".png": "png",
    ".dot": "dot",
    ".gv": "dot",
    ".tex": "tex",
    ".mmd": "mmd",
}
LAYOUTS = ("layered", "circular")
DIRECTIONS = ("LR", "TB")
SHAPES = ("ellipse", "circle")


@dataclass(frozen=True)
class Options:
    """What to draw and how (the `--detail`, `--layout`, ... options of `pushpull ... diagram`)."""

    detail: bool = False  # list each state's behaviours and gains
    layout: str = "layered"  # layered | circular
    direction: str | None = None  # LR | TB (layered); default LR for a mission, TB for a team
    title: str | None = None
    grayscale: bool = False
    shape: str = "ellipse"  # ellipse | circle, for states without --detail
    font_size: float = 9.0  # state names; labels are 1 pt smaller
    font: str = "DejaVu Sans"
    dpi: int = 300  # PNG only
    colors: bool = False  # fill states in the robots' colours (pushpull.views.style), frame roles
    look: Any = None  # the pushpull.views.style.Style for `colors` (None: the default)

    def style(self) -> Style:
        from pushpull.views.diagram.geometry import Style

        return Style(
            font=self.font,
            size=self.font_size,
            label_size=self.font_size - 1.0,
            detail=self.detail,
            grayscale=self.grayscale,
            shape=self.shape,
        )

    def direction_for(self, g: nx.DiGraph) -> str:
        if self.direction is not None:
            return self.direction
        return "TB" if g.graph["kind"] == "team" else "LR"


def format_of(path: str | Path) -> str:
    """The format named by a file's suffix; ValueError naming the known ones otherwise."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        known = ", ".join(FORMATS)
        got = f"'{suffix}'" if suffix else "no suffix"
        raise ValueError(
            f"cannot tell the diagram format from {got}: give a file ending in {known}"
        )
    return FORMATS[suffix]
