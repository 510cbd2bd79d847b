"""The one generic runtime: sense, evaluate triggers, update FSA states, sum assemblages, act."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from pushpull.behaviors.base import Behavior
from pushpull.errors import PushpullError
from pushpull.runtime.neighbors import choose
from pushpull.runtime.reference import reference_forced
from pushpull.runtime.seeding import NOISE, ORDER, TRIGGERS, trial_rng, trial_seeds
from pushpull.runtime.smallteam import SmallTeam, applies
from pushpull.runtime.team import Motion, Team
from pushpull.targets.interface import Target
from pushpull.world import Percepts

NOISE_BLOCK = 256  # steps of noise drawn at once per trial (does not change the numbers)
NOISE_FLOATS = 1 << 19  # ... but at most this many numbers at once (4 MiB)


def _any(mask: np.ndarray) -> bool:
    """mask.any(), without the Python-level wrapper (called several times a step)."""
    return bool(np.logical_or.reduce(mask, axis=None))


def _identity(beh: Behavior) -> tuple:
    """What a stateless behaviour's output depends on: its class, parameters and agents."""
    a = beh.agents
    return (type(beh), a.start, a.stop, a.step, repr(beh.params))


class BehaviorFailure(PushpullError, RuntimeError):
    """A behaviour returned NaN or infinite values, or the wrong shape."""

    exit_code = 1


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
        (pushpull/runtime/smallteam.py: the same numbers, faster); None: where it applies, unless the
        environment sets PUSHPULL_REFERENCE. False: always the numpy path.
        """
        self.team = team
        self.target = target
        self.seed = seed
        self.trials = list(trials)
        self.seeds = trial_seeds(seed, self.trials, seeds)
        pairs = list(zip(self.seeds, self.trials, strict=True))
        auto = choose(team.world.n_agents, len(self.trials))
        self.neighbors = auto if neighbors is None else neighbors
        self.motion = team.motion
        self._rngs = [trial_rng(s, t, NOISE) for s, t in pairs]
        self.asynchronous = self.motion.updates == "asynchronous"
        self._order_rngs = [trial_rng(s, t, ORDER) for s, t in pairs] if self.asynchronous else []
        self._noise = np.empty(0)
        # Random triggers draw from a stream of their own, so that they change no other number.
        self._draw_rngs = [trial_rng(s, t, TRIGGERS) for s, t in pairs] if team.draws else []
        self._uniform = np.empty(0)
        self._which: dict[int, tuple] = {}
        # Steps of noise drawn at once: fewer for big teams, so the block stays a few MiB.
        per_step = 2 * max(1, team.world.n_agents) * max(1, len(self.trials))
        self._block = max(1, min(NOISE_BLOCK, NOISE_FLOATS // per_step))
        # Per role and assemblage: the terms that can contribute, and the stateful ones. A
        # stateless behaviour used by several assemblages of a role with the same parameters
        # (AvoidObstacle, Wander, ...) is one object here, computed once per step.
        self._terms = []
        # For recording only: the column (see pushpull/outputs/vectors.py) of each of those terms.
        self._columns: list[list[list[int]]] = []
        column = 0
        for role in team.roles:
            same: dict[tuple, Behavior] = {}
            terms, columns = [], []
            for a in role.assemblages:
                active, cols = [], []
                for g, beh in zip(a.gains, a.behaviors, strict=True):
                    column += 1
                    if not beh.contributes():
                        continue
                    if not beh.stateful:
                        beh = same.setdefault(_identity(beh), beh)
                    active.append((g, beh))
                    cols.append(column - 1)
                terms.append((active, [b for b in a.behaviors if b.stateful]))
                columns.append(cols)
            self._terms.append(terms)
            self._columns.append(columns)
        self._n_columns = column
        if small is None:
            small = not reference_forced()
        fits = applies(
            team.world.n_agents, len(self.trials), self.neighbors, self.asynchronous, team.world
        )
        self._small = SmallTeam(self) if small and fits else None
        #: Which path steps the run: "scalar" (one trial of a few robots on Python floats, through
        #: the behaviours' kernels) or "numpy" (the batched reference path); the same numbers.
        self.path = "numpy" if self._small is None else "scalar"
        self._tap: np.ndarray | None = None  # [B, N, K, 2] this step's terms, when recording
        self._fired: np.ndarray | None = None  # [B, N] this step's transitions, when recording

    def _noise_at(self, step: int, n: int) -> np.ndarray:
        k = step % self._block
        if k == 0:
            self._noise = np.stack([g.random((self._block, n, 2)) for g in self._rngs], axis=1)
        return self._noise[k]

    def _uniform_at(self, step: int, n: int) -> np.ndarray | None:
        """[B, N, K] uniform numbers for the team's random triggers at this step (None if none)."""
        if not self._draw_rngs:
            return None
        k = step % self._block
        if k == 0:
            shape = (self._block, n, self.team.draws)
            self._uniform = np.stack([g.random(shape) for g in self._draw_rngs], axis=1)
        return self._uniform[k]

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
        """
        team, world = self.team, self.team.world
        b, n = len(self.trials), world.n_agents
        chosen = None if vectors is None else np.asarray(sorted(set(vectors)), dtype=np.int64)
        if chosen is not None and len(chosen) and not 0 <= chosen[0] <= chosen[-1] < n:
            raise ValueError(f"vectors: robots are numbered 0 to {n - 1}, not {chosen.tolist()}")
        trace_terms, trace_total, trace_fired = [], [], []
        self._tap = None if chosen is None else np.zeros((b, n, self._n_columns, 2))
        keep_fired = record or watch is not None
        self._fired = np.full((b, n), -1, dtype=np.int16) if keep_fired else None
        none_fired = np.full((b, n), -1, dtype=np.int16)
        self.target.reset()
        for role in team.roles:
            for asm in role.assemblages:
                for beh in asm.behaviors:
                    beh.reset(b)
        for trig in team.triggers():
            trig.reset(b)
        small = self._small
        if small is not None:
            small.reset()
        state = np.zeros((b, n), dtype=np.int64)
        for role in team.roles:
            state[:, role.agents] = role.initial
        time_in = np.zeros((b, n), dtype=np.int64)
        active = np.ones(b, dtype=bool)
        steps_run = np.full(b, steps)
        first_all = np.full(b, -1)
        n_states = len(team.state_names)
        occupancy = np.zeros((b, n_states), dtype=np.int64)
        meas = team.measure_agents
        n_meas = meas.stop - meas.start
        region = team.measure_region
        trace_pos, trace_state = [], []
        r2 = region.radius**2
        slot_base = np.arange(b)[:, None] * n_states
        urging = team.urges[state]
        hist = None  # agents per state in each running trial, [B, S]; recounted on change
        everyone = True  # no trial has stopped yet
        self._which = {}  # per role: which assemblage each agent runs; recomputed on change
        for t in range(steps + 1):
            pos = self.target.sense()
            if small is not None:
                p = small.sense(
                    pos, state, urging, time_in, self._noise_at(t, n), t, self._uniform_at(t, n)
                )
                inside = small.inside(p)
                if n_meas and first_all[0] < 0 and inside == n_meas and active[0]:
                    first_all = np.array([t])
            else:
                rel = pos[:, meas] - region.center
                rx, ry = rel[..., 0], rel[..., 1]
                inside = np.add.reduce(rx * rx + ry * ry <= r2, axis=1)
                if n_meas:
                    first_all = np.where(
                        (first_all < 0) & (inside == n_meas) & active, t, first_all
                    )
                p = Percepts.sense(
                    pos,
                    world,
                    state=state,
                    urging=urging,
                    time_in_state=time_in,
                    noise=self._noise_at(t, n),
                    step=t,
                    method=self.neighbors,
                    uniform=self._uniform_at(t, n),
                )
            if team.stop_when is not None:
                if small is not None:  # (one trial: stopping when it holds is the same)
                    stop = all(small.holds(team.stop_when, p)) and bool(active[0])
                    done = np.array([stop])
                else:
                    done = np.logical_and.reduce(team.stop_when(p), axis=1) & active
                    stop = _any(done)
                if stop:
                    steps_run = np.where(done, t, steps_run)
                    active = active & ~done
                    everyone, hist = False, None
            if record:
                trace_pos.append(pos.astype(np.float32))
            if t == steps or not (everyone or _any(active)):
                if record:
                    trace_state.append(state.astype(np.int16))
                    trace_fired.append(none_fired)
                if chosen is not None:  # no motion at the last step
                    trace_terms.append(np.zeros((b, len(chosen), self._n_columns, 2), np.float32))
                    trace_total.append(np.zeros((b, len(chosen), 2), np.float32))
                if watch is not None:
                    last = (trace_terms[-1], trace_total[-1]) if chosen is not None else (None,) * 2
                    watch(t, pos, state, none_fired, *last)
                final_inside = inside if small is None else np.array([inside])
                break
            # Stopped trials keep their last state, as they would if they had run alone.
            fired = self._fired
            if small is not None:  # one trial, running (everyone): the same steps on lists
                moved_to = small.transitions(p, fired)
                states = p.state if moved_to is None else moved_to
                new_state = None if moved_to is None else np.array([moved_to], dtype=state.dtype)
            else:
                if self.asynchronous:
                    new_state = self._one_at_a_time(p, state, urging, time_in, active)
                else:
                    new_state = self._transitions(p, state)
                if not everyone:
                    new_state = np.where(active[:, None], new_state, state)
                    if fired is not None:
                        fired = np.where(active[:, None], fired, -1).astype(np.int16)
            if new_state is not None:
                changed = new_state != state
                if _any(changed):
                    time_in = np.where(changed, 0, time_in)
                    state = new_state
                    urging = team.urges[state]
                    hist = None
                    self._which = {}
            if record:
                trace_state.append(state.astype(np.int16))
                trace_fired.append(fired.copy())
            # Under asynchronous updates the robots have moved already, each at its turn.
            if self.asynchronous:
                summed = self._turn_sums
            elif small is not None:
                sums, velocity = small.vectors(p, states)
                if chosen is not None:
                    summed = np.array(sums, dtype=float).reshape(1, n, 2)
            else:
                summed = self._vectors(p, state)
            if chosen is not None:
                keep = active[:, None, None]
                trace_terms.append(
                    np.where(keep[..., None], self._tap[:, chosen], 0.0).astype(np.float32)
                )
                trace_total.append(np.where(keep, summed[:, chosen], 0.0).astype(np.float32))
                self._tap[:] = 0.0
            if watch is not None:
                last = (trace_terms[-1], trace_total[-1]) if chosen is not None else (None,) * 2
                watch(t, pos, state, fired, *last)
            if not self.asynchronous:
                if small is None:
                    velocity = to_velocity(summed, self.motion)
                self.target.act(velocity, active)
            if hist is None:
                flat = (slot_base + state)[active].ravel()
                hist = np.bincount(flat, minlength=b * n_states).reshape(b, n_states)
            occupancy += hist
            time_in = time_in + (1 if everyone else active[:, None])
            if on_step is not None:
                on_step(t, active)
        steps_run = np.where(active, t, steps_run)
        self._tap = self._fired = None
        return RunResult(
            seed=self.seed,
            trials=self.trials,
            step_limit=steps,
            steps_run=steps_run,
            all_in_step=first_all,
            in_region=final_inside,
            n_measured=n_meas,
            occupancy=occupancy,
            state_names=team.state_names,
            trace_pos=np.stack(trace_pos) if record else None,
            trace_state=np.stack(trace_state) if record else None,
            vector_agents=None if chosen is None else chosen.tolist(),
            trace_terms=None if chosen is None else np.stack(trace_terms),
            trace_total=None if chosen is None else np.stack(trace_total),
            trace_fired=np.stack(trace_fired) if record else None,
        )

    def _one_at_a_time(
        self,
        p: Percepts,
        state: np.ndarray,
        urging: np.ndarray,
        time_in: np.ndarray,
        active: np.ndarray,
    ) -> np.ndarray:
        """Asynchronous updates: the robots of each trial take turns, in a random order drawn
        anew each step; each senses the moves made before its turn, steps its FSA and moves.

        Returns the states after every robot's turn (the robots have moved); the vectors each
        robot summed at its turn are left in `_turn_sums` (and its terms in `_tap`, when
        recording).
        """
        b, n = state.shape
        sums = np.zeros((b, n, 2))
        taps = None if self._tap is None else np.zeros_like(self._tap)
        fired = None if self._fired is None else np.full((b, n), -1, dtype=np.int16)
        order = np.stack([np.argsort(g.random(n), kind="stable") for g in self._order_rngs])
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
                )
            turn = np.zeros((b, n), dtype=bool)
            turn[rows, order[:, k]] = True
            turn &= active[:, None]
            new = np.where(turn, self._transitions(p, state), state)
            if fired is not None:
                fired = np.where(turn, self._fired, fired)
            if _any(new != state):
                state = new
                urging = self.team.urges[state]
                self._which = {}
            summed = self._vectors(p, state)
            sums = np.where(turn[..., None], summed, sums)
            if taps is not None:
                taps = np.where(turn[..., None, None], self._tap, taps)
            velocity = to_velocity(summed, self.motion)
            self.target.act(np.where(turn[..., None], velocity, 0.0), active)
        self._turn_sums = sums
        if taps is not None:
            self._tap[...] = taps
        if fired is not None:
            self._fired[...] = fired
        return state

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
            moved = np.zeros(cur.shape, dtype=bool)
            out = new[:, sl]
            taken = None if self._fired is None else self._fired[:, sl]
            for k, tr in enumerate(role.transitions):
                at = (cur == tr.source) & ~moved
                if not _any(at):
                    if tr.trigger.stateful:  # keeps its history current
                        tr.trigger(p)
                    continue
                fire = at & tr.trigger(p)
                out[fire] = tr.target
                if taken is not None:
                    taken[fire] = k
                moved |= fire
        return new

    def _vectors(self, p: Percepts, state: np.ndarray) -> np.ndarray:
        """Each agent's active assemblage: the gain-weighted sum of its behaviours' vectors."""
        b, n = state.shape
        out = np.zeros((b, n, 2))
        tap = self._tap
        for k, (role, terms) in enumerate(zip(self.team.roles, self._terms, strict=True)):
            sl = role.agents
            if sl.stop == sl.start:
                continue
            found = self._which.get(k)
            if found is None:
                which = role.assemblage_of_state[state[:, sl] - role.first_state]
                first = which.flat[0]
                single = first if np.logical_and.reduce(which == first, axis=None) else None
                users = [None if single is not None else which == i for i in range(len(terms))]
                found = self._which[k] = (single, users)
            single, users = found
            done: dict[int, np.ndarray] = {}  # this step's vectors of shared behaviours
            for i, (active, stateful) in enumerate(terms):
                used = users[i]
                if (single is not None and single != i) or (used is not None and not _any(used)):
                    # Nobody runs it: only keep stateful behaviours' state current.
                    for beh in stateful:
                        beh(p)
                    continue
                total = np.zeros((b, sl.stop - sl.start, 2))
                for j, (gain, beh) in enumerate(active):
                    vec = done.get(id(beh))
                    if vec is None:
                        vec = done[id(beh)] = beh(p)
                    weighted = vec if gain == 1.0 else gain * vec
                    total += weighted
                    if tap is not None:  # recording: keep the term where this assemblage runs
                        w = weighted if used is None else np.where(used[..., None], weighted, 0)
                        tap[:, sl, self._columns[k][i][j]] = w
                if used is None:
                    out[:, sl] = total
                else:
                    out[:, sl] = np.where(used[..., None], total, out[:, sl])
        if not np.logical_and.reduce(np.isfinite(out), axis=None):
            self._blame(p, state)
        return out

    def _blame(self, p: Percepts, state: np.ndarray) -> None:
        """Raise BehaviorFailure naming the first behaviour whose vectors are not finite."""
        for role in self.team.roles:
            sl = role.agents
            runs = set(role.assemblage_of_state[state[:, sl] - role.first_state].ravel().tolist())
            for i, asm in enumerate(role.assemblages):
                if i not in runs:
                    continue
                total = np.zeros((state.shape[0], sl.stop - sl.start, 2))
                for gain, beh in zip(asm.gains, asm.behaviors, strict=True):
                    vec = beh(p)
                    if not np.isfinite(vec).all():
                        raise BehaviorFailure(
                            f"behaviour {beh.name} in assemblage {asm.name} (role {role.name}) "
                            f"returned non-finite values at step {p.step}"
                        )
                    total += gain * vec
                if not np.isfinite(total).all():
                    raise BehaviorFailure(
                        f"assemblage {asm.name} (role {role.name}) summed to non-finite values"
                    )
