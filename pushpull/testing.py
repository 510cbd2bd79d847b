"""Conformance checks for behaviour and trigger classes, for plugin authors and for pushpull's tests.

`check_behavior(cls)` and `check_trigger(cls)` bind the class in a small standard world (see
`conformance_world`) and call it over a batch of trials and a few steps of percepts drawn from a
fixed random stream. They check what the runtime relies on:

- the class contract: a subclass of `Behavior` / `Trigger` with a `name`, a `Params` declaration
  that forbids unknown fields and describes each field, and a `__call__`;
- the parameters: each example validates (strictly, as mission files are read), an unknown
  field is rejected, and the JSON Schema can be generated;
- the output: an ndarray of shape [B, n, 2] and a float dtype (behaviours) or [B, n] bool
  (triggers), finite, for scattered, crowded and coincident robots;
- determinism: a fresh instance on the same percepts gives the same numbers bit for bit, `reset`
  really forgets, and a trial's output does not depend on the other trials in the batch or their
  order (randomness must come from `percepts.noise`, never from a global generator); the
  output is the same with dense and with KD-tree neighbour queries (`percepts.pairs`);
- honesty about state: a behaviour whose output depends on earlier calls sets `stateful = True`,
  and one whose `contributes()` is False returns only zeros; percepts are never modified.

Each check that fails is listed in one `ConformanceError`; on success a `CheckReport` says what
was checked.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import ValidationError

from pushpull.behaviors import (
    AvoidObstacle,
    FollowShill,
    GoToGoal,
    Pursue,
    Repel,
    StayNear,
    SwirlObstacle,
    Wander,
)
from pushpull.behaviors.base import Behavior, has_kernel
from pushpull.errors import PushpullError
from pushpull.runtime.scalarpercepts import ScalarPercepts, sight_of
from pushpull.spec.parammodels import from_model, params_model
from pushpull.spec.registry import contract_problems
from pushpull.triggers import (
    After,
    AllInRegion,
    Chance,
    CountInRegion,
    Far,
    InRegion,
    MovedLess,
    Near,
    NearObstacle,
    RoleAbsent,
    RoleState,
    StateTable,
    Trigger,
    Urged,
)
from pushpull.world import Percepts, Region, World

#: Example parameters of the built-ins (the paper's values, Appendix II), used when a class
#: sets no `examples` of its own.
BUILTIN_EXAMPLES: dict[type, list[dict[str, Any]]] = {
    Pursue: [
        {"distance": 6.0, "view": 15.0, "role": "mark", "goal": "goal"},
        {"distance": 6.0, "role": "mark", "ignore_in": "goal"},
    ],
    Repel: [{"sphere": 2.0}, {"sphere": 10.0, "roles": ["pusher"]}],
    AvoidObstacle: [{"sphere": 6.0, "margin": 0.5}, {"sphere": 12.0, "measured_from": "center"}],
    SwirlObstacle: [{"sphere": 6.0, "margin": 0.5}],
    StayNear: [{"anchors": ["start", "goal"], "radius": 10.0}],
    FollowShill: [{"sphere": 10.0, "role": "shill"}],
    GoToGoal: [{"goal": "goal"}],
    Wander: [{"persistence": 1.0}, {"persistence": 5.0}, {"persistence": 10, "hold": "fixed"}],
    Urged: [{"threshold_from": "threshold"}, {"threshold": 1, "range": 10.0}],
    RoleState: [{"role": "pusher", "states": ["PushToGoal"]}],
    RoleAbsent: [{"role": "pusher"}],
    After: [{"steps": 50}],
    InRegion: [{"region": "goal"}],
    AllInRegion: [{"role": "mark", "region": "goal"}],
    Near: [{"role": "shill", "range": 15.0}, {"role": "mark", "range": 5.0, "count": 2}],
    Far: [{"role": "pusher", "range": 10.0}],
    CountInRegion: [
        {"role": "mark", "region": "goal", "at_least": 2},
        {"role": "mark", "region": "start", "at_most": 1, "seen": True},
    ],
    NearObstacle: [{"range": 4.0}],
    MovedLess: [{"distance": 1.0, "steps": 2}],
    Chance: [{"p": 0.3}],
}

#: Uniform numbers per robot per step in the conformance percepts (for random triggers).
CONFORMANCE_DRAWS = 4

#: The states of each role in the conformance world (those of the paper's missions).
CONFORMANCE_STATES: dict[str, list[str]] = {
    "mark": ["AnchoredWander", "FollowShill"],
    "shill": ["AnchoredWander", "GoToGoal"],
    "pusher": ["Pause", "PushToGoal", "Done"],
}


class ConformanceError(PushpullError, AssertionError):
    """A behaviour or trigger class breaks the contract; `failures` lists every check that failed."""

    exit_code = 1

    def __init__(self, what: str, failures: list[str]):
        self.failures = failures
        lines = "\n".join(f"  - {f}" for f in failures)
        super().__init__(f"{what} fails {len(failures)} conformance check(s):\n{lines}")


@dataclass
class CheckReport:
    """What a successful check covered."""

    name: str
    kind: str
    examples: list[dict[str, Any]]
    batch: int
    steps: int
    checks: list[str] = field(default_factory=list)


def conformance_world(
    marks: int = 6, shills: int = 2, pushers: int = 1
) -> tuple[World, StateTable]:
    """The world classes are checked in: the paper's arena and regions, one obstacle, 3 roles.

    240 m x 60 m; regions `start` (20, 40) and `goal` (220, 40), radius 10 m; an obstacle of
    radius 3 m at (140, 40); roles `mark` (6 robots), `shill` (2), `pusher` (1), with the
    states of `CONFORMANCE_STATES`; the attribute `threshold` (1 for the first half of the
    marks, 2 for the rest). A crowd of 80 marks is used to compare neighbour query methods.
    """
    n = marks + shills + pushers
    roles = {
        "mark": slice(0, marks),
        "shill": slice(marks, marks + shills),
        "pusher": slice(marks + shills, n),
    }
    threshold = np.full(n, np.nan)
    threshold[0:marks] = np.where(np.arange(marks) < marks // 2, 1.0, 2.0)
    world = World(
        bounds=(0.0, 0.0, 240.0, 60.0),
        regions={
            "start": Region(np.array([20.0, 40.0]), 10.0),
            "goal": Region(np.array([220.0, 40.0]), 10.0),
        },
        obstacle_centers=np.array([[140.0, 40.0]]),
        obstacle_radii=np.array([3.0]),
        roles=roles,
        attributes={"threshold": threshold},
    )
    ids, k = {}, 0
    for role, states in CONFORMANCE_STATES.items():
        ids[role] = {s: k + i for i, s in enumerate(states)}
        k += len(states)
    return world, StateTable(ids)


def _trial_stream(seed: int, trial: int) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(trial, 99))))


def _scene(world: World, states: StateTable, rng: np.random.Generator, trial: int) -> dict:
    """One trial's raw percept inputs: scattered (trial % 3 == 0), crowded, or coincident."""
    n = world.n_agents
    xmin, ymin, xmax, ymax = world.bounds
    kind = trial % 3
    if kind == 0:
        pos = rng.uniform([xmin, ymin], [xmax, ymax], (n, 2))
    elif kind == 1:
        pos = np.array([20.0, 40.0]) + rng.normal(0.0, 4.0, (n, 2))
        pos[rng.integers(0, n)] = pos[rng.integers(0, n)]  # two robots on one spot
    else:
        pos = np.broadcast_to(world.regions["goal"].center, (n, 2)).copy()
    state = np.zeros(n, dtype=np.int64)
    for role, sl in world.roles.items():
        choices = np.array(list(states.ids.get(role, {0: 0}).values()))
        state[sl] = rng.choice(choices, sl.stop - sl.start)
    return {
        "pos": pos,
        "state": state,
        "time_in_state": rng.integers(0, 120, n),
        "urging": rng.random(n) < 0.5,
        "noise": rng.random((n, 2)),
        "uniform": rng.random((n, CONFORMANCE_DRAWS)),
    }


