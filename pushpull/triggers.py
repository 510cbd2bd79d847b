"""Perceptual triggers: the guards of FSA transitions, one bool per agent per trial."""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from pushpull.behaviors.base import BindError, Bound, NoParams, P, area_xy, has_kernel, indices
from pushpull.errors import did_you_mean
from pushpull.parameters import param

if TYPE_CHECKING:  # annotations only: validation need not import the world
    from pushpull.runtime.scalarpercepts import ScalarPercepts
    from pushpull.world import Percepts, World


class Trigger(Bound[P]):
    """A condition on the percepts, evaluated for every agent of a role in every trial.

    Set in every subclass: `name`, `Params` (a dataclass of `param` fields), `__call__`, and
    `describe` (the short text drawn on FSA diagrams; it must name every parameter that
    changes what the trigger means, from `self.params` alone). Optionally `formula`, `watches`,
    `stateful` with `reset`, and `draws`.
    """

    #: How missions refer to it: set on the class (a stand-in for a trigger not at hand, which
    #: only describes it, sets it on the instance).
    name: str
    Params: ClassVar[type[Any]] = NoParams
    formula: ClassVar[str] = ""
    #: True when the output depends on earlier calls (a history of positions): the runtime then
    #: calls the trigger every step, whether or not a robot is in its transition's source state.
    #: Set on the class, or on the instance where it depends on the parameters (as `Combined`).
    stateful: bool = False
    #: Uniform random numbers in [0, 1) this trigger needs per robot per step. The runtime draws
    #: them from each trial's own stream and hands them over as
    #: `p.uniform[:, self.agents, self.first_draw : self.first_draw + self.draws]`.
    draws: ClassVar[int] = 0

    def __init__(self, params: P, world: World, agents: slice, states: StateTable):
        super().__init__(params, world, agents)
        self.states = states
        self.first_draw = 0  # set by the compiler when the team has several random triggers

    def __call__(self, p: Percepts) -> np.ndarray:
        """[B, n] bool."""
        raise NotImplementedError

    def reset(self, batch: int) -> None:
        """Forget any state kept from an earlier run (called before the first step)."""

    def describe(self) -> str:
        return self.name

    def watches(self) -> list[tuple[str, str]]:
        """(role, state) pairs of other roles this trigger depends on (for team diagrams)."""
        return []

    def leaves(self) -> list[Trigger]:
        """The registered triggers this expression is made of (itself, for a registered one)."""
        return [self]

    def _broadcast(self, p: Percepts, value: np.ndarray) -> np.ndarray:
        return value[:, None].repeat(self.n, axis=1)

    # Optional, the scalar kernel: `def kernel(self, s: ScalarPercepts) -> list[bool]`, the
    # same values as __call__ for one trial, one per agent (see Behavior and docs/plugins.md).


def holds(trig: Trigger, s: ScalarPercepts) -> list[bool]:
    """`trig` for its agents in the one trial of `s`: its kernel where it has one, else
    its __call__ on the batched percepts."""
    if has_kernel(type(trig)):
        return trig.kernel(s)  # type: ignore[attr-defined, no-any-return]
    return trig(s.percepts)[0].tolist()  # type: ignore[no-any-return]


def inside_xy(s: ScalarPercepts, agents, area: tuple[float, float, float]) -> list[bool]:
    """`_inside` for the robots `agents` of one trial, in the same operations (`area`:
    `area_xy` of the region)."""
    c0, c1, r2 = area
    x, y = s.x, s.y
    return [(x[i] - c0) * (x[i] - c0) + (y[i] - c1) * (y[i] - c1) <= r2 for i in agents]


