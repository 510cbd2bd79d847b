"""Per-trial random streams: a trial's numbers depend only on the seed and its index."""

from __future__ import annotations

import numpy as np

#: The streams of a trial: where robots start, the behaviours' noise, the numbers drawn for
#: random triggers (`chance`), and who moves first under asynchronous updates, each
#: independent of the others.
PLACEMENT, NOISE, TRIGGERS, ORDER = 0, 1, 2, 3


def trial_seeds(seed: int, trials: list[int], seeds: list[int] | None) -> list[int]:
    """Each trial's own seed: `seeds`, one per trial, or `seed` for every trial when None."""
    out = [seed] * len(trials) if seeds is None else list(seeds)
    if len(out) != len(trials):
        raise ValueError(f"{len(out)} seeds for {len(trials)} trials")
    return out


def trial_rng(seed: int, trial: int, stream: int) -> np.random.Generator:
    """The generator of one stream (placement, noise, triggers or update order) of one trial."""
    return np.random.Generator(
        np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(trial, stream)))
    )


NOISE_BLOCK = 256  # steps of noise drawn at once per trial (does not change the numbers)
NOISE_FLOATS = 1 << 19  # ... but at most this many numbers at once (4 MiB)


class Streams:
    """A run's random numbers after placement: each trial's behaviour noise, its random
    triggers' draws and, under asynchronous updates, its turn order.

    Noise is drawn a block of steps at a time (`block` steps, fewer for big teams so that a
    block stays a few MiB); the numbers are those of drawing one step at a time.
    """

    def __init__(
        self, seeds: list[int], trials: list[int], n_agents: int, draws: int, turns: bool
    ) -> None:
        pairs = list(zip(seeds, trials, strict=True))
        self._noise_rngs = [trial_rng(s, t, NOISE) for s, t in pairs]
        # Random triggers draw from a stream of their own, so that they change no other number.
        self._draw_rngs = [trial_rng(s, t, TRIGGERS) for s, t in pairs] if draws else []
        self._order_rngs = [trial_rng(s, t, ORDER) for s, t in pairs] if turns else []
        self._draws = draws
        per_step = 2 * max(1, n_agents) * max(1, len(trials))
        self.block = max(1, min(NOISE_BLOCK, NOISE_FLOATS // per_step))
        #: The current block of noise, [block, B, N, 2] uniform numbers (a new array per block).
        self.noise = np.empty(0)
        self._uniform = np.empty(0)

    def noise_at(self, step: int, n: int) -> np.ndarray:
        """[B, N, 2] uniform numbers for the behaviours' noise at this step."""
        k = step % self.block
        if k == 0:
            self.noise = np.stack([g.random((self.block, n, 2)) for g in self._noise_rngs], axis=1)
        return self.noise[k]  # type: ignore[no-any-return]

    def uniform_at(self, step: int, n: int) -> np.ndarray | None:
        """[B, N, K] uniform numbers for the team's random triggers at this step (None if none)."""
        if not self._draw_rngs:
            return None
        k = step % self.block
        if k == 0:
            shape = (self.block, n, self._draws)
            self._uniform = np.stack([g.random(shape) for g in self._draw_rngs], axis=1)
        return self._uniform[k]  # type: ignore[no-any-return]

    def turn_order(self, n: int) -> np.ndarray:
        """[B, N] the order in which each trial's robots take their turns this step."""
        return np.stack([np.argsort(g.random(n), kind="stable") for g in self._order_rngs])
