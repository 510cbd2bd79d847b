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