def _percepts(
    world: World, scenes: list[list[dict]], trials: list[int], method: str = "dense"
) -> list[Percepts]:
    """Percepts of the given trials, step by step (scenes[trial][step])."""
    out = []
    for step in range(len(scenes[0])):
        rows = [scenes[t][step] for t in trials]
        stack = {k: np.stack([r[k] for r in rows]) for k in rows[0]}
        out.append(
            Percepts.sense(
                stack["pos"],
                world,
                state=stack["state"],
                urging=stack["urging"],
                time_in_state=stack["time_in_state"],
                noise=stack["noise"],
                step=step,
                method=method,
                uniform=stack["uniform"],
            )
        )
    return out


_FIELDS = (
    "pos",
    "offset",
    "dist",
    "visible",
    "state",
    "time_in_state",
    "urging",
    "noise",
    "uniform",
)


def _snapshot(p: Percepts) -> list[np.ndarray]:
    return [getattr(p, f).copy() for f in _FIELDS]


def _examples(cls: type, params) -> list[dict[str, Any]]:
    if params is not None:
        return [params] if isinstance(params, dict) else list(params)
    own = cls.__dict__.get("examples", getattr(cls, "examples", None))
    if own:
        return [dict(e) for e in own]
    return [dict(e) for e in BUILTIN_EXAMPLES.get(cls, [{}])]


