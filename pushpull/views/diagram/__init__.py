"""Diagrams of missions and teams: FSA figures for papers, drawn from the YAML files.

    from pushpull.views.diagram import Options, mission_graph, write_diagram
    g = mission_graph(load_mission("missions/mark.yaml"))   # a networkx DiGraph
    write_diagram(g, "mark.pdf", Options(detail=True))      # .svg .pdf .png .dot .tex .mmd

The format follows the output file's suffix. SVG, PDF and PNG are drawn with matplotlib, TikZ
from the same geometry; DOT and Mermaid are left to Graphviz and Mermaid to lay out.
The names below are imported on first use, so that the command line starts quickly.
"""

from __future__ import annotations

import importlib
from typing import Any

_WHERE = {
    "Options": "options",
    "FORMATS": "options",
    "LAYOUTS": "options",
    "DIRECTIONS": "options",
    "format_of": "options",
    "mission_graph": "graph",
    "team_graph": "graph",
    "describe_trigger": "graph",
    "unbound_trigger": "graph",
    "draw": "api",
    "diagram_bytes": "api",
    "write_diagram": "api",
    "Drawing": "geometry",
    "Style": "geometry",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'pushpull.views.diagram' has no attribute '{name}'")
    return getattr(importlib.import_module(f"pushpull.views.diagram.{_WHERE[name]}"), name)