class StateTable:
    """Global state ids of every role's states, for triggers that watch other roles."""

    def __init__(
        self, ids: dict[str, dict[str, int]], groups: dict[str, dict[str, list[int]]] | None = None
    ):
        self.ids = ids
        self.groups = groups or {}  # role -> a state running a sub-mission -> the ids inside it

    def lookup_all(self, role: str, state: str, field: str) -> list[int]:
        """The ids of `state`: one, or every state inside it when it runs a sub-mission."""
        inside = self.groups.get(role, {}).get(state)
        return list(inside) if inside else [self.lookup(role, state, field)]

    def lookup(self, role: str, state: str, field: str) -> int:
        if role not in self.ids:
            raise BindError(
                "role", f"the scenario has no role '{role}'{did_you_mean(role, self.ids)}"
            )
        table = self.ids[role]
        if state not in table:
            known = [*table, *self.groups.get(role, {})]
            raise BindError(
                field, f"role '{role}' has no state '{state}'{did_you_mean(state, known)}"
            )
        return table[state]


def _inside(pos: np.ndarray, region) -> np.ndarray:
    rel = pos - region.center
    return rel[..., 0] ** 2 + rel[..., 1] ** 2 <= region.radius**2


@dataclass(frozen=True, kw_only=True)
class UrgedParams:
    threshold: int | None = param(None, ge=0, description="the same threshold for every agent")
    threshold_from: str | None = param(
        None, description="the per-agent attribute holding each agent's threshold"
    )
    range: float | None = param(
        None,
        gt=0,
        description="only urging agents this close count (m); any distance when omitted",
    )

    def __post_init__(self) -> None:
        if (self.threshold is None) == (self.threshold_from is None):
            raise ValueError("give exactly one of 'threshold' and 'threshold_from'")


class Urged(Trigger[UrgedParams]):
    """Enough urging agents are in sight: the number of seen agents whose state urges >= threshold."""

    name = "urged"
    per_trial_obstacles = True
    Params = UrgedParams
    formula = "count of seen agents j != i whose state urges >= threshold_i"

    def __init__(self, params, world, agents, states):
        super().__init__(params, world, agents, states)
        if params.threshold is not None:
            self.threshold = np.full(self.n, float(params.threshold))
        else:
            attr = params.threshold_from
            if attr not in world.attributes:
                raise BindError(
                    "threshold_from",
                    f"no agent attribute '{attr}'{did_you_mean(attr, world.attributes)}; "
                    "set it under the role's 'attributes' in the scenario",
                )
            self.threshold = world.attributes[attr][agents]
            if np.isnan(self.threshold).any():
                raise BindError(
                    "threshold_from", f"some agents of this role have no attribute '{attr}'"
                )
        # Only whether the count reaches the threshold matters: it is counted that far.
        self.cap = int(np.ceil(self.threshold.max(initial=0.0)))
        self.threshold_list = self.threshold.tolist()

    def __call__(self, p: Percepts) -> np.ndarray:
        count = p.seen_count(
            self.agents, slice(0, p.pos.shape[1]), self.params.range, p.urging, self.cap
        )
        return count >= self.threshold

    def kernel(self, s: ScalarPercepts) -> list[bool]:
        _, _, d, seen = s.geometry()
        urging, reach = s.urging, self.params.range
        out = []
        for k, i in enumerate(range(self.agents.start, self.agents.stop)):
            di, vi = d[i], seen[i]
            count = 0
            for j, u in enumerate(urging):
                if u and vi[j] and (reach is None or di[j] <= reach):
                    count += 1
            out.append(count >= self.threshold_list[k])
        return out

    def describe(self) -> str:
        thr = self.params.threshold_from or str(self.params.threshold)
        return f"urged >= {thr}{_within(self.params.range)}"


@dataclass(frozen=True, kw_only=True)
class RoleStateParams:
    role: str = param(description="the role watched")
    states: list[str] = param(min_length=1, description="the states that count")
    count: int = param(1, ge=1, description="how many agents of the role must be in them")