def _check_params(
    cls: type[Behavior[Any]] | type[Trigger[Any]], examples: list[dict], failures: list[str]
) -> list[tuple[dict, Any]]:
    declared: type = cls.Params  # as a plain type: mypy finds type[Any] not Hashable
    model = params_model(declared)
    for fname, info in model.model_fields.items():
        if not info.description:
            failures.append(
                f"parameter '{fname}' has no description: write param(..., description='...') "
                "(shown by `pushpull behaviors show` and in the JSON Schema)"
            )
    try:
        model.model_json_schema()
    except Exception as exc:
        failures.append(f"the JSON Schema of Params cannot be generated: {exc}")
    validated = []
    for ex in examples:
        try:
            validated.append((ex, from_model(declared, model.model_validate(ex, strict=True))))
        except ValidationError as exc:
            required = [n for n, f in model.model_fields.items() if f.is_required()]
            hint = ""
            if not ex and required:
                hint = (
                    f"; Params requires {', '.join(required)}: pass example parameters, "
                    f"check(cls, params={{...}}), or set `examples = [{{...}}]` on the class"
                )
            failures.append(f"example parameters {ex!r} do not validate: {_short(exc)}{hint}")
            continue
        try:
            model.model_validate({**ex, "no_such_parameter__": 1}, strict=True)
        except ValidationError:
            pass
        else:
            failures.append("an unknown parameter was accepted: Params must forbid extra fields")
    return validated


def _short(exc: ValidationError) -> str:
    return "; ".join(
        f"{'.'.join(str(p) for p in e['loc']) or '(top)'}: {e['msg']}" for e in exc.errors()
    )


def _call(fn: Callable, what: str, failures: list[str]):
    try:
        return fn(), True
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # a class under test calling sys.exit fails, not pytest
        tb = traceback.extract_tb(exc.__traceback__)[-1]
        failures.append(f"{what} raised {type(exc).__name__}: {exc} (at {tb.filename}:{tb.lineno})")
        return None, False


