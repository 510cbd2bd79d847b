"""The percepts of one step of one trial as Python values, for behaviours' scalar kernels.

A behaviour or trigger may give, beside its batched `__call__`, a `kernel(s)` that computes the
same numbers for one trial on Python floats (docs/plugins.md, "The scalar kernel"): for a few
robots that is several times cheaper than numpy's per-call cost. `s` is a `ScalarPercepts`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from pushpull.behaviors.base import noise_directions
from pushpull.runtime import neighbors
from pushpull.world import Percepts

if TYPE_CHECKING:
    from pushpull.world import World

#: One robot's vector, or one robot's direction: (x, y).
Vec = tuple[float, float]


class ScalarPercepts:
    """What the robots of one trial perceive at one step, as Python floats and lists.

    - `x[i]`, `y[i]`: robot i's position; `step`: the step; `world`: the World;
    - `state[i]`, `urging[i]`, `time_in_state[i]`: robot i's global state id, whether that
      state urges others, and the steps it has spent in it;
    - `geometry()`: (ox, oy, d, seen), lists of lists indexed [i][j]: the offset from j to i,
      its length, and whether i sees j (line of sight past the obstacles; never itself),
      the same numbers as `Percepts.offset`, `dist` and `visible`;
    - `directions[i]`, `noise[i]`: the unit vector (cos 2 pi u0, sin 2 pi u0) of robot i's noise
      this step and the noise pair (u0, u1) itself;
    - `percepts`: the batched `Percepts` of this step (B = 1), built on first use, for
      anything a kernel would rather compute with numpy.
    """

    def __init__(
        self,
        pos: np.ndarray,
        world: World,
        state: np.ndarray,
        urging: np.ndarray,
        time_in: np.ndarray,
        noise: np.ndarray,
        step: int,
        uniform: np.ndarray | None,
        sight: tuple[list, list],
        directions: Callable[[int], list[Vec]] | None = None,
    ):
        self.world, self.step = world, step
        self._pos, self._state, self._urging, self._time_in = pos, state, urging, time_in
        self._noise, self._uniform = noise, uniform
        self._slots, self._everyone = sight  # obstacles (centre, r squared, r); no one hidden
        self._directions_of = directions
        self.x: list[float] = pos[0, :, 0].tolist()
        self.y: list[float] = pos[0, :, 1].tolist()
        self.state: list[int] = state[0].tolist()
        self.urging: list[bool] = urging[0].tolist()
        self.time_in_state: list[int] = time_in[0].tolist()
        self._geometry: tuple[list, list, list, list] | None = None
        self._percepts: Percepts | None = None
        self._dirs: list[Vec] | None = None
        self._noise_list: list[list[float]] | None = None

    @property
    def percepts(self) -> Percepts:
        if self._percepts is None:
            self._percepts = Percepts(
                step=self.step,
                pos=self._pos,
                state=self._state,
                time_in_state=self._time_in,
                urging=self._urging,
                noise=self._noise,
                world=self.world,
                method="dense",
                uniform=self._uniform,
            )
        return self._percepts

    @property
    def noise(self) -> list[list[float]]:
        if self._noise_list is None:
            self._noise_list = self._noise[0].tolist()  # [u0, u1] per robot
        return self._noise_list  # type: ignore[return-value]

    @property
    def directions(self) -> list[Vec]:
        if self._dirs is None:
            if self._directions_of is not None:
                self._dirs = self._directions_of(self.step)
            else:
                self._dirs = noise_directions(self._noise)[0].tolist()
        return self._dirs  # type: ignore[return-value]

    def geometry(self) -> tuple[list, list, list, list]:
        """ox[i][j], oy[i][j] (from j to i), d[i][j] and whether i sees j, as in
        neighbors._components and neighbors._dense_sight."""
        if self._geometry is None:
            x, y = self.x, self.y
            n = len(x)
            parts = neighbors._components(self._pos)  # the numpy path's own (a few calls)
            ox, oy, d = (a[0].tolist() for a in parts)
            slots = self._slots
            if not slots:
                seen = self._everyone  # nobody hidden; never written to
            else:
                seen = [row.copy() for row in self._everyone]
                for cx, cy, r2, r in slots:
                    # As neighbors._dense_sight does for many pairs: a segment is at least
                    # (d_i + d_j - |ij|) / 2 from the centre, so pairs with that clearly above
                    # the radius are seen; only the others take the exact test.
                    dc = [
                        math.sqrt((xi - cx) * (xi - cx) + (yi - cy) * (yi - cy))
                        for xi, yi in zip(x, y, strict=True)
                    ]
                    slack = 1e-9 * (1.0 + abs(cx) + abs(cy) + r + max(dc))
                    top = 2.0 * r + slack
                    for i in range(n):
                        xi, yi, row, dci, di = x[i], y[i], seen[i], dc[i], d[i]
                        for j in range(n):
                            if not row[j] or (dci + dc[j]) - di[j] > top:
                                continue
                            sx, sy = -ox[i][j], -oy[i][j]
                            len2 = sx * sx + sy * sy
                            safe = len2 if len2 > 0 else 1.0
                            t = (sx * (cx - xi) + sy * (cy - yi)) / safe
                            t = min(max(t, 0.0), 1.0)
                            gx = (xi + t * sx) - cx
                            gy = (yi + t * sy) - cy
                            if not gx * gx + gy * gy > r2:
                                row[j] = False
            self._geometry = (ox, oy, d, seen)
        return self._geometry


def sight_of(world: World) -> tuple[list, list]:
    """The obstacles as (centre x, centre y, r squared, r) and the everyone-sees-everyone
    table that `ScalarPercepts.geometry` starts from (made once per run)."""
    obstacles = world.obstacles(1)
    slots = []
    for k in range(len(obstacles)):
        cx, cy, r, _ = obstacles.slot(k)
        slots.append((cx, cy, r * r, r))
    n = world.n_agents
    return slots, [[i != j for j in range(n)] for i in range(n)]
