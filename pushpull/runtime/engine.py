"""The one generic runtime: sense, evaluate triggers, update FSA states, sum assemblages, act."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from pushpull.runtime.failures import (
    BehaviorFailure,
    PluginFailure,
    bad_result,
    blame,
    contain,
    everything,
    guarded,
    truth_problem,
    vectors_problem,
)
from pushpull.runtime.neighbors import choose
from pushpull.runtime.reference import reference_forced
from pushpull.runtime.seeding import Streams, trial_seeds
from pushpull.runtime.smallteam import SmallTeam, applies
from pushpull.runtime.team import Motion, Team
from pushpull.runtime.terms import TermPlan
from pushpull.targets.interface import Target
from pushpull.world import Percepts

__all__ = ["BehaviorFailure", "PluginFailure", "RunResult", "Runtime", "to_velocity"]

_NDARRAY = np.ndarray
_FLOAT = np.dtype(np.float64)
_BOOL = np.dtype(bool)


def _any(mask: np.ndarray) -> bool:
    """mask.any(), without the Python-level wrapper (called several times a step)."""
    return bool(np.logical_or.reduce(mask, axis=None))


def to_velocity(vector: np.ndarray, motion: Motion) -> np.ndarray:
    """The one place a summed assemblage vector becomes a displacement per step.

    `clip`: displacement = speed * vector, shortened to max_speed when longer.
    `normalize`: displacement of length max_speed along the vector (zero stays zero).
    """
    norm = np.sqrt(vector[..., 0] ** 2 + vector[..., 1] ** 2)
    safe = np.where(norm > 0, norm, 1.0)
    if motion.mode == "normalize":
        scale = np.where(norm > 0, motion.max_speed / safe, 0.0)
    else:
        length = motion.speed * norm
        scale = np.where(length > motion.max_speed, motion.max_speed / (motion.speed * safe), 1.0)
        scale = scale * motion.speed
    return vector * scale[..., None]


@dataclass
class RunResult:
    """Outcome of B trials; `trace_*` are filled only when a trace was asked for."""

    seed: int
    trials: list[int]
    step_limit: int
    steps_run: np.ndarray  # [B] moves made before the trial stopped
    all_in_step: np.ndarray  # [B] first step with every measured agent in the region, -1 if never
    in_region: np.ndarray  # [B] measured agents in the region at the end
    n_measured: int
    occupancy: np.ndarray  # [B, S] agent-steps spent in each global state
    state_names: list[str]
    trace_pos: np.ndarray | None = None  # [T+1, B, N, 2]
    trace_state: np.ndarray | None = None  # [T+1, B, N]
    # Filled only when vectors were asked for (layout: pushpull/outputs/vectors.py).
    vector_agents: list[int] | None = None  # the R robots recorded
    trace_terms: np.ndarray | None = None  # [T+1, B, R, K, 2] each term's weighted vector
    trace_total: np.ndarray | None = None  # [T+1, B, R, 2] their sum
    # [T+1, B, N] the index (in the role's mission, file order) of the transition that brought
    # each robot into its state at step t; -1 where it stayed. Filled with trace_state.
    trace_fired: np.ndarray | None = None


class _Recorder:
    """What a run keeps of its steps: positions, states and transitions (`record`), the
    chosen robots' behaviour vectors (`chosen`), and the live view's call (`watch`)."""

    def __init__(self, b: int, n: int, chosen, n_columns: int, record: bool, watch) -> None:
        self.record, self.chosen, self.watch = record, chosen, watch
        #: [B, N, K, 2] this step's weighted terms, filled by the step when vectors are kept.
        self.tap = None if chosen is None else np.zeros((b, n, n_columns, 2))
        #: [B, N] this step's transition indices, filled by the step when they are kept.
        self.fired = np.full((b, n), -1, dtype=np.int16) if record or watch is not None else None
        self.none_fired = np.full((b, n), -1, dtype=np.int16)
        self._shape = (b, 0 if chosen is None else len(chosen), n_columns)
        self.pos: list[np.ndarray] = []
        self.state: list[np.ndarray] = []
        self.fired_at: list[np.ndarray] = []
        self.terms: list[np.ndarray] = []
        self.total: list[np.ndarray] = []

    def positions(self, pos: np.ndarray) -> None:
        if self.record:
            self.pos.append(pos.astype(np.float32))

    def states(self, state: np.ndarray, fired: np.ndarray | None) -> None:
        if self.record:
            assert fired is not None  # kept whenever a run records
            self.state.append(state.astype(np.int16))
            self.fired_at.append(fired.copy())

    def vectors(self, summed, active: np.ndarray) -> None:
        """This step's terms (from `tap`) and sums ([B, N, 2], or the scalar path's list of
        pairs) of the chosen robots, zero where stopped."""
        if self.chosen is None:
            return
        assert self.tap is not None
        summed = np.asarray(summed, dtype=float).reshape(self.tap.shape[0], -1, 2)
        keep = active[:, None, None]
        self.terms.append(
            np.where(keep[..., None], self.tap[:, self.chosen], 0.0).astype(np.float32)
        )
        self.total.append(np.where(keep, summed[:, self.chosen], 0.0).astype(np.float32))
        self.tap[:] = 0.0

    def last(self, t: int, pos: np.ndarray, state: np.ndarray) -> None:
        """The last step: positions were kept; no transition and no motion."""
        self.states(state, self.none_fired)
        if self.chosen is not None:
            b, r, k = self._shape
            self.terms.append(np.zeros((b, r, k, 2), np.float32))
            self.total.append(np.zeros((b, r, 2), np.float32))
        self.watched(t, pos, state, self.none_fired)

    def watched(self, t: int, pos: np.ndarray, state: np.ndarray, fired) -> None:
        if self.watch is not None:
            last = (self.terms[-1], self.total[-1]) if self.chosen is not None else (None, None)
            self.watch(t, pos, state, fired, *last)

    def traces(self) -> dict:
        """The RunResult fields of what was kept."""
        chosen, record = self.chosen, self.record
        return {
            "trace_pos": np.stack(self.pos) if record else None,
            "trace_state": np.stack(self.state) if record else None,
            "trace_fired": np.stack(self.fired_at) if record else None,
            "vector_agents": None if chosen is None else chosen.tolist(),
            "trace_terms": None if chosen is None else np.stack(self.terms),
            "trace_total": None if chosen is None else np.stack(self.total),
        }


class _Trials:
    """The B trials of a run: each robot's FSA state and time in it, which trials still run,
    and what the run counts of them (the steps run, the first step all measured robots were in
    the region, agent-steps per state)."""

    def __init__(self, team: Team, b: int, steps: int) -> None:
        n = team.world.n_agents
        self._urges = team.urges
        self.state = np.zeros((b, n), dtype=np.int64)
        for role in team.roles:
            self.state[:, role.agents] = role.initial
        self.time_in = np.zeros((b, n), dtype=np.int64)
        self.urging = team.urges[self.state]
        self.active = np.ones(b, dtype=bool)
        self.everyone = True  # no trial has stopped yet
        self.steps_run = np.full(b, steps)
        self.first_all = np.full(b, -1)  # -1: not yet
        n_states = len(team.state_names)
        self.occupancy = np.zeros((b, n_states), dtype=np.int64)
        self._slots = np.arange(b)[:, None] * n_states
        self._hist: np.ndarray | None = None  # agents per state in each running trial, [B, S]

    def running(self) -> bool:
        return self.everyone or _any(self.active)

    def arrived(self, all_in: np.ndarray, t: int) -> None:
        """Note step `t` for running trials whose measured robots are all in the region."""
        self.first_all = np.where((self.first_all < 0) & all_in & self.active, t, self.first_all)

    def stop(self, done: np.ndarray, t: int) -> None:
        """Stop the running trials where `done` holds, at step `t`."""
        done = done & self.active
        if _any(done):
            self.steps_run = np.where(done, t, self.steps_run)
            self.active = self.active & ~done
            self.everyone, self._hist = False, None

    def enter(self, new_state: np.ndarray) -> bool:
        """Move robots into their new states; whether any changed."""
        changed = new_state != self.state
        if not _any(changed):
            return False
        self.time_in = np.where(changed, 0, self.time_in)
        self.state = new_state
        self.urging = self._urges[new_state]
        self._hist = None
        return True

    def count(self) -> None:
        """The end of a step: agent-steps per state, and one more step in each state."""
        if self._hist is None:
            b, n_states = self.occupancy.shape
            flat = (self._slots + self.state)[self.active].ravel()
            self._hist = np.bincount(flat, minlength=b * n_states).reshape(b, n_states)
        self.occupancy += self._hist
        self.time_in = self.time_in + (1 if self.everyone else self.active[:, None])


class Runtime:
    """Runs a compiled team on a target for B trials at once."""

    def __init__(
        self,
        team: Team,
        target: Target,
        seed: int,
        trials: list[int],
        neighbors: str | None = None,
        seeds: list[int] | None = None,
        small: bool | None = None,
    ):
        """`neighbors`: 'dense', 'kdtree', or None to choose by team size (see neighbors.py).

        `seeds`: each trial's own seed, for a batch of trials of several conditions (default:
        `seed` for every trial); a trial's numbers depend only on its seed and index.

        `small`: whether one trial of a few robots may be stepped on Python floats
        (pushpull/runtime/smallteam.py: the same numbers, faster); None: where it applies,
        unless the environment sets PUSHPULL_REFERENCE. False: always the numpy path.
        """
        self.team = team
        self.target = target
        self.seed = seed
        self.trials = list(trials)
        self.seeds = trial_seeds(seed, self.trials, seeds)
        n = team.world.n_agents
        auto = choose(n, len(self.trials))
        self.neighbors = auto if neighbors is None else neighbors
        self.motion = team.motion
        self.asynchronous = self.motion.updates == "asynchronous"
        self.streams = Streams(self.seeds, self.trials, n, team.draws, self.asynchronous)
        # (asks each behaviour whether it contributes, and reads its parameters)
        self.plan = guarded(
            team, everything(team), "when the run was set up", lambda: TermPlan.of(team)
        )
        self._which: dict[int, tuple] = {}
        if small is None:
            small = not reference_forced()
        fits = applies(n, len(self.trials), self.neighbors, self.asynchronous, team.world)
        self._small = SmallTeam(team, self.plan, self.streams) if small and fits else None
        #: Which path steps the run: "scalar" (one trial of a few robots on Python floats, through
        #: the behaviours' kernels) or "numpy" (the batched reference path); the same numbers.
        self.path = "numpy" if self._small is None else "scalar"
        self._tap: np.ndarray | None = None  # the recorder's, while a run records vectors
        self._fired: np.ndarray | None = None  # the recorder's, while a run keeps transitions

    def _reset(self, b: int) -> None:
        self.target.reset()
        team = self.team
        for role in team.roles:
            for asm in role.assemblages:
                for beh in asm.behaviors:
                    try:
                        beh.reset(b)
                    except BaseException as exc:
                        contain(team, beh, exc, "at reset, before step 0", "reset")
        for trig in team.triggers():
            try:
                trig.reset(b)
            except BaseException as exc:
                contain(team, trig, exc, "at reset, before step 0", "reset")
        if self._small is not None:
            self._small.reset()
        self._which = {}  # per role: which assemblage each agent runs; recomputed on change

    def _sense(self, pos, state, urging, time_in, t: int) -> Percepts:
        n = self.team.world.n_agents
        return Percepts.sense(
            pos,
            self.team.world,
            state=state,
            urging=urging,
            time_in_state=time_in,
            noise=self.streams.noise_at(t, n),
            step=t,
            method=self.neighbors,
            uniform=self.streams.uniform_at(t, n),
            read_only=True,
        )

    def run(
        self,
        steps: int,
        record: bool = False,
        on_step: Callable[[int, np.ndarray], None] | None = None,
        vectors: Sequence[int] | None = None,
        watch: Callable[..., None] | None = None,
    ) -> RunResult:
        """Run up to `steps` steps; `record` keeps positions, states and transitions of every step.

        `vectors`: robots (agent indices) whose behaviours' weighted vectors and their sum are
        kept for every step (None: none, and no cost). `watch(t, pos, state, fired, terms,
        total)` is called at every step with what `record` keeps of it ([B, N, 2] positions,
        [B, N] global state ids and transition indices) and, for the `vectors` robots, that
        step's [B, R, K, 2] terms and [B, R, 2] sums (None without `vectors`): a live view.

        One trial of a small team is stepped by `SmallTeam` on Python values (`path`); every
        other run by this class's numpy methods. Both give the same numbers.
        """
        team, world = self.team, self.team.world
        b, n = len(self.trials), world.n_agents
        chosen = None if vectors is None else np.asarray(sorted(set(vectors)), dtype=np.int64)
        if chosen is not None and len(chosen) and not 0 <= chosen[0] <= chosen[-1] < n:
            raise ValueError(f"vectors: robots are numbered 0 to {n - 1}, not {chosen.tolist()}")
        rec = _Recorder(b, n, chosen, self.plan.n_columns, record, watch)
        self._tap, self._fired = rec.tap, rec.fired
        self._reset(b)
        small = self._small
        trials = _Trials(team, b, steps)
        meas, region = team.measure_agents, team.measure_region
        n_meas = meas.stop - meas.start
        r2 = region.radius**2
        for t in range(steps + 1):
            pos = self.target.sense()
            done = None  # [B] whether the stopping condition holds, where there is one
            if small is not None:  # (one trial, running: plain Python values, no arrays)
                s = small.sense(pos, trials.state, trials.urging, trials.time_in, t)
                count = small.inside(s)
                if n_meas and count == n_meas and trials.first_all[0] < 0:
                    trials.first_all[0] = t
                if team.stop_when is not None and all(small.holds(team.stop_when, s, n)):
                    done = np.ones(1, dtype=bool)
            else:
                p = self._sense(pos, trials.state, trials.urging, trials.time_in, t)
                rel = pos[:, meas] - region.center
                rx, ry = rel[..., 0], rel[..., 1]
                inside = np.add.reduce(rx * rx + ry * ry <= r2, axis=1)
                if n_meas:
                    trials.arrived(inside == n_meas, t)
                if team.stop_when is not None:
                    done = np.logical_and.reduce(self._holds(team.stop_when, p, (b, n)), axis=1)
            if done is not None:
                trials.stop(done, t)
            rec.positions(pos)
            if t == steps or not trials.running():
                rec.last(t, pos, trials.state)
                in_region = inside if small is None else np.array([count])
                break
            # Stopped trials keep their last state, as they would if they had run alone.
            fired = rec.fired
            if small is not None:
                new_state, states = small.transitions(s, fired)
            else:
                if self.asynchronous:
                    new_state, turn_sums = self._one_at_a_time(p, trials)
                else:
                    new_state = self._transitions(p, trials.state)
                if not trials.everyone:
                    new_state = np.where(trials.active[:, None], new_state, trials.state)
                    if fired is not None:
                        fired = np.where(trials.active[:, None], fired, -1).astype(np.int16)
            if new_state is not None and trials.enter(new_state):
                self._which = {}
            rec.states(trials.state, fired)
            velocity: np.ndarray | None = None
            if small is not None:
                sums, velocity = small.vectors(s, states, rec.tap)
                rec.vectors(sums, trials.active)
            elif self.asynchronous:  # the robots have moved already, each at its turn
                rec.vectors(turn_sums, trials.active)
            else:
                summed = self._vectors(p, trials.state)
                rec.vectors(summed, trials.active)
                velocity = to_velocity(summed, self.motion)
            rec.watched(t, pos, trials.state, fired)
            if velocity is not None:
                self.target.act(velocity, trials.active)
            trials.count()
            if on_step is not None:
                on_step(t, trials.active)
        self._tap = self._fired = None
        return RunResult(
            seed=self.seed,
            trials=self.trials,
            step_limit=steps,
            steps_run=np.where(trials.active, t, trials.steps_run),
            all_in_step=trials.first_all,
            in_region=in_region,
            n_measured=n_meas,
            occupancy=trials.occupancy,
            state_names=team.state_names,
            **rec.traces(),
        )

    def _one_at_a_time(self, p: Percepts, trials: _Trials) -> tuple[np.ndarray, np.ndarray]:
        """Asynchronous updates: the robots of each trial take turns, in a random order drawn
        anew each step; each senses the moves made before its turn, steps its FSA and moves.

        Returns the states after every robot's turn (the robots have moved) and the vectors
        each robot summed at its turn (its terms are left in `_tap`, when recording).
        """
        state, urging, time_in, active = trials.state, trials.urging, trials.time_in, trials.active
        b, n = state.shape
        sums = np.zeros((b, n, 2))
        tap, taken = self._tap, self._fired
        taps = None if tap is None else np.zeros_like(tap)
        fired = None if taken is None else np.full((b, n), -1, dtype=np.int16)
        order = self.streams.turn_order(n)
        rows = np.arange(b)
        for k in range(n):
            if k:
                p = Percepts.sense(
                    self.target.sense(),
                    self.team.world,
                    state=state,
                    urging=urging,
                    time_in_state=time_in,
                    noise=p.noise,  # the step's own numbers, drawn once
                    step=p.step,
                    method=self.neighbors,
                    uniform=p.uniform,
                    read_only=True,
                )
            turn = np.zeros((b, n), dtype=bool)
            turn[rows, order[:, k]] = True
            turn &= active[:, None]
            new = np.where(turn, self._transitions(p, state), state)
            if fired is not None and taken is not None:
                fired = np.where(turn, taken, fired)
            if _any(new != state):
                state = new
                urging = self.team.urges[state]
                self._which = {}
            summed = self._vectors(p, state)
            sums = np.where(turn[..., None], summed, sums)
            if taps is not None and tap is not None:
                taps = np.where(turn[..., None, None], tap, taps)
            velocity = to_velocity(summed, self.motion)
            self.target.act(np.where(turn[..., None], velocity, 0.0), active)
        if tap is not None and taps is not None:
            tap[...] = taps
        if taken is not None and fired is not None:
            taken[...] = fired
        return state, sums

    def _transitions(self, p: Percepts, state: np.ndarray) -> np.ndarray:
        """Each agent takes the first transition (in file order) whose trigger holds."""
        new = state.copy()
        if self._fired is not None:
            self._fired[:] = -1
        for role in self.team.roles:
            if not role.transitions:
                continue
            sl = role.agents
            cur = state[:, sl]
            want = cur.shape
            moved = np.zeros(want, dtype=bool)
            out = new[:, sl]
            taken = None if self._fired is None else self._fired[:, sl]
            for k, tr in enumerate(role.transitions):
                at = (cur == tr.source) & ~moved
                trig = tr.trigger
                if not _any(at):
                    try:
                        if trig.stateful:  # keeps its history current
                            trig(p)
                    except BaseException as exc:
                        contain(self.team, trig, exc, f"at step {p.step}")
                    continue
                try:
                    value = trig(p)
                except BaseException as exc:
                    contain(self.team, trig, exc, f"at step {p.step}")
                if type(value) is not _NDARRAY or value.shape != want or value.dtype is not _BOOL:
                    value = self._truth(trig, value, want, p.step)
                fire = at & value
                out[fire] = tr.target
                if taken is not None:
                    taken[fire] = k
                moved |= fire
        return new

    def _holds(self, trig, p: Percepts, want: tuple) -> np.ndarray:
        """`trig(p)`, checked: a [B, n] bool array (PluginFailure otherwise)."""
        try:
            value = trig(p)
        except BaseException as exc:
            contain(self.team, trig, exc, f"at step {p.step}")
        if type(value) is not _NDARRAY or value.shape != want or value.dtype is not _BOOL:
            value = self._truth(trig, value, want, p.step)
        return value

    # What a step's checks call when a result is not the plain array expected: the array (a
    # subclass of ndarray, say, seen as one; float32 vectors), or a PluginFailure.
    def _truth(self, trig, value, want: tuple, step: int) -> np.ndarray:
        problem = truth_problem(value, want)
        if problem is not None:
            bad_result(self.team, trig, problem, f"at step {step}")
        return np.ndarray.view(value, _NDARRAY)

    def _vectors_of(self, beh, value, want: tuple, step: int) -> np.ndarray:
        problem = vectors_problem(value, want)
        if problem is not None:
            bad_result(self.team, beh, problem, f"at step {step}")
        return np.ndarray.view(value, _NDARRAY)

    def _vectors(self, p: Percepts, state: np.ndarray) -> np.ndarray:
        """Each agent's active assemblage: the gain-weighted sum of its behaviours' vectors."""
        b, n = state.shape
        out = np.zeros((b, n, 2))
        tap = self._tap
        done: dict[int, np.ndarray] = {}  # this step's vectors, by behaviour (shared ones once)
        for k, (role, terms) in enumerate(zip(self.team.roles, self.plan.terms, strict=True)):
            sl = role.agents
            if sl.stop == sl.start:
                continue
            want = (b, sl.stop - sl.start, 2)
            found = self._which.get(k)
            if found is None:
                which = role.assemblage_of_state[state[:, sl] - role.first_state]
                first = which.flat[0]
                single = first if np.logical_and.reduce(which == first, axis=None) else None
                users = [None if single is not None else which == i for i in range(len(terms))]
                found = self._which[k] = (single, users)
            single, users = found
            for i, (active, stateful) in enumerate(terms):
                used = users[i]
                if (single is not None and single != i) or (used is not None and not _any(used)):
                    # Nobody runs it: only keep stateful behaviours' state current.
                    for beh in stateful:
                        try:
                            beh(p)
                        except BaseException as exc:
                            contain(self.team, beh, exc, f"at step {p.step}")
                    continue
                total = np.zeros(want)
                for j, (gain, beh) in enumerate(active):
                    vec = done.get(id(beh))
                    if vec is None:
                        try:
                            vec = beh(p)
                        except BaseException as exc:
                            contain(self.team, beh, exc, f"at step {p.step}")
                        if (
                            type(vec) is not _NDARRAY
                            or vec.shape != want
                            or vec.dtype is not _FLOAT
                        ):
                            vec = self._vectors_of(beh, vec, want, p.step)
                        done[id(beh)] = vec
                    weighted = vec if gain == 1.0 else gain * vec
                    total += weighted
                    if tap is not None:  # recording: keep the term where this assemblage runs
                        w = weighted if used is None else np.where(used[..., None], weighted, 0)
                        tap[:, sl, self.plan.columns[k][i][j]] = w
                if used is None:
                    out[:, sl] = total
                else:
                    out[:, sl] = np.where(used[..., None], total, out[:, sl])
        if not np.logical_and.reduce(np.isfinite(out), axis=None):
            blame(self.team, done, state, p.step)
        return out
