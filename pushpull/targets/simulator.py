"""The simulator target: a 2-D world of point robots, batched over trials."""

from __future__ import annotations

import numpy as np

from pushpull.runtime.seeding import PLACEMENT, trial_rng, trial_seeds
from pushpull.spec.models import ScenarioSpec
from pushpull.world import World


def place(spec: ScenarioSpec, world: World, rng: np.random.Generator) -> np.ndarray:
    """[N, 2] start positions of one trial, drawn role by role in team order."""
    out = np.zeros((world.n_agents, 2))
    for role, rs in spec.team.items():
        sl = world.roles[role]
        pl = rs.placement
        if pl.uniform_in is not None:
            region = world.regions[pl.uniform_in]
            u = rng.random((rs.count, 2))
            r = region.radius * np.sqrt(u[:, 0])
            a = 2 * np.pi * u[:, 1]
            out[sl] = region.center + np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
        else:
            pts = np.broadcast_to(np.asarray(pl.at, float), (rs.count, 2))
            out[sl] = pts + rng.uniform(-pl.jitter, pl.jitter, (rs.count, 2))
    return out


class Simulator:
    """Integrates velocities; arena walls stop robots and robots cannot enter obstacles."""

    def __init__(
        self,
        spec: ScenarioSpec,
        world: World,
        seed: int,
        trials: list[int],
        seeds: list[int] | None = None,
    ):
        """`seeds`: each trial's own seed (default: `seed` for every trial)."""
        self.spec = spec
        self.world = world
        self.seed = seed
        self.trials = list(trials)
        self.seeds = trial_seeds(seed, self.trials, seeds)
        self.batch = len(self.trials)
        self.pos = np.zeros((self.batch, world.n_agents, 2))

    def reset(self) -> None:
        for b, (seed, trial) in enumerate(zip(self.seeds, self.trials, strict=True)):
            self.pos[b] = place(self.spec, self.world, trial_rng(seed, trial, PLACEMENT))
        self._constrain(self.pos)

    def sense(self) -> np.ndarray:
        return self.pos

    def act(self, velocity: np.ndarray, active: np.ndarray) -> None:
        new = self.pos + velocity
        self._constrain(new)
        everyone = active[0] if len(active) == 1 else np.logical_and.reduce(active)
        self.pos = new if everyone else np.where(active[:, None, None], new, self.pos)

    def _constrain(self, pos: np.ndarray) -> None:
        self._walls(pos)
        obstacles = self.world.obstacles(pos.shape[0])
        for k in range(len(obstacles)):
            _, _, r, present = obstacles.slot(k, (1,))
            c = obstacles.center(k)
            rel = pos - c
            d = np.sqrt(rel[..., 0] ** 2 + rel[..., 1] ** 2)
            inside = d < r if present is True else (d < r) & present
            if inside.any():
                # Push the robot out radially to the surface; at the exact centre, push along +x.
                scale = np.where(d > 0, r / np.where(d > 0, d, 1.0), 0.0)
                out = c + rel * scale[..., None]
                out[..., 0] = np.where(inside & (d == 0), c[..., 0] + r, out[..., 0])
                pos[inside] = out[inside]
        # An obstacle that reaches past a wall pushes robots through it: the walls win.
        if len(obstacles):
            self._walls(pos)

    def _walls(self, pos: np.ndarray) -> None:
        xmin, ymin, xmax, ymax = self.world.bounds
        x, y = pos[..., 0], pos[..., 1]  # clipped in place (np.clip costs more at these sizes)
        np.minimum(np.maximum(x, xmin, out=x), xmax, out=x)
        np.minimum(np.maximum(y, ymin, out=y), ymax, out=y)