def _run_checks(
    kind: str,
    cls: type,
    params,
    role: str,
    batch: int,
    steps: int,
    seed: int,
    world: World | None,
    states: StateTable | None,
) -> CheckReport:
    what = f"{kind} {getattr(cls, '__qualname__', cls)!r}"
    failures = contract_problems(kind, cls)
    if failures:
        raise ConformanceError(what, failures)
    assert issubclass(cls, (Behavior, Trigger))  # what contract_problems has just checked
    what = f"{kind} '{cls.name}' ({cls.__module__}.{cls.__qualname__})"
    own_world = world is not None
    if world is None or states is None:
        w0, s0 = conformance_world()
        world, states = world or w0, states or s0
    if role not in world.roles:
        raise ValueError(f"the world has no role '{role}' (roles: {', '.join(world.roles)})")
    agents = world.roles[role]
    n = agents.stop - agents.start
    examples = _examples(cls, params)
    validated = _check_params(cls, examples, failures)
    checks = ["contract", "parameters"]
    trials = list(range(batch))
    scenes = []
    for t in trials:
        rng = _trial_stream(seed, t)
        scenes.append([_scene(world, states, rng, t) for _ in range(steps)])
    full = _percepts(world, scenes, trials)
    sub_trials = trials[::-2]  # some of the trials, in another order
    sub = _percepts(world, scenes, sub_trials)
    # A crowd, so that KD-tree queries search trees rather than enumerate small blocks.
    if own_world:
        crowd_world, crowd_states = world, states
    else:
        crowd_world, crowd_states = conformance_world(marks=80, shills=4, pushers=2)
    crowd_trials = trials[:3]  # one of each kind of scene
    crowd_scenes = [
        [_scene(crowd_world, crowd_states, _trial_stream(seed, t), t) for _ in range(2)]
        for t in crowd_trials
    ]
    crowd = (
        _percepts(crowd_world, crowd_scenes, list(range(len(crowd_trials)))),
        _percepts(crowd_world, crowd_scenes, list(range(len(crowd_trials))), method="kdtree"),
    )
    crowd_extra = () if kind == "behavior" else (crowd_states,)
    shape = (batch, n, 2) if kind == "behavior" else (batch, n)
    extra = () if kind == "behavior" else (states,)
    for ex, prm in validated:
        label = f"with params {ex!r}"

        def make(prm=prm):
            return cls(prm, world, agents, *extra)

        def make_crowd(prm=prm):
            return cls(prm, crowd_world, crowd_world.roles[role], *crowd_extra)

        found = _check_example(
            kind, (make, make_crowd), label, role, (full, sub, *crowd), sub_trials, shape, world
        )
        failures.extend(found)
        if not found:
            checks.append(f"output and determinism {label}")
        if not found and has_kernel(cls):
            found = _check_kernel(kind, (make, make_crowd), label, (full, crowd[0]), world)
            failures.extend(found)
            if not found:
                checks.append(f"kernel equal to __call__ byte for byte {label}")
    if failures:
        raise ConformanceError(what, failures)
    return CheckReport(cls.name, kind, examples, batch, steps, checks)


def _check_example(
    kind: str,
    makers: tuple[Callable[[], Any], Callable[[], Any]],
    label: str,
    role: str,
    percepts: tuple[list[Percepts], ...],
    sub_trials: list[int],
    shape: tuple,
    world: World,
) -> list[str]:
    """The failures of one bound instance (one set of parameters).

    `makers` bind it in the world and in the crowd; `percepts`: the full batch, some of its
    trials in another order, and the crowd with dense and with KD-tree neighbour queries.
    """
    make, make_crowd = makers
    full, sub, crowd_dense, crowd_tree = percepts
    out: list[str] = []

    def run(obj, percepts):
        obj.reset(len(percepts[0].pos))
        return [obj(p) for p in percepts]

    first, ok = _call(make, f"binding it {label} to role '{role}'", out)
    if not ok:
        return [
            f"{m} (conformance_world() lists the roles, regions and states there are)" for m in out
        ]
    before = [_snapshot(p) for p in full]
    outs, ok = _call(lambda: run(first, full), f"calling it {label}", out)
    if not ok:
        return out
    for s, o in enumerate(outs):
        problem = _output_problem(kind, o, shape)
        if problem:
            return [f"{label}, step {s}: {problem}"]
    if any(
        not np.array_equal(a, b)
        for snap, p in zip(before, full, strict=True)
        for a, b in zip(snap, _snapshot(p), strict=True)
    ):
        return [f"{label}: it modified the percepts it was given (copy arrays before writing)"]
    again, ok = _call(lambda: run(make(), full), f"a second instance {label}", out)
    if ok and not _same(outs, again):
        out.append(
            f"{label}: two fresh instances on the same percepts disagree; draw random numbers "
            "from percepts.noise only, never from a global or unseeded generator"
        )
    part, ok = _call(lambda: run(make(), sub), f"a smaller batch {label}", out)
    if ok and not _same([o[sub_trials] for o in outs], part):
        out.append(
            f"{label}: a trial's output depends on the other trials in the batch or their "
            "order; compute each trial from its own row of the percepts"
        )
    dense, ok = _call(lambda: run(make_crowd(), crowd_dense), f"calling it in a crowd {label}", out)
    if ok:
        kd, ok = _call(lambda: run(make_crowd(), crowd_tree), f"KD-tree queries {label}", out)
    if ok and not _close(dense, kd):
        out.append(
            f"{label}: the output differs between dense and KD-tree neighbour queries "
            "(percepts.pairs); reduce pairs with Pairs.sum, count and closest, which work on both"
        )
    if kind == "trigger":
        out.extend(f"{label}: {m}" for m in _trigger_text_problems(first, world))
    redo, ok = _call(lambda: run(first, full), f"reset() and a second run {label}", out)
    if ok and not _same(outs, redo):
        out.append(f"{label}: after reset() it does not repeat its first run")
    inst, ok = _call(make, f"binding it {label}", out)
    if ok:
        last, ok = _call(lambda: run(inst, full[-1:]), f"calling it {label}", out)
    if ok and not getattr(inst, "stateful", False) and not _same(outs[-1:], last):
        out.append(
            f"{label}: its output depends on earlier calls, but `stateful` is False; set "
            "stateful = True so that the runtime calls it every step"
        )
    if ok and kind == "behavior" and not inst.contributes() and any(np.any(o != 0) for o in outs):
        out.append(f"{label}: contributes() is False but it returned non-zero vectors")
    return out