class RoleState(Trigger[RoleStateParams]):
    """Another role is doing something: at least `count` of its agents are in one of `states`."""

    name = "role_state"
    per_trial_obstacles = True
    Params = RoleStateParams
    formula = "#{agents of role in states} >= count"

    def __init__(self, params, world, agents, states):
        super().__init__(params, world, agents, states)
        self.ids = np.array(
            [
                k
                for i, s in enumerate(params.states)
                for k in states.lookup_all(params.role, s, f"states.{i}")
            ]
        )
        self.group = world.roles[params.role]
        self.id_set = set(self.ids.tolist())

    def __call__(self, p: Percepts) -> np.ndarray:
        state = p.state[:, self.group]
        among = state == self.ids[0]
        for other in self.ids[1:]:
            among |= state == other
        hit = np.add.reduce(among, axis=1) >= self.params.count
        return self._broadcast(p, hit)

    def kernel(self, s: ScalarPercepts) -> list[bool]:
        ids = self.id_set
        count = sum(1 for st in s.state[self.group] if st in ids)
        return [count >= self.params.count] * self.n

    def describe(self) -> str:
        many = f">= {self.params.count} " if self.params.count > 1 else ""
        return f"{many}{self.params.role}: {' | '.join(self.params.states)}"

    def watches(self) -> list[tuple[str, str]]:
        return [(self.params.role, s) for s in self.params.states]


@dataclass(frozen=True, kw_only=True)
class RoleParams:
    role: str = param(description="the role")


class RoleAbsent(Trigger[RoleParams]):
    """The team has no agent of a role (for missions that must also work without, say, a pusher)."""

    name = "role_absent"
    per_trial_obstacles = True
    Params = RoleParams
    formula = "the scenario gives the role no agents"

    def __call__(self, p: Percepts) -> np.ndarray:
        group = self.world.roles.get(self.params.role)
        absent = group is None or group.stop == group.start
        return np.full((p.pos.shape[0], self.n), absent)

    def kernel(self, s: ScalarPercepts) -> list[bool]:
        group = self.world.roles.get(self.params.role)
        return [group is None or group.stop == group.start] * self.n

    def describe(self) -> str:
        return f"no {self.params.role}"


@dataclass(frozen=True, kw_only=True)
class AfterParams:
    steps: int = param(ge=0, description="steps spent in the current state")


class After(Trigger[AfterParams]):
    """The agent has spent `steps` steps in its current state."""

    name = "after"
    per_trial_obstacles = True
    Params = AfterParams
    formula = "steps in the current state >= steps"

    def __call__(self, p: Percepts) -> np.ndarray:
        return p.time_in_state[:, self.agents] >= self.params.steps

    def kernel(self, s: ScalarPercepts) -> list[bool]:
        steps = self.params.steps
        return [t >= steps for t in s.time_in_state[self.agents]]

    def describe(self) -> str:
        return f"after {self.params.steps} steps"


@dataclass(frozen=True, kw_only=True)
class RegionParams:
    region: str = param(description="the region")


class InRegion(Trigger[RegionParams]):
    """The agent is inside a region."""

    name = "in_region"
    per_trial_obstacles = True
    Params = RegionParams
    formula = "|x - centre| <= radius"

    def __init__(self, params, world, agents, states):
        super().__init__(params, world, agents, states)
        self.area = self.region(params.region, "region")
        self.area_xy = area_xy(self.area)

    def __call__(self, p: Percepts) -> np.ndarray:
        return _inside(p.pos[:, self.agents], self.area)

    def kernel(self, s: ScalarPercepts) -> list[bool]:
        return inside_xy(s, range(self.agents.start, self.agents.stop), self.area_xy)

    def describe(self) -> str:
        return f"in {self.params.region}"


@dataclass(frozen=True, kw_only=True)
class AllInRegionParams:
    role: str = param(description="the role whose agents must all be inside")
    region: str = param(description="the region")


class AllInRegion(Trigger[AllInRegionParams]):
    """Every agent of a role is inside a region (false when the role has no agents)."""

    name = "all_in_region"
    per_trial_obstacles = True
    Params = AllInRegionParams
    formula = "all agents of role inside the region"

    def __init__(self, params, world, agents, states):
        super().__init__(params, world, agents, states)
        self.group = self.columns([params.role], "role")
        self.area = self.region(params.region, "region")
        self.group_list = indices(self.group, world.n_agents)
        self.area_xy = area_xy(self.area)

    def __call__(self, p: Percepts) -> np.ndarray:
        inside = _inside(p.pos[:, self.group], self.area)
        hit = np.logical_and.reduce(inside, axis=1) & (inside.shape[1] > 0)
        return self._broadcast(p, hit)

    def kernel(self, s: ScalarPercepts) -> list[bool]:
        inside = inside_xy(s, self.group_list, self.area_xy)
        return [all(inside) and len(inside) > 0] * self.n

    def describe(self) -> str:
        return f"every {self.params.role} in {self.params.region}"


