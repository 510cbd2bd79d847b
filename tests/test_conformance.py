"""The conformance checker: every registered behaviour and trigger passes, and defects are caught."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import BaseModel, ConfigDict, Field

from pushpull.behaviors import Behavior, BindError
from pushpull.spec.registry import default_registry
from pushpull.testing import ConformanceError, check_behavior, check_trigger, conformance_world
from pushpull.triggers import Trigger

ENTRIES = default_registry().entries()


def test_the_registry_loaded_without_problems():
    assert [str(p) for p in default_registry().problems] == []


@pytest.mark.parametrize("entry", ENTRIES, ids=[f"{e.kind}:{e.name}" for e in ENTRIES])
def test_every_registered_class_conforms(entry):
    check = check_behavior if entry.kind == "behavior" else check_trigger
    report = check(entry.obj)
    assert report.name == entry.name
    assert any(c.startswith("output and determinism") for c in report.checks)


# --- defects the checker must catch --------------------------------------------------------------
class P(BaseModel):
    model_config = ConfigDict(extra="forbid")
    k: float = Field(default=1.0, description="a gain")


def _behavior(call, **attrs) -> type:
    return type("Faulty", (Behavior,), {"name": "Faulty", "Params": P, "__call__": call, **attrs})


def _zeros(self, p):
    return np.zeros((p.pos.shape[0], self.n, 2))


def _raises(cls, *phrases, check=check_behavior, **kw):
    with pytest.raises(ConformanceError) as exc:
        check(cls, **kw)
    text = str(exc.value)
    for phrase in phrases:
        assert phrase in text, text
    return exc.value


def test_a_correct_behavior_passes_and_the_report_says_what_ran():
    report = check_behavior(_behavior(_zeros), {"k": 2.0}, batch=4, steps=3)
    assert (report.kind, report.batch, report.steps, report.examples) == (
        "behavior",
        4,
        3,
        [{"k": 2.0}],
    )
    assert report.checks == [
        "contract",
        "parameters",
        "output and determinism with params {'k': 2.0}",
    ]


def test_all_agents_instead_of_the_roles_agents_is_a_shape_error():
    _raises(
        _behavior(lambda self, p: np.zeros_like(p.pos)),
        "returned shape (6, 9, 2), expected (6, 6, 2)",
    )


def test_an_integer_array_is_a_dtype_error():
    _raises(
        _behavior(lambda self, p: np.zeros((p.pos.shape[0], self.n, 2), dtype=int)),
        "expected a float dtype",
    )


def test_dividing_by_a_zero_distance_is_caught():
    def toward_nearest(self, p):
        d = p.dist[:, self.agents] + np.eye(p.pos.shape[1])[self.agents] * 1e9
        j = d.argmin(axis=2)
        off = np.take_along_axis(p.offset[:, self.agents], j[..., None, None], axis=2)[:, :, 0]
        dist = np.take_along_axis(d, j[..., None], axis=2)
        with np.errstate(all="ignore"):
            return -off / dist  # robots on one spot: 0 / 0

    _raises(_behavior(toward_nearest), "returned NaN or infinite values")


def test_a_global_random_generator_is_caught():
    def noisy(self, p):
        return np.random.random((p.pos.shape[0], self.n, 2))

    _raises(_behavior(noisy), "two fresh instances on the same percepts disagree", "percepts.noise")


def test_mixing_trials_is_caught():
    def batch_mean(self, p):
        centre = p.pos.mean(axis=(0, 1))  # over every trial at once
        return np.broadcast_to(centre - p.pos[:, self.agents], (p.pos.shape[0], self.n, 2)).copy()

    _raises(_behavior(batch_mean), "depends on the other trials in the batch")


def test_hidden_state_must_be_declared():
    def reset(self, batch):
        self.total = np.zeros((batch, self.n, 2))

    def accumulate(self, p):
        self.total = self.total + p.noise[:, self.agents]
        return self.total

    _raises(_behavior(accumulate, reset=reset), "set stateful = True")
    check_behavior(_behavior(accumulate, reset=reset, stateful=True))


def test_a_reset_that_does_not_forget_is_caught():
    def init(self, params, world, agents):
        Behavior.__init__(self, params, world, agents)
        self.calls = 0

    def counting(self, p):
        self.calls += 1
        return np.full((p.pos.shape[0], self.n, 2), float(self.calls))

    _raises(_behavior(counting, __init__=init, stateful=True), "after reset() it does not repeat")


def test_writing_into_the_percepts_is_caught():
    def clamp(self, p):
        p.pos[:] = np.clip(p.pos, 0.0, 100.0)
        return np.zeros((p.pos.shape[0], self.n, 2))

    _raises(_behavior(clamp), "modified the percepts")


def test_contributes_false_must_mean_zeros():
    _raises(
        _behavior(
            lambda self, p: np.ones((p.pos.shape[0], self.n, 2)), contributes=lambda self: False
        ),
        "contributes() is False but it returned non-zero vectors",
    )


def test_parameters_must_forbid_extras_and_be_described():
    class Loose(BaseModel):
        k: float = 1.0

    _raises(_behavior(_zeros, Params=Loose), "extra='forbid'")

    class Undescribed(BaseModel):
        model_config = ConfigDict(extra="forbid")
        k: float = 1.0

    _raises(_behavior(_zeros, Params=Undescribed), "parameter 'k' has no description")


def test_required_parameters_without_examples_say_how_to_give_them():
    class Needs(BaseModel):
        model_config = ConfigDict(extra="forbid")
        radius: float = Field(gt=0, description="a radius")

    cls = _behavior(_zeros, Params=Needs)
    _raises(cls, "Params requires radius", "params={...}")
    _raises(cls, "do not validate", params={"radius": -1.0})
    check_behavior(cls, {"radius": 2.0})


def test_binding_to_a_missing_region_names_the_conformance_world():
    def init(self, params, world, agents):
        Behavior.__init__(self, params, world, agents)
        raise BindError("k", "the scenario has no region 'pen'")

    _raises(_behavior(_zeros, __init__=init), "no region 'pen'", "conformance_world()")


def test_a_behavior_may_be_checked_in_a_world_of_ones_own():
    world, states = conformance_world()
    world.roles = {"sheep": slice(0, 6), "dog": slice(6, 9)}
    report = check_behavior(_behavior(_zeros), role="dog", world=world, states=states)
    assert report.name == "Faulty"
    with pytest.raises(ValueError, match="no role 'mark'"):
        check_behavior(_behavior(_zeros), world=world, states=states)


def test_not_a_behavior_at_all():
    _raises(object, "not a subclass of pushpull.behaviors.Behavior")
    _raises(lambda p: p, "not a class")


# --- triggers -----------------------------------------------------------------------------------
def _trigger(call, **attrs) -> type:
    return type("FaultyT", (Trigger,), {"name": "faulty", "Params": P, "__call__": call, **attrs})


def test_a_correct_trigger_passes():
    report = check_trigger(_trigger(lambda self, p: p.time_in_state[:, self.agents] > 60))
    assert report.kind == "trigger"


def test_a_trigger_must_return_bools_of_the_roles_agents():
    _raises(
        _trigger(lambda self, p: (p.time_in_state[:, self.agents] > 60).astype(float)),
        "expected bool",
        check=check_trigger,
    )
    _raises(
        _trigger(lambda self, p: p.time_in_state > 60),
        "expected (6, 6)",
        check=check_trigger,
    )


def test_a_trigger_needs_a_label_and_valid_watches():
    ok = lambda self, p: p.time_in_state[:, self.agents] > 60  # noqa: E731
    _raises(_trigger(ok, describe=lambda self: ""), "describe() returned ''", check=check_trigger)
    _raises(
        _trigger(ok, watches=lambda self: [("wolf", "Hunt")]),
        "watches() names a role the world lacks",
        check=check_trigger,
    )


def test_pairs_beyond_the_radius_must_be_tested_for():
    def forgetful(self, p):
        near = p.pairs(self.agents, slice(0, p.pos.shape[1]), 5.0)
        return near.sum(near.visible.astype(float))  # no `dist <= 5` test: dense keeps them all

    def careful(self, p):
        near = p.pairs(self.agents, slice(0, p.pos.shape[1]), 5.0)
        return near.sum((near.visible & (near.dist <= 5.0)).astype(float))

    _raises(_behavior(forgetful), "differs between dense and KD-tree neighbour queries")
    check_behavior(_behavior(careful))
