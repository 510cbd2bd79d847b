"""Same seed, same numbers; a trial's result does not depend on the batch it ran in."""

from __future__ import annotations

import numpy as np
import pytest

from pushpull.targets.simulate import scenario_with_mission, simulate


def _scenario(root, obstacle=False):
    sc = scenario_with_mission(root / "missions/mark.yaml", None)
    if obstacle:
        # The small obstacle of the paper, so that line of sight and avoidance take part.
        from pushpull.spec.models import Circle

        sc.spec.obstacles = [Circle(center=[140.0, 40.0], radius=3.0)]
    return sc


def test_same_seed_gives_identical_traces(root):
    sc = _scenario(root)
    _, a = simulate(sc, seed=7, trials=2, steps=300, record=True)
    _, b = simulate(sc, seed=7, trials=2, steps=300, record=True)
    assert np.array_equal(a.trace_pos, b.trace_pos)
    assert np.array_equal(a.trace_state, b.trace_state)
    _, c = simulate(sc, seed=8, trials=2, steps=300, record=True)
    assert not np.array_equal(a.trace_pos, c.trace_pos)


def test_a_trial_is_bit_identical_whatever_its_batch(root):
    sc = _scenario(root, obstacle=True)
    _, alone = simulate(sc, seed=3, trials=[5], steps=1500, record=True)
    _, batch = simulate(sc, seed=3, trials=[0, 1, 2, 3, 4, 5, 6], steps=1500, record=True)
    _, other = simulate(sc, seed=3, trials=[9, 5], steps=1500, record=True)
    n = alone.trace_pos.shape[0]
    assert np.array_equal(alone.trace_pos[:, 0], batch.trace_pos[:n, 5])
    assert np.array_equal(alone.trace_pos[:, 0], other.trace_pos[:n, 1])
    assert np.array_equal(alone.trace_state[:, 0], batch.trace_state[:n, 5])
    assert alone.steps_run[0] == batch.steps_run[5] == other.steps_run[1]
    assert alone.all_in_step[0] == batch.all_in_step[5]
    assert np.array_equal(alone.occupancy[0], batch.occupancy[5])


def test_a_stopped_trial_stays_put_while_others_run(root):
    sc = _scenario(root)
    _, r = simulate(sc, seed=1, trials=6, steps=2000, record=True)
    first = int(r.steps_run.min())
    b = int(r.steps_run.argmin())
    assert first < r.steps_run.max()
    assert np.array_equal(r.trace_pos[first, b], r.trace_pos[-1, b])


def test_each_trial_has_one_seed():
    from pushpull.runtime.seeding import trial_seeds

    assert trial_seeds(7, [0, 1, 2], None) == [7, 7, 7]
    assert trial_seeds(7, [0, 1], [3, 4]) == [3, 4]
    with pytest.raises(ValueError, match="1 seeds for 2 trials"):
        trial_seeds(7, [0, 1], [3])