def _within(reach: float | None) -> str:
    return "" if reach is None else f" within {reach:g} m"


@dataclass(frozen=True, kw_only=True)
class NearParams:
    role: str = param(description="the role of the robots that count")
    range: float = param(gt=0, allow_inf_nan=False, description="how close they must be (m)")
    count: int = param(1, ge=1, description="how many of them must be seen that close")


def _seen_within(trig: Trigger, p: Percepts, cols, reach: float) -> np.ndarray:
    """[B, n] int: robots of `cols` that each robot of `trig` sees within `reach`."""
    near = p.pairs(trig.agents, cols, reach)
    return near.count(near.visible & (near.dist <= reach))


class Near(Trigger[NearParams]):
    """At least `count` robots of `role` are in sight within `range` (the robot itself never counts)."""

    name = "near"
    per_trial_obstacles = True
    Params = NearParams
    formula = "#{j of role : j seen by i, |x_j - x_i| <= range} >= count"

    def __init__(self, params, world, agents, states):
        super().__init__(params, world, agents, states)
        self.cols = self.columns([params.role], "role")

    def __call__(self, p: Percepts) -> np.ndarray:
        return _seen_within(self, p, self.cols, self.params.range) >= self.params.count

    def describe(self) -> str:
        return f">= {self.params.count} {self.params.role}{_within(self.params.range)}"


@dataclass(frozen=True, kw_only=True)
class FarParams:
    role: str = param(description="the role of the robots that must be absent")
    range: float = param(gt=0, allow_inf_nan=False, description="the radius kept clear (m)")


class Far(Trigger[FarParams]):
    """No robot of `role` is in sight within `range` (the negation of `near` with count 1)."""

    name = "far"
    per_trial_obstacles = True
    Params = FarParams
    formula = "#{j of role : j seen by i, |x_j - x_i| <= range} = 0"

    def __init__(self, params, world, agents, states):
        super().__init__(params, world, agents, states)
        self.cols = self.columns([params.role], "role")

    def __call__(self, p: Percepts) -> np.ndarray:
        return _seen_within(self, p, self.cols, self.params.range) == 0

    def describe(self) -> str:
        return f"no {self.params.role}{_within(self.params.range)}"


@dataclass(frozen=True, kw_only=True)
class CountInRegionParams:
    role: str = param(description="the role whose robots are counted")
    region: str = param(description="the region they are counted in")
    at_least: int | None = param(None, ge=0, description="holds when the count is >= this")
    at_most: int | None = param(None, ge=0, description="holds when the count is <= this")
    seen: bool = param(
        False,
        description="count only the robots this robot sees (line of sight); all of them when false",
    )

    def __post_init__(self) -> None:
        if (self.at_least is None) == (self.at_most is None):
            raise ValueError("give exactly one of 'at_least' and 'at_most'")


class CountInRegion(Trigger[CountInRegionParams]):
    """The number of robots of `role` inside `region` is at least `at_least` (or at most `at_most`).

    Like `all_in_region`, it counts every robot of the role (a fact about the team, the same for
    every robot), unless `seen: true`, when each robot counts only those it sees.
    """

    name = "count_in_region"
    per_trial_obstacles = True
    Params = CountInRegionParams
    formula = "#{j of role : |x_j - centre| <= radius} >= at_least (or <= at_most)"

    def __init__(self, params, world, agents, states):
        super().__init__(params, world, agents, states)
        self.cols = self.columns([params.role], "role")
        self.area = self.region(params.region, "region")

    def __call__(self, p: Percepts) -> np.ndarray:
        inside = _inside(p.pos[:, self.cols], self.area)  # [B, m]
        if self.params.seen:
            pairs = p.pairs(self.agents, self.cols)
            count = pairs.count(pairs.visible & pairs.columns(inside))
        else:
            count = self._broadcast(p, np.add.reduce(inside, axis=1))
        if self.params.at_least is not None:
            return count >= self.params.at_least
        return count <= self.params.at_most

    def describe(self) -> str:
        prm = self.params
        bound = f">= {prm.at_least}" if prm.at_least is not None else f"<= {prm.at_most}"
        seen = " seen" if prm.seen else ""
        return f"{bound}{seen} {prm.role} in {prm.region}"