def _one_trial(p: Percepts, t: int, world: World) -> tuple[Percepts, ScalarPercepts]:
    """Trial `t` of batched percepts, as B = 1 percepts and as a kernel's scalar percepts."""
    rows = slice(t, t + 1)
    noise = p.noise[rows]
    one = Percepts.sense(
        p.pos[rows],
        world,
        state=p.state[rows],
        urging=p.urging[rows],
        time_in_state=p.time_in_state[rows],
        noise=noise,
        step=p.step,
        method="dense",
        uniform=None if p.uniform is None else p.uniform[rows],
    )
    scalar = ScalarPercepts(
        p.pos[rows],
        world,
        p.state[rows],
        p.urging[rows],
        p.time_in_state[rows],
        noise,
        p.step,
        None if p.uniform is None else p.uniform[rows],
        sight_of(world),
    )
    return one, scalar


def _check_kernel(
    kind: str,
    makers: tuple[Callable[[], Any], Callable[[], Any]],
    label: str,
    percepts: tuple[list[Percepts], list[Percepts]],
    world: World,
) -> list[str]:
    """The failures of a class's scalar kernel against its __call__: for each trial of the
    standard world and of the crowd, step after step (state kept as the runtime keeps it),
    the same numbers byte for byte (signed zeros included) and the same booleans."""
    out: list[str] = []
    for make, steps in zip(makers, percepts, strict=True):
        w = steps[0].world
        for t in range(steps[0].pos.shape[0]):
            ref, ok = _call(make, f"binding it {label}", out)
            if ok:
                fast, ok = _call(make, f"binding it {label}", out)
            if not ok:
                return out
            ref.reset(1)
            fast.reset(1)
            for p in steps:
                one, scalar = _one_trial(p, t, w)
                want, ok = _call(lambda r=ref, q=one: r(q), f"calling it {label}", out)
                if ok:
                    got, ok = _call(
                        lambda f=fast, q=scalar: f.kernel(q), f"its kernel {label}", out
                    )
                if not ok:
                    return out
                problem = _kernel_problem(kind, got, want[0])
                if problem:
                    return [f"{label}, trial {t}, step {p.step}: the kernel {problem}"]
    return out


