"""The small-team path: one trial of a few robots stepped in plain Python floats.

For one trial of a handful of robots every array of the numpy path holds a few dozen numbers,
so a step costs what numpy charges per call (a microsecond or so, a few hundred calls a step),
not the arithmetic. Here the step runs on Python floats: each behaviour's and trigger's own
scalar kernel (`kernel`, beside its `__call__` in its class; see docs/plugins.md) on
`ScalarPercepts`, and the runtime's rules (first matching transition, gain-weighted sums,
`to_velocity`) written for lists here. A behaviour or trigger without a kernel is computed by
its `__call__` and its result read back.

**The numbers are the numpy path's, bit for bit.** Python floats are IEEE doubles like numpy's
float64, and +, -, *, / and math.sqrt round the same way as numpy's elementwise operations;
`pushpull.testing.check_behavior` and `check_trigger` prove each kernel equal to its
`__call__` over random scenes, and tests/test_smallteam.py runs every shipped mission on both
paths. Runs this path does not take: several trials at once, asynchronous updates, the KD-tree
neighbour method, per-trial obstacles, more than `MAX_AGENTS` robots (`applies`).
`PUSHPULL_REFERENCE=1` in the environment, or `Runtime(..., small=False)`, runs the numpy path.

`SmallTeam` is given what it steps (the team, its terms and the run's random streams) and the
arrays it fills when a run records (`fired`, `tap`); it reads nothing else of the runtime.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from pushpull.behaviors.base import Behavior, area_xy, has_kernel, indices, noise_directions
from pushpull.runtime.failures import (
    bad_result,
    blame,
    contain,
    kernel_truth_problem,
    kernel_vectors_problem,
    truth_problem,
    vectors_problem,
)
from pushpull.runtime.scalarpercepts import ScalarPercepts, sight_of
from pushpull.runtime.seeding import Streams
from pushpull.runtime.team import Team
from pushpull.runtime.terms import TermPlan
from pushpull.triggers import Trigger, inside_xy
from pushpull.world import World

#: The most robots a trial may have for this path: from about 30 on, pair-by-pair Python costs
#: more than the numpy path's calls (docs/performance.md).
MAX_AGENTS = 24


def applies(n_agents: int, batch: int, method: str, asynchronous: bool, world: World) -> bool:
    """Whether a run may take this path."""
    return (
        batch == 1
        and n_agents <= MAX_AGENTS
        and method == "dense"
        and not asynchronous
        and not world.obstacles(1).varies
    )


class SmallTeam:
    """The runtime's step on Python floats (see the module docstring)."""

    def __init__(self, team: Team, plan: TermPlan, streams: Streams) -> None:
        self.team = team
        self.plan = plan
        self.streams = streams
        self.n = team.world.n_agents
        motion = team.motion
        self._motion = (motion.mode == "normalize", motion.speed, motion.max_speed)
        self._block: np.ndarray | None = None
        self._fresh: np.ndarray | None = None

    def reset(self) -> None:
        """Find each behaviour's kernel and lay out the roles' tables (before a run)."""
        self._roles = [
            (
                k,
                role.agents.start,
                role.agents.stop,
                role.first_state,
                role.assemblage_of_state.tolist(),
            )
            for k, role in enumerate(self.team.roles)
            if role.agents.stop > role.agents.start
        ]
        self._plans = [
            [
                (a, [(g, b, has_kernel(type(b))) for g, b in active], stateful, columns)
                for a, ((active, stateful), columns) in enumerate(zip(terms, cols, strict=True))
            ]
            for terms, cols in zip(self.plan.terms, self.plan.columns, strict=True)
        ]
        self._transitions = [
            (
                role.agents.start,
                role.agents.stop,
                [
                    (
                        k,
                        t.source,
                        t.target,
                        t.trigger,
                        self._stateful(t.trigger),
                        has_kernel(type(t.trigger)),
                    )
                    for k, t in enumerate(role.transitions)
                ],
            )
            for role in self.team.roles
            if role.transitions
        ]
        self._cache: dict[tuple, list] = {}
        #: id() of the triggers whose result has been checked in full this run (each is
        #: checked in full on its first call, and by its length on every other).
        self._checked: set[int] = set()
        self._sight = sight_of(self.team.world)
        meas, region = self.team.measure_agents, self.team.measure_region
        self._measured = indices(meas, self.n), area_xy(region)
        self._block = self._fresh = None

    def _directions(self, step: int) -> list:
        """This step's noise directions: for a new block of noise, all of its directions at
        once (one numpy call instead of one a step)."""
        streams = self.streams
        if streams.noise is not self._block:
            self._block = streams.noise
            self._fresh = noise_directions(self._block)
        assert self._fresh is not None
        return self._fresh[step % streams.block, 0].tolist()  # type: ignore[no-any-return]

    def sense(self, pos, state, urging, time_in, step: int) -> ScalarPercepts:
        """The step's percepts, with the run's noise and random draws for this step."""
        s = ScalarPercepts(
            pos,
            self.team.world,
            state,
            urging,
            time_in,
            self.streams.noise_at(step, self.n),
            step,
            self.streams.uniform_at(step, self.n),
            self._sight,
            self._directions,
        )
        # The states as the runtime reads them: its own copy, whatever a kernel does to s.state.
        self._states = tuple(s.state)
        return s

    def inside(self, s: ScalarPercepts) -> int:
        """How many measured robots are in the measured region (as the runtime counts)."""
        return sum(inside_xy(s, *self._measured))

    def holds(
        self, trig: Trigger, s: ScalarPercepts, n: int | None = None, kernel: bool | None = None
    ) -> list:
        """[n] bool of `trig` for its agents (the one trial): its kernel where it has one
        (`kernel`: whether it has, when known), else its __call__ on the batched percepts;
        checked (in full on its first call of the run, by its length on every other)."""
        if kernel is None:
            kernel = has_kernel(type(trig))
        try:
            if n is None:
                n = trig.agents.stop - trig.agents.start
            if kernel:
                value = trig.kernel(s)  # type: ignore[attr-defined]
            else:
                value = self._array(trig, trig(s.percepts), (1, n), s.step)
        except BaseException as exc:
            contain(self.team, trig, exc, f"at step {s.step}")
        if type(value) is not list or len(value) != n or id(trig) not in self._checked:
            problem = kernel_truth_problem(value, n, "kernel " if kernel else "")
            if problem is not None:
                bad_result(self.team, trig, problem, f"at step {s.step}")
            self._checked.add(id(trig))
        return value  # type: ignore[no-any-return]

    def _array(self, obj, value, want: tuple, step: int) -> list:
        """The one trial's values of a __call__'s result, checked."""
        problem = (vectors_problem if len(want) == 3 else truth_problem)(value, want)
        if problem is not None:
            bad_result(self.team, obj, problem, f"at step {step}")
        return np.ndarray.view(value, np.ndarray)[0].tolist()  # type: ignore[no-any-return]

    def _vectors_of(self, beh: Behavior, kernel: bool, s: ScalarPercepts, n: int) -> list:
        """A behaviour's vectors for the one trial, from its kernel where it has one (for a
        behaviour nobody runs, whose state is kept current)."""
        try:
            if kernel:
                return beh.kernel(s)  # type: ignore[attr-defined, no-any-return]
            return self._array(beh, beh(s.percepts), (1, n, 2), s.step)
        except BaseException as exc:
            contain(self.team, beh, exc, f"at step {s.step}")

    def _check(self, beh: Behavior, value, n: int, kernel: bool, step: int) -> None:
        """A PluginFailure if `value` is not n (x, y) pairs of finite numbers."""
        problem = kernel_vectors_problem(value, n, "kernel " if kernel else "")
        if problem is not None:
            bad_result(self.team, beh, problem, f"at step {step}")

    def transitions(self, s: ScalarPercepts, fired: np.ndarray | None) -> tuple:
        """Runtime._transitions on Python values: the [1, N] new states (None when none
        changed) and the states as a list; `fired` gets the transitions taken."""
        cur = self._states
        new = None
        taken = [-1] * self.n if fired is not None else None
        for lo, hi, transitions in self._transitions:
            mine = cur[lo:hi]
            moved = None
            n = hi - lo
            for k, source, target, trig, stateful, kernel in transitions:
                if source not in mine or (moved is not None and all(moved)):
                    if stateful:  # keeps its history current
                        self.holds(trig, s, n, kernel)
                    continue
                if moved is None:
                    moved = [False] * n
                at = [st == source and not m for st, m in zip(mine, moved, strict=True)]
                if not any(at):
                    if stateful:
                        self.holds(trig, s, n, kernel)
                    continue
                fire = self.holds(trig, s, n, kernel)
                for i, (a, f) in enumerate(zip(at, fire, strict=True)):
                    if a and f:
                        if new is None:
                            new = list(cur)
                        new[lo + i] = target
                        moved[i] = True
                        if taken is not None:
                            taken[lo + i] = k
        if fired is not None:
            fired[0] = taken
        if new is None:
            return None, cur
        return np.array([new], dtype=np.int64), new

    def _stateful(self, trig: Trigger) -> bool:
        """Whether `trig` keeps a history (read once a run)."""
        try:
            return bool(trig.stateful)
        except BaseException as exc:
            contain(self.team, trig, exc, "when the run was set up", "stateful")

    def _plan(self, states: Sequence[int]) -> tuple[list, bool]:
        """Per role: its first robot, its number of robots, and each assemblage's terms,
        stateful behaviours, recording columns and the robots (offsets in the role) that run
        it, for these states (kept per states); and whether they are new this run.

        The behaviours a step calls depend on the states alone: each is first called in a step
        whose states are new, where the results are checked in full.
        """
        key = tuple(states)
        found = self._cache.get(key)
        fresh = found is None
        if found is None:
            found = []
            for k, lo, hi, first, asm in self._roles:
                which = [asm[st - first] for st in states[lo:hi]]
                plan = [
                    (terms, stateful, columns, [i for i, w in enumerate(which) if w == a])
                    for a, terms, stateful, columns in self._plans[k]
                ]
                found.append((lo, hi - lo, plan))
            if len(self._cache) > 4096:  # (a long run through many states: start again)
                self._cache.clear()
            self._cache[key] = found
        return found, fresh

    def vectors(
        self, s: ScalarPercepts, states: list, tap: np.ndarray | None
    ) -> tuple[list, np.ndarray]:
        """Runtime._vectors and to_velocity on Python values: each robot's summed vector, and
        the [1, N, 2] velocities; `tap`, when recording, gets each weighted term."""
        out = [(0.0, 0.0)] * self.n
        velocity = [(0.0, 0.0)] * self.n
        normalize, speed, max_speed = self._motion
        sqrt = math.sqrt
        check = 0.0  # stays zero while every sum is finite
        done: dict[int, list] = {}  # this step's vectors, by behaviour (shared ones once)
        plans, fresh = self._plan(states)
        for lo, n, plan in plans:
            for terms, stateful, columns, rows in plan:
                if not rows:
                    for beh in stateful:  # nobody runs it: only keep its state current
                        self._vectors_of(beh, has_kernel(type(beh)), s, n)
                    continue
                vecs = []
                for gain, beh, kernel in terms:
                    vec = done.get(id(beh))
                    if vec is None:
                        try:
                            if kernel:
                                vec = beh.kernel(s)
                            else:
                                vec = self._array(beh, beh(s.percepts), (1, n, 2), s.step)
                        except BaseException as exc:
                            contain(self.team, beh, exc, f"at step {s.step}")
                        if fresh:  # (its first call this run may be now: checked in full)
                            self._check(beh, vec, n, kernel, s.step)
                        done[id(beh)] = vec
                    vecs.append((gain, vec))
                try:
                    # gain * v is v itself for a gain of 1, as the numpy path's `vec if gain == 1`.
                    for i in rows:
                        vx = vy = 0.0
                        for gain, vec in vecs:
                            v = vec[i]
                            vx += gain * v[0]
                            vy += gain * v[1]
                        out[lo + i] = (vx, vy)
                        check += vx * 0.0 + vy * 0.0
                        # to_velocity
                        norm = sqrt(vx * vx + vy * vy)
                        safe = norm if norm > 0 else 1.0
                        if normalize:
                            scale = max_speed / safe if norm > 0 else 0.0
                        else:
                            scale = max_speed / (speed * safe) if speed * norm > max_speed else 1.0
                            scale = scale * speed
                        velocity[lo + i] = (vx * scale, vy * scale)
                    if tap is not None:  # recording: each term where this assemblage runs
                        for i in rows:
                            for (gain, vec), col in zip(vecs, columns, strict=True):
                                tap[0, lo + i, col] = (gain * vec[i][0], gain * vec[i][1])
                except Exception as exc:  # a kernel's values that are not numbers after all
                    self._recheck(terms, done, exc, s, n)
        if check != 0.0:
            blame(self.team, done, np.array([states]), s.step)  # names the behaviour
        return out, np.array(velocity).reshape(1, self.n, 2)

    def _recheck(self, terms, done: dict, exc: Exception, s: ScalarPercepts, n: int) -> None:
        """Name the behaviour whose values made the sums fail (`exc`)."""
        for _, beh, kernel in terms:
            problem = kernel_vectors_problem(done[id(beh)], n, "kernel " if kernel else "")
            if problem is not None:
                bad_result(self.team, beh, problem, f"at step {s.step}")
        contain(self.team, None, exc, f"at step {s.step}", among=[b for _, b, _ in terms])