@dataclass(frozen=True, kw_only=True)
class NearObstacleParams:
    range: float = param(
        ge=0, allow_inf_nan=False, description="distance from the obstacle's surface (m)"
    )


class NearObstacle(Trigger[NearObstacleParams]):
    """The robot's centre is within `range` of an obstacle's surface."""

    name = "near_obstacle"
    Params = NearObstacleParams
    formula = "min over obstacles k of |x_i - c_k| - r_k <= range"

    def __call__(self, p: Percepts) -> np.ndarray:
        w = self.world
        pos = p.pos[:, self.agents]
        if not len(w.obstacle_radii):
            return np.zeros(pos.shape[:2], dtype=bool)
        rel = pos[:, :, None, :] - w.obstacle_centers  # [B, n, K, 2]
        gap = np.sqrt(rel[..., 0] ** 2 + rel[..., 1] ** 2) - w.obstacle_radii
        return np.logical_or.reduce(gap <= self.params.range, axis=2)

    def describe(self) -> str:
        return f"obstacle{_within(self.params.range)}"


#: The longest window of steps a trigger keeps a history over (`moved_less`).
MAX_WINDOW = 1_000_000


@dataclass(frozen=True, kw_only=True)
class MovedLessParams:
    distance: float = param(gt=0, allow_inf_nan=False, description="the least displacement (m)")
    # The trigger keeps its robots' positions over the window: bounded so that a file cannot
    # make it allocate without end (the run's admission counts what it keeps).
    steps: int = param(ge=1, le=MAX_WINDOW, description="over this many steps (at most 10^6)")


class MovedLess(Trigger[MovedLessParams]):
    """Stuck: the robot moved less than `distance` over its last `steps` steps in this state.

    It holds only once the robot has spent `steps` steps in its current state, so entering a
    state never counts the time before it.
    """

    name = "moved_less"
    per_trial_obstacles = True
    Params = MovedLessParams
    formula = "time in state >= steps and |x_i(t) - x_i(t - steps)| < distance"
    stateful = True

    def __init__(self, params, world, agents, states):
        super().__init__(params, world, agents, states)
        self.reset(0)

    def reset(self, batch: int) -> None:
        self._ring: np.ndarray | None = None  # positions of the last `steps` steps, by step % steps
        self._at = np.full(self.params.steps, -1)  # the step each slot holds
        self._last = -1

    def __call__(self, p: Percepts) -> np.ndarray:
        k = self.params.steps
        pos = p.pos[:, self.agents]
        ring = self._ring
        if ring is None or ring.shape[1:] != pos.shape or p.step < self._last:
            ring = self._ring = np.zeros((k, *pos.shape))
            self._at = np.full(k, -1)
            self._last = -1
        slot = p.step % k
        # Inf where no position from exactly `steps` steps ago is kept: then it cannot hold.
        fresh = self._at[slot] == p.step - k
        old = ring[slot].copy() if fresh else np.full(pos.shape, np.inf)
        if p.step != self._last:
            ring[slot] = pos
            self._at[slot] = p.step
            self._last = p.step
        d = pos - old
        moved = np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2)
        return (p.time_in_state[:, self.agents] >= k) & (moved < self.params.distance)

    def describe(self) -> str:
        return f"moved < {self.params.distance:g} m in {self.params.steps} steps"


@dataclass(frozen=True, kw_only=True)
class ChanceParams:
    p: float = param(ge=0, le=1, allow_inf_nan=False, description="probability per step")


