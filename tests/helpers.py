"""Small worlds built by hand, for checking behaviours and triggers against hand-computed values."""

from __future__ import annotations

import numpy as np

from pushpull.world import Percepts, Region, World

# The terms of the paper's FollowShill assemblage, in file order (assemblages/follow_shill.yaml).
FOLLOW_SHILL_TERMS = ["FollowShill", "Repel(pusher)", "AvoidObstacle", "Repel(robots)", "Wander"]


def make_world(roles: dict[str, int], obstacles=(), regions=None, attributes=None) -> World:
    """A 100 m x 100 m world with the given role sizes (in order) and circular obstacles."""
    slices, start = {}, 0
    for name, count in roles.items():
        slices[name] = slice(start, start + count)
        start += count
    regions = regions or {"start": ((10.0, 50.0), 10.0), "goal": ((90.0, 50.0), 10.0)}
    return World(
        bounds=(0.0, 0.0, 100.0, 100.0),
        regions={k: Region(np.array(c, float), r) for k, (c, r) in regions.items()},
        obstacle_centers=np.array([c for c, _ in obstacles], float).reshape(-1, 2),
        obstacle_radii=np.array([r for _, r in obstacles], float),
        roles=slices,
        attributes={k: np.asarray(v, float) for k, v in (attributes or {}).items()},
    )


def percepts(world: World, points, **kw) -> Percepts:
    """Percepts for one trial with agents at `points` (a list of (x, y))."""
    return Percepts.sense(np.asarray(points, float)[None], world, **kw)
