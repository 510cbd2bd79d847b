"""Checks that a scenario's world can be run: values a schema accepts but a run cannot use.

Two layers. `check_numbers` bounds every number of a mission, assemblage or scenario document
(after an experiment's settings are applied): finite, and at most `MAX_MAGNITUDE` in size, so
that no sum of gains, squared distance or figure size overflows. `check_world` knows the
world: regions and start points inside the arena, obstacles that leave the arena, the start
and the measured region free and reachable from one another, speeds and radii that fit the
arena. Each problem is located at the scenario line that causes it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from pushpull.errors import Problem
from pushpull.spec.yamlio import Located

#: The largest size of any number in a mission, assemblage or scenario (metres, gains, ...):
#: a billion, far past any arena or gain that means something, far below overflow.
MAX_MAGNITUDE = 1e9
#: The largest arena side (m) and the most a side may exceed the other (their ratio).
MAX_ARENA = 1e6
MAX_ASPECT = 1e4
#: Cells along each side of the grid on which reachability is checked.
GRID = 160


def _numbers(data: Any, path: tuple = ()) -> Iterator[tuple[tuple, float]]:
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _numbers(v, (*path, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from _numbers(v, (*path, i))
    elif isinstance(data, float | int) and not isinstance(data, bool):
        yield path, data


def check_numbers(doc: Located) -> list[Problem]:
    """Every number of `doc` finite and at most `MAX_MAGNITUDE` in size, else a problem there."""
    out = []
    for path, value in _numbers(doc.data):
        where = ".".join(str(p) for p in path) or "(top level)"
        if isinstance(value, float) and math.isnan(value):
            out.append(doc.problem(path, f"{where}: not a number (.nan); give a number"))
        elif not abs(value) <= MAX_MAGNITUDE:
            out.append(
                doc.problem(
                    path,
                    f"{where}: {value:.3g} is too large; numbers here are at most "
                    f"{MAX_MAGNITUDE:.0e} in size",
                )
            )
    return out


def _inside(point, bounds) -> bool:
    x0, y0, x1, y1 = bounds
    return x0 <= point[0] <= x1 and y0 <= point[1] <= y1


def check_world(spec, doc: Located) -> list[Problem]:
    """The problems of a validated `ScenarioSpec` (written in `doc`) that a run would hit."""
    out: list[Problem] = []
    a = spec.arena
    x0, y0 = a.origin
    bounds = (x0, y0, x0 + a.width, y0 + a.height)
    if max(a.width, a.height) > MAX_ARENA:
        out.append(doc.problem(("arena",), f"the arena is at most {MAX_ARENA:.0e} m on a side"))
        return out
    if max(a.width, a.height) > MAX_ASPECT * min(a.width, a.height):
        out.append(
            doc.problem(
                ("arena",), f"one side of the arena is more than {MAX_ASPECT:.0f} times the other"
            )
        )
        return out
    diagonal = math.hypot(a.width, a.height)
    for name, c in spec.regions.items():
        if not _inside(c.center, bounds):
            out.append(
                doc.problem(
                    ("regions", name, "center"),
                    f"region '{name}' has its centre {_pt(c.center)} outside the arena "
                    f"{_box(bounds)}",
                )
            )
    for i, o in enumerate(spec.obstacles):
        corners = [(bounds[0], bounds[1]), (bounds[0], bounds[3]), (bounds[2], bounds[1])]
        corners.append((bounds[2], bounds[3]))
        if all(math.dist(o.center, p) <= o.radius for p in corners):
            out.append(
                doc.problem(("obstacles", i), f"obstacle {i} covers the whole arena {_box(bounds)}")
            )
            return out
    for role, rs in spec.team.items():
        at = rs.placement.at
        for k, p in enumerate(at or []):
            if not _inside(p, bounds):
                out.append(
                    doc.problem(
                        ("team", role, "placement", "at", k),
                        f"start point {_pt(p)} of role '{role}' is outside the arena {_box(bounds)}",
                    )
                )
            for i, o in enumerate(spec.obstacles):
                if math.dist(o.center, p) < o.radius:
                    out.append(
                        doc.problem(
                            ("team", role, "placement", "at", k),
                            f"start point {_pt(p)} of role '{role}' is inside obstacle {i}",
                        )
                    )
        if rs.placement.jitter > diagonal:
            out.append(
                doc.problem(
                    ("team", role, "placement", "jitter"),
                    f"jitter {rs.placement.jitter:g} m is larger than the arena",
                )
            )
    if spec.motion.max_speed > diagonal:
        out.append(
            doc.problem(
                ("motion", "max_speed"),
                f"max_speed {spec.motion.max_speed:g} m a step crosses the whole arena in one step",
            )
        )
    return out + _reachability(spec, doc, bounds)


def _reachability(spec, doc: Located, bounds) -> list[Problem]:
    """The regions robots start in and the measured region: free of obstacles and connected."""
    named = {rs.placement.uniform_in for rs in spec.team.values()} | {spec.measure.region}
    used = [r for r in named if r in spec.regions]
    if not used:
        return []
    free, cell_of = _free_grid(spec, bounds)
    out = []
    components = _components(free)
    seen: dict[int, str] = {}
    for name in sorted(used):
        c = spec.regions[name]
        cells = cell_of(c.center, c.radius)
        labels = {int(components[j, i]) for i, j in cells if free[j, i]}
        if not labels:
            out.append(
                doc.problem(
                    ("regions", name),
                    f"region '{name}' lies wholly inside obstacles or outside the arena: no robot "
                    "could be in it",
                    key=True,
                )
            )
            continue
        seen[max(labels, key=lambda k: int((components == k).sum()))] = name
    if len(seen) > 1:
        names = sorted(seen.values())
        out.append(
            doc.problem(
                ("obstacles",),
                "the obstacles cut the arena into parts: regions "
                + ", ".join(f"'{n}'" for n in names)
                + " cannot be reached from one another",
                key=True,
            )
        )
    return out


def _free_grid(spec, bounds):
    x0, y0, x1, y1 = bounds
    nx_ = ny = GRID
    xs = x0 + (np.arange(nx_) + 0.5) * (x1 - x0) / nx_
    ys = y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny
    gx, gy = np.meshgrid(xs, ys)
    free = np.ones((ny, nx_), dtype=bool)
    for o in spec.obstacles:
        free &= (gx - o.center[0]) ** 2 + (gy - o.center[1]) ** 2 >= o.radius**2

    def cell_of(center, radius):
        inside = (gx - center[0]) ** 2 + (gy - center[1]) ** 2 <= radius**2
        cells = [(int(i), int(j)) for j, i in zip(*np.nonzero(inside), strict=True)]
        if not cells:  # a region smaller than a cell: the cell holding its centre
            i = int(np.clip((center[0] - x0) / (x1 - x0) * nx_, 0, nx_ - 1))
            j = int(np.clip((center[1] - y0) / (y1 - y0) * ny, 0, ny - 1))
            cells = [(i, j)]
        return cells

    return free, cell_of


def _components(free: np.ndarray) -> np.ndarray:
    if free.all():  # no obstacle: one part (and no scipy to import for validating it)
        return free.astype(int)
    from scipy.ndimage import label

    labels, _ = label(free)
    return labels


def _pt(p) -> str:
    return f"({p[0]:g}, {p[1]:g})"


def _box(b) -> str:
    return f"x {b[0]:g} to {b[2]:g}, y {b[1]:g} to {b[3]:g}"


__all__ = ["MAX_MAGNITUDE", "check_numbers", "check_world"]