class Chance(Trigger[ChanceParams]):
    """Holds with probability `p` at each step, for each robot on its own.

    The numbers come from each trial's own random stream for triggers (not the wander noise),
    so adding a `chance` trigger changes no other random number of a trial.
    """

    name = "chance"
    per_trial_obstacles = True
    Params = ChanceParams
    formula = "u_i(t) < p, u uniform on [0, 1) from the trial's trigger stream"
    draws = 1

    def __call__(self, p: Percepts) -> np.ndarray:
        if p.uniform is None:
            raise ValueError("the percepts carry no uniform numbers for 'chance' triggers")
        return p.uniform[:, self.agents, self.first_draw] < self.params.p

    def describe(self) -> str:
        return f"chance {self.params.p:g} per step"


class Combined(Trigger):
    """any_of / all_of / not over other triggers."""

    name = "combined"

    def __init__(self, op: str, children: list[Trigger], n: int):
        self.op = op
        self.children = children
        self.n = n
        self.stateful = any(c.stateful for c in children)

    def reset(self, batch: int) -> None:
        for c in self.children:
            c.reset(batch)

    def leaves(self) -> list[Trigger]:
        return [x for c in self.children for x in c.leaves()]

    def __call__(self, p: Percepts) -> np.ndarray:
        values = [c(p) for c in self.children]
        if self.op == "not":
            return ~values[0]
        out = values[0]
        for v in values[1:]:
            out = (out | v) if self.op == "any_of" else (out & v)
        return out

    def kernel(self, s: ScalarPercepts) -> list[bool]:
        values = [holds(c, s) for c in self.children]
        if self.op == "not":
            return [not v for v in values[0]]
        out = values[0]
        for v in values[1:]:
            if self.op == "any_of":
                out = [a or b for a, b in zip(out, v, strict=True)]
            else:
                out = [a and b for a, b in zip(out, v, strict=True)]
        return out

    def describe(self) -> str:
        if self.op == "not":
            return f"not ({self.children[0].describe()})"
        glue = " or " if self.op == "any_of" else " and "
        parts = [c.describe() for c in self.children]
        return glue.join(f"({s})" if (" or " in s or " and " in s) else s for s in parts)

    def watches(self) -> list[tuple[str, str]]:
        return [w for c in self.children for w in c.watches()]


COMBINATORS = ("any_of", "all_of", "not")
BUILTIN_TRIGGERS: list[type[Trigger[Any]]] = [
    Urged,
    RoleState,
    RoleAbsent,
    After,
    InRegion,
    AllInRegion,
    Near,
    Far,
    CountInRegion,
    NearObstacle,
    MovedLess,
    Chance,
]


class InScope(Trigger):
    """A trigger of a transition from a state that runs a sub-mission, compiled into one from
    each state inside it: time in state (`after`, `moved_less`) counts from entering the outer
    state, not from the last move between its inner states."""

    name = "in_scope"
    stateful = True

    def __init__(self, inner: Trigger, scope: np.ndarray, agents: slice):
        self.inner = inner
        self.scope = scope
        self.agents = agents
        self.n = agents.stop - agents.start
        self.reset(0)

    def reset(self, batch: int) -> None:
        self.inner.reset(batch)
        self._step = -1
        # At step `_step`: the outer state's clock, the state, the time in it and whether
        # inside the scope, [B, n] each; None before the first call.
        self._last: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None

    def __call__(self, p: Percepts) -> np.ndarray:
        state = p.state[:, self.agents]
        time = p.time_in_state[:, self.agents]
        inside = np.isin(state, self.scope)
        last = self._last
        if last is None or p.step < self._step or last[0].shape != state.shape:
            clock = time
        elif p.step == self._step:
            clock = last[0]
        else:
            # An inner move restarts the state's clock; the outer state's runs on (one step).
            last_clock, last_state, last_time, last_inside = last
            changed = state != last_state
            moved_inside = changed & last_inside & inside
            clock = np.where(
                changed,
                np.where(moved_inside, last_clock + 1, time),
                last_clock + time - last_time,
            )
        self._step = p.step
        self._last = (clock, state, time, inside)
        view = copy.copy(p)
        view.time_in_state = p.time_in_state.copy()
        view.time_in_state[:, self.agents] = clock
        return self.inner(view)

    def describe(self) -> str:
        return self.inner.describe()

    def watches(self) -> list[tuple[str, str]]:
        return self.inner.watches()

    def leaves(self) -> list[Trigger]:
        return self.inner.leaves()