def _kernel_problem(kind: str, got: Any, want: np.ndarray) -> str:
    if not isinstance(got, list) or len(got) != len(want):
        return f"returned {type(got).__name__} of {len(got) if hasattr(got, '__len__') else '?'}, expected a list of {len(want)}"
    if kind == "trigger":
        if [bool(v) for v in got] != want.tolist() or not all(isinstance(v, bool) for v in got):
            return f"returned {got}, __call__ {want.tolist()}"
        return ""
    try:
        arr = np.array(got, dtype=float).reshape(want.shape)
    except (TypeError, ValueError):
        return f"returned {got!r}, expected (x, y) pairs"
    if arr.tobytes() != np.ascontiguousarray(want, dtype=float).tobytes():
        bad = int(
            np.flatnonzero(
                (arr != want).any(axis=-1) | (np.signbit(arr) != np.signbit(want)).any(axis=-1)
            )[0]
        )
        return (
            f"differs at agent {bad}: {arr[bad].tolist()} against __call__'s {want[bad].tolist()}"
        )
    return ""


def _same(a: list[np.ndarray], b: list[np.ndarray]) -> bool:
    return len(a) == len(b) and all(
        np.shape(x) == np.shape(y) and np.array_equal(x, y) for x, y in zip(a, b, strict=True)
    )


def _close(a: list[np.ndarray], b: list[np.ndarray]) -> bool:
    return len(a) == len(b) and all(
        np.shape(x) == np.shape(y)
        and (
            np.array_equal(x, y)
            if np.asarray(x).dtype == bool
            else np.allclose(x, y, rtol=1e-9, atol=1e-12)
        )
        for x, y in zip(a, b, strict=True)
    )


def _output_problem(kind: str, out: Any, shape: tuple) -> str:
    if not isinstance(out, np.ndarray):
        return f"returned {type(out).__name__}, not a numpy array"
    if out.shape != shape:
        what = "[B, n, 2]" if kind == "behavior" else "[B, n]"
        return f"returned shape {out.shape}, expected {shape} ({what}, n = agents of the role)"
    if kind == "behavior":
        if out.dtype.kind != "f":
            return f"returned dtype {out.dtype}, expected a float dtype"
        if not np.isfinite(out).all():
            return "returned NaN or infinite values"
    elif out.dtype != np.bool_:
        return f"returned dtype {out.dtype}, expected bool"
    return ""


def _trigger_text_problems(trig: Any, world: World) -> list[str]:
    out: list[str] = []
    text, ok = _call(trig.describe, "describe()", out)
    if ok and not (isinstance(text, str) and text.strip()):
        out.append(f"describe() returned {text!r}; it must be a short non-empty label")
    watched, ok = _call(trig.watches, "watches()", out)
    if ok:
        if not isinstance(watched, list) or not all(
            isinstance(w, tuple) and len(w) == 2 and all(isinstance(x, str) for x in w)
            for w in watched
        ):
            out.append(f"watches() returned {watched!r}; expected a list of (role, state) tuples")
        elif any(r not in world.roles for r, _ in watched):
            out.append(f"watches() names a role the world lacks: {watched!r}")
    return out


def check_behavior(
    cls: type,
    params: dict[str, Any] | list[dict[str, Any]] | None = None,
    *,
    role: str = "mark",
    batch: int = 6,
    steps: int = 6,
    seed: int = 0,
    world: World | None = None,
    states: StateTable | None = None,
) -> CheckReport:
    """Check a behaviour class; raise ConformanceError listing every failed check.

    `params`: one parameter mapping or a list of them (as written in an assemblage); when
    omitted, the class's `examples` attribute, else the built-in examples, else `{}`. The class
    is bound to the agents of `role` in `conformance_world()` (or `world`, with `states`).
    """
    return _run_checks("behavior", cls, params, role, batch, steps, seed, world, states)


def check_trigger(
    cls: type,
    params: dict[str, Any] | list[dict[str, Any]] | None = None,
    *,
    role: str = "mark",
    batch: int = 6,
    steps: int = 6,
    seed: int = 0,
    world: World | None = None,
    states: StateTable | None = None,
) -> CheckReport:
    """Check a trigger class; raise ConformanceError listing every failed check (as check_behavior)."""
    return _run_checks("trigger", cls, params, role, batch, steps, seed, world, states)


__all__ = [
    "BUILTIN_EXAMPLES",
    "CONFORMANCE_STATES",
    "CheckReport",
    "ConformanceError",
    "check_behavior",
    "check_trigger",
    "conformance_world",
]
