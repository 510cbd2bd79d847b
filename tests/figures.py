"""Reading drawn SVG figures back in tests: their words and the shapes of their parts."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

SVG = "{http://www.w3.org/2000/svg}"


def svg_figure(data: bytes) -> tuple[list[str], list[tuple[str, tuple[float, ...]]]]:
    """The words of an SVG figure, and each named part (state, transition, link, arrowhead)
    with the coordinates of its outline to 0.1 pt: two figures with equal results show the
    same drawing, whatever the file's formatting."""
    root = ET.fromstring(data)
    texts = [t.text or "" for t in root.iter(f"{SVG}text")]
    parts = []
    for g in root.iter(f"{SVG}g"):
        gid = g.get("id") or ""
        if not re.match(r"(state|transition|enter|watch|initial):", gid):
            continue
        for path in g.iter(f"{SVG}path"):
            nums = re.findall(r"-?\d+(?:\.\d+)?(?:e-?\d+)?", path.get("d", ""))
            parts.append((gid, tuple(round(float(x), 1) for x in nums)))
    return texts, parts
