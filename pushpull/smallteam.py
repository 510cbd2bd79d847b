"""The small-team path: one trial of a few robots stepped in plain Python floats.

For one trial of a handful of robots every array of the numpy path holds a few dozen numbers,
so a step costs what numpy charges per call (a microsecond or so, a few hundred calls a step),
not the arithmetic. Here the same arithmetic is done on Python floats, robot by robot and pair
by pair: for six robots that is a few thousand float operations, several times cheaper.

**The numbers are the numpy path's, bit for bit.** Python floats are IEEE doubles like numpy's
float64, and +, -, *, / and math.sqrt round the same way as numpy's elementwise operations, so
each kernel below repeats its behaviour's or trigger's expressions operation for operation
(x * x for numpy's x ** 2), and every sum over robots adds one term at a time from 0.0 in the
order of the robots, as np.bincount does on the dense path. Anything these kernels do not
cover is computed by the numpy code itself and its result read back: behaviours and triggers
without a kernel here (plugins', SwirlObstacle, the random and history triggers), Wander
(whose cosines come from numpy's), and a behaviour whose code has changed since its kernel was
written (`FINGERPRINTS`; tests/test_smallteam.py says which kernel to check). Runs this path
does not take at all: several trials at once, asynchronous updates, the KD-tree neighbour
method, more than `MAX_AGENTS` robots (`applies`).

tests/test_smallteam.py runs every shipped mission, scenario and option on both paths and
compares positions, states, transitions, recorded vectors and results at every step.
`PUSHPULL_REFERENCE=1` in the environment, or `Runtime(..., small=False)`, runs the numpy path.
"""

from __future__ import annotations

import hashlib
import linecache
import math
import os
from functools import cache

import numpy as np

from pushpull import neighbors, triggers
from pushpull.behaviors import base, noise, places, social
from pushpull.behaviors.base import EPS, Behavior
from pushpull.triggers import Trigger
from pushpull.world import Percepts, World

#: The most robots a trial may have for this path: from about 30 on, pair-by-pair Python costs
#: more than the numpy path's calls (docs/performance.md).
MAX_AGENTS = 24

#: Set to anything but 0 or empty to run the numpy (reference) path everywhere.
REFERENCE_ENV = "PUSHPULL_REFERENCE"


def reference_forced() -> bool:
    """Whether the environment asks for the numpy path."""
    return os.environ.get(REFERENCE_ENV, "") not in ("", "0")


def applies(n_agents: int, batch: int, method: str, asynchronous: bool, world: World) -> bool:
    """Whether a run may take this path."""
    return (
        batch == 1
        and n_agents <= MAX_AGENTS
        and method == "dense"
        and not asynchronous
        and not world.obstacles(1).varies
    )


# --- which kernels may serve ------------------------------------------------------------------
def _params_shape(cls: type) -> str:
    fields = cls.Params.model_fields
    return repr(sorted((k, repr(f.annotation), repr(f.default)) for k, f in fields.items()))


#: What else a class's numbers come from, besides its own methods.
_USES: dict[type, tuple] = {
    social.Repel: (neighbors.DensePairs.sum, neighbors.DenseIndex.query, base.unit),
    social.FollowShill: (neighbors.DenseIndex.nearest, neighbors.DensePairs.closest),
    social.Pursue: (neighbors.DensePairs.sum, neighbors.DensePairs.count, base.unit),
    places.StayNear: (base.unit,),
    places.GoToGoal: (base.unit,),
    places.AvoidObstacle: (base.unit, places._magnitude),
    triggers.Urged: (neighbors.DenseIndex.seen_count,),
    triggers.InRegion: (triggers._inside,),
    triggers.AllInRegion: (triggers._inside, Trigger._broadcast),
    triggers.RoleState: (Trigger._broadcast,),
}


def _source(fn) -> str:
    """The source lines of a function ("" when they cannot be read: its kernel is then off),
    found from its code object (inspect.getsource tokenizes, a hundred times slower)."""
    code = fn.__code__
    lines = linecache.getlines(code.co_filename)
    return "".join(lines[code.co_firstlineno - 1 : _last_line(code)])


def _last_line(code) -> int:
    ends = [end for _, end, _, _ in code.co_positions() if end]
    ends.extend(_last_line(c) for c in code.co_consts if hasattr(c, "co_positions"))
    return max(ends, default=code.co_firstlineno)


@cache
def fingerprint(cls: type) -> str:
    """A short hash of the code a kernel repeats for `cls`: its methods, its parameters'
    names, types and defaults, the helpers they call, and the dense line of sight."""
    parts = [_params_shape(cls), repr(EPS), _source(neighbors._dense_sight)]
    parts.append(_source(neighbors._hide))
    for name in ("__init__", "__call__", "contributes", "reset"):
        fn = cls.__dict__.get(name)
        if fn is not None:
            parts.append(_source(fn))
    parts.extend(_source(fn) for fn in _USES.get(cls, ()))
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


#: The fingerprint of each class's code as its kernel here repeats it.
FINGERPRINTS: dict[type, str] = {
    social.Repel: "8e3a5ba1b0ba5d05",
    social.FollowShill: "f17ae49b480fcf32",
    social.Pursue: "c985aad545b3c3fe",
    places.StayNear: "4b667d7b4dd5dd10",
    places.GoToGoal: "1e21ea7afad689e2",
    places.AvoidObstacle: "f26dee9977fce431",
    noise.Wander: "927f6aff5eaf8e20",
    triggers.Urged: "bf117ab622178373",
    triggers.RoleState: "92a592a1ded86682",
    triggers.RoleAbsent: "be115a5948609eed",
    triggers.After: "f60898772b29c2fc",
    triggers.InRegion: "72b91df2b9a19a08",
    triggers.AllInRegion: "49d9deeb5c77ed7f",
}


def _live(cls: type) -> bool:
    want = FINGERPRINTS.get(cls)
    return want is not None and fingerprint(cls) == want


def _indices(sel, n: int) -> list[int]:
    return np.arange(n)[sel].tolist()


# --- one step's percepts, as Python values --------------------------------------------------
class Step:
    """What the robots perceive at one step of one trial, as Python floats and lists.

    Also serves as the percepts of behaviours that only read `noise` and `step` (Wander);
    `percepts` is the numpy Percepts, built on first use, for everything else.
    """

    def __init__(self, pos, world, state, urging, time_in, noise_, step, uniform, sight):
        self.pos, self.world, self.step = pos, world, step
        self.noise, self.uniform = noise_, uniform
        self.slots, self.everyone = sight  # obstacles (centre, r squared, r); no one hidden
        self.state, self.urging, self.time_in_state = state, urging, time_in
        self.x = pos[0, :, 0].tolist()
        self.y = pos[0, :, 1].tolist()
        self._geometry = None
        self._percepts = None

    @property
    def percepts(self) -> Percepts:
        if self._percepts is None:
            self._percepts = Percepts(
                step=self.step,
                pos=self.pos,
                state=self.state,
                time_in_state=self.time_in_state,
                urging=self.urging,
                noise=self.noise,
                world=self.world,
                method="dense",
                uniform=self.uniform,
            )
        return self._percepts

    def geometry(self) -> tuple[list, list, list, list]:
        """ox[i][j], oy[i][j] (from j to i), d[i][j] and whether i sees j, as in
        neighbors._components and neighbors._dense_sight."""
        if self._geometry is None:
            x, y = self.x, self.y
            n = len(x)
            parts = neighbors._components(self.pos)  # the numpy path's own (a few calls)
            ox, oy, d = (a[0].tolist() for a in parts)
            slots = self.slots
            if not slots:
                seen = self.everyone  # nobody hidden; never written to
            else:
                seen = [row.copy() for row in self.everyone]
                for cx, cy, r2, r in slots:
                    # As neighbors._dense_sight does for many pairs: a segment is at least
                    # (d_i + d_j - |ij|) / 2 from the centre, so pairs with that clearly above
                    # the radius are seen; only the others take the exact test.
                    dc = [
                        math.sqrt((xi - cx) * (xi - cx) + (yi - cy) * (yi - cy))
                        for xi, yi in zip(x, y, strict=True)
                    ]
                    slack = 1e-9 * (1.0 + abs(cx) + abs(cy) + r + max(dc))
                    top = 2.0 * r + slack
                    for i in range(n):
                        xi, yi, row, dci, di = x[i], y[i], seen[i], dc[i], d[i]
                        for j in range(n):
                            if not row[j] or (dci + dc[j]) - di[j] > top:
                                continue
                            sx, sy = -ox[i][j], -oy[i][j]
                            len2 = sx * sx + sy * sy
                            safe = len2 if len2 > 0 else 1.0
                            t = (sx * (cx - xi) + sy * (cy - yi)) / safe
                            t = min(max(t, 0.0), 1.0)
                            gx = (xi + t * sx) - cx
                            gy = (yi + t * sy) - cy
                            if not gx * gx + gy * gy > r2:
                                row[j] = False
            self._geometry = (ox, oy, d, seen)
        return self._geometry


def _unit(vx: float, vy: float) -> tuple[float, float, float]:
    """base.unit for one vector: its unit vector (zero when ~0) and its norm."""
    norm = math.sqrt(vx * vx + vy * vy)
    inv = 1.0 / norm if norm > EPS else 0.0
    return vx * inv, vy * inv, norm


# --- behaviours -------------------------------------------------------------------------------
def _repel(beh, s: Step) -> list:
    ox, oy, d, seen = s.geometry()
    r = beh.params.sphere
    cols = beh._small_cols if len(beh._small_cols) < len(s.x) else None
    out = []
    for i in range(beh.agents.start, beh.agents.stop):
        sx = sy = 0.0
        if cols is None:  # every robot: the columns in order
            for dj, vj, oxj, oyj in zip(d[i], seen[i], ox[i], oy[i], strict=True):
                if vj and dj < r and dj > EPS:
                    w = (r - dj) / (r * dj)
                    sx += w * oxj
                    sy += w * oyj
        else:
            di, vi, oxi, oyi = d[i], seen[i], ox[i], oy[i]
            for j in cols:
                dj = di[j]
                if vi[j] and dj < r and dj > EPS:
                    w = (r - dj) / (r * dj)
                    sx += w * oxi[j]
                    sy += w * oyi[j]
        out.append((sx, sy))
    return out


def _follow_shill(beh, s: Step) -> list:
    ox, oy, d, seen = s.geometry()
    r = beh.params.sphere
    inv = 1.0 / r
    out = []
    for i in range(beh.agents.start, beh.agents.stop):
        best, at = math.inf, -1
        di, vi = d[i], seen[i]
        for j in beh._small_cols:
            dj = di[j]
            if vi[j] and dj <= r and dj < best:
                best, at = dj, j
        if at < 0:
            out.append((-0.0 * 0.0, -0.0 * 0.0))
            continue
        scale = inv if best <= r and best > EPS else 0.0
        out.append((-ox[i][at] * scale, -oy[i][at] * scale))
    return out


def _pursue(beh, s: Step) -> list:
    _, _, d, seen = s.geometry()
    prm = beh.params
    view = prm.view
    x, y = s.x, s.y
    cols = beh._small_cols
    if beh._small_ignore is not None:
        c0, c1, r2 = beh._small_ignore
        keep = [(x[j] - c0) * (x[j] - c0) + (y[j] - c1) * (y[j] - c1) > r2 for j in cols]
    else:
        keep = [True] * len(cols)
    g0, g1 = beh._small_goal
    out = []
    for i in range(beh.agents.start, beh.agents.stop):
        di, vi = d[i], seen[i]
        picked = [
            k for k, j in enumerate(cols) if vi[j] and (view is None or di[j] <= view) and keep[k]
        ]
        count = len(picked)
        if count == 0:
            out.append((0.0, 0.0))
            continue
        w = 1.0 / count
        cx = cy = 0.0
        for k in picked:
            j = cols[k]
            cx += w * x[j]
            cy += w * y[j]
        ax, ay, _ = _unit(cx - g0, cy - g1)
        tx, ty = cx + prm.distance * ax, cy + prm.distance * ay
        ux, uy, _ = _unit(tx - x[i], ty - y[i])
        out.append((ux, uy))
    return out


def _stay_near(beh, s: Step) -> list:
    r = beh.params.radius
    out = []
    centers = beh._small_centers
    for i in range(beh.agents.start, beh.agents.stop):
        xi, yi = s.x[i], s.y[i]
        sx = sy = 0.0
        for c0, c1 in centers:
            ux, uy, dist = _unit(c0 - xi, c1 - yi)
            m = dist / r if dist <= r else 0.0
            sx += ux * m
            sy += uy * m
        out.append((sx, sy))
    return out


def _go_to_goal(beh, s: Step) -> list:
    c0, c1 = beh._small_center
    out = []
    for i in range(beh.agents.start, beh.agents.stop):
        ux, uy, _ = _unit(c0 - s.x[i], c1 - s.y[i])
        out.append((ux, uy))
    return out


def _obstacle_slots(beh) -> list:
    """AvoidObstacle's obstacles as (centre x, centre y, r, max, max - r or None)."""
    prm = beh.params
    obstacles = beh.world.obstacles(1)
    slots = []
    for k in range(len(obstacles)):
        cx, cy, radius, _ = obstacles.slot(k)
        r = radius + prm.margin
        top = r + prm.sphere if prm.measured_from == "surface" else prm.sphere
        slots.append((cx, cy, r, top, top - r if top > r else None))
    return slots


def _avoid_obstacle(beh, s: Step) -> list:
    prm = beh.params
    out = []
    for i in range(beh.agents.start, beh.agents.stop):
        xi, yi = s.x[i], s.y[i]
        sx = sy = 0.0
        for cx, cy, r, top, span in beh._small_slots:
            ux, uy, dist = _unit(xi - cx, yi - cy)
            if dist <= r:
                mag = prm.inside
            elif dist <= top:
                mag = (top - dist) / span if span is not None else 0.0
            else:
                mag = 0.0
            sx += ux * mag
            sy += uy * mag
        out.append((sx, sy))
    return out


def _wander(beh, s: Step) -> list:
    """Wander.__call__ on the step's directions (`SmallTeam.fresh`: numpy's cosines)."""
    prm = beh.params
    lo, hi = beh.agents.start, beh.agents.stop
    first = beh._small_direction is None
    if prm.hold == "fixed" and not first and s.step % (int(prm.persistence) + 1):
        return beh._small_direction
    fresh = s.fresh[lo:hi]
    if first or beh.every_step or prm.hold == "fixed":
        new = fresh
    else:
        cut = 1.0 / prm.persistence
        old = beh._small_direction
        new = [f if u < cut else o for f, u, o in zip(fresh, s.u1[lo:hi], old, strict=True)]
    beh._small_direction = new  # (Wander keeps it as `direction`; this path, here)
    return new


BEHAVIORS = {
    social.Repel: _repel,
    social.FollowShill: _follow_shill,
    social.Pursue: _pursue,
    places.StayNear: _stay_near,
    places.GoToGoal: _go_to_goal,
    places.AvoidObstacle: _avoid_obstacle,
    noise.Wander: _wander,
}


# --- triggers ---------------------------------------------------------------------------------
def _urged(trig, s: Step) -> list:
    _, _, d, seen = s.geometry()
    urging = s._urging
    reach = trig.params.range
    out = []
    for k, i in enumerate(range(trig.agents.start, trig.agents.stop)):
        di, vi = d[i], seen[i]
        count = 0
        for j, u in enumerate(urging):
            if u and vi[j] and (reach is None or di[j] <= reach):
                count += 1
        out.append(count >= trig._small_threshold[k])
    return out


def _role_state(trig, s: Step) -> list:
    ids = trig._small_ids
    count = sum(1 for st in s._state[trig.group] if st in ids)
    return [count >= trig.params.count] * trig.n


def _role_absent(trig, s: Step) -> list:
    group = trig.world.roles.get(trig.params.role)
    return [group is None or group.stop == group.start] * trig.n


def _after(trig, s: Step) -> list:
    steps = trig.params.steps
    return [t >= steps for t in s._time_in[trig.agents]]


def _area(region) -> tuple:
    """A region's centre x, centre y and radius squared, as Python floats."""
    return (*region.center.tolist(), region.radius**2)


def _inside(s: Step, agents, area: tuple) -> list:
    c0, c1, r2 = area
    x, y = s.x, s.y
    return [(x[i] - c0) * (x[i] - c0) + (y[i] - c1) * (y[i] - c1) <= r2 for i in agents]


def _in_region(trig, s: Step) -> list:
    return _inside(s, range(trig.agents.start, trig.agents.stop), trig._small_area)


def _all_in_region(trig, s: Step) -> list:
    inside = _inside(s, trig._small_group, trig._small_area)
    return [all(inside) and len(inside) > 0] * trig.n


TRIGGERS = {
    triggers.Urged: _urged,
    triggers.RoleState: _role_state,
    triggers.RoleAbsent: _role_absent,
    triggers.After: _after,
    triggers.InRegion: _in_region,
    triggers.AllInRegion: _all_in_region,
}


def _prepare(obj, n: int) -> None:
    """Per-object lists the kernels read (made once per run)."""
    if hasattr(obj, "cols"):
        obj._small_cols = _indices(obj.cols, n)
    if isinstance(obj, triggers.Urged):
        obj._small_threshold = obj.threshold.tolist()
    if isinstance(obj, triggers.RoleState):
        obj._small_ids = set(obj.ids.tolist())
    if isinstance(obj, triggers.AllInRegion):
        obj._small_group = _indices(obj.group, n)
    if isinstance(obj, noise.Wander):
        obj._small_direction = None
    # The regions and obstacles do not change during a run: their numbers as Python floats.
    if isinstance(obj, social.Pursue):
        obj._small_goal = tuple(obj.goal.tolist())
        ignore = obj.ignore
        obj._small_ignore = None if ignore is None else (*ignore.center.tolist(), ignore.radius**2)
    if isinstance(obj, places.StayNear):
        obj._small_centers = obj.centers.tolist()
    if isinstance(obj, places.GoToGoal):
        obj._small_center = tuple(obj.center.tolist())
    if isinstance(obj, places.AvoidObstacle):
        obj._small_slots = _obstacle_slots(obj)
    if isinstance(obj, (triggers.InRegion, triggers.AllInRegion)):
        obj._small_area = _area(obj.area)


class SmallTeam:
    """The runtime's step on Python floats (see the module docstring)."""

    def __init__(self, runtime):
        self.runtime = runtime
        self.team = runtime.team
        self.n = self.team.world.n_agents
        motion = runtime.motion
        self._motion = (motion.mode == "normalize", motion.speed, motion.max_speed)
        self._behavior: dict = {}
        self._trigger: dict = {}
        self._wanders = False
        self._block = None
        self._fresh = None

    def reset(self) -> None:
        """Choose each behaviour's and trigger's kernel (before a run)."""
        n = self.n
        self._behavior = {}
        for terms in self.runtime._terms:
            for active, stateful in terms:
                for beh in [b for _, b in active] + stateful:
                    kernel = BEHAVIORS.get(type(beh))
                    if kernel is not None and _live(type(beh)):
                        _prepare(beh, n)
                        self._behavior[id(beh)] = kernel
        self._wanders = _wander in self._behavior.values()
        self._trigger = {}
        for trig in self.team.triggers():
            for leaf in _walk(trig):
                kernel = TRIGGERS.get(type(leaf))
                if kernel is not None and _live(type(leaf)):
                    _prepare(leaf, n)
                    self._trigger[id(leaf)] = kernel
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
        kernels = self._behavior
        self._plans = [
            [
                (a, [(g, b, kernels.get(id(b))) for g, b in active], stateful, columns)
                for a, ((active, stateful), columns) in enumerate(zip(terms, cols, strict=True))
            ]
            for terms, cols in zip(self.runtime._terms, self.runtime._columns, strict=True)
        ]
        self._transitions = [
            (
                role.agents.start,
                role.agents.stop,
                [(k, t.source, t.target, t.trigger) for k, t in enumerate(role.transitions)],
            )
            for role in self.team.roles
            if role.transitions
        ]
        self._cache: dict[tuple, list] = {}
        obstacles = self.team.world.obstacles(1)
        slots = []
        for k in range(len(obstacles)):
            cx, cy, r, _ = obstacles.slot(k)
            slots.append((cx, cy, r * r, r))
        self._sight = (slots, [[i != j for j in range(n)] for i in range(n)])
        meas, region = self.team.measure_agents, self.team.measure_region
        self._measured = range(meas.start, meas.stop), _area(region)
        self._block = self._fresh = None

    def sense(self, pos, state, urging, time_in, noise_, step, uniform) -> Step:
        """The step's percepts (`noise_` is the runtime's noise for this step)."""
        s = Step(pos, self.team.world, state, urging, time_in, noise_, step, uniform, self._sight)
        s._state = state[0].tolist()
        s._urging = urging[0].tolist()
        s._time_in = time_in[0].tolist()
        if self._wanders:
            rt = self.runtime
            if rt._noise is not self._block:  # a new block of noise: its directions at once
                self._block = rt._noise
                angle = 2.0 * np.pi * self._block[..., 0]
                fresh = np.empty(self._block.shape)
                np.cos(angle, out=fresh[..., 0])
                np.sin(angle, out=fresh[..., 1])
                self._fresh = fresh
            s.fresh = self._fresh[step % rt._block, 0].tolist()
            s.u1 = noise_[0, :, 1].tolist()
        return s

    def inside(self, s: Step) -> int:
        """How many measured robots are in the measured region (as the runtime counts)."""
        agents, area = self._measured
        return sum(_inside(s, agents, area))

    def holds(self, trig: Trigger, s: Step) -> list:
        """[n] bool of `trig` for its agents (the one trial)."""
        if isinstance(trig, triggers.Combined):
            values = [self.holds(c, s) for c in trig.children]
            if trig.op == "not":
                return [not v for v in values[0]]
            out = values[0]
            for v in values[1:]:
                if trig.op == "any_of":
                    out = [a or b for a, b in zip(out, v, strict=True)]
                else:
                    out = [a and b for a, b in zip(out, v, strict=True)]
            return out
        kernel = self._trigger.get(id(trig))
        if kernel is None:
            return trig(s.percepts)[0].tolist()
        return kernel(trig, s)

    def transitions(self, s: Step, fired: np.ndarray | None) -> list | None:
        """Runtime._transitions on Python values: the new states, None when none changed."""
        cur = s._state
        new = None
        taken = [-1] * self.n if fired is not None else None
        for lo, hi, transitions in self._transitions:
            mine = cur[lo:hi]
            moved = None
            for k, source, target, trig in transitions:
                if source not in mine or (moved is not None and all(moved)):
                    if trig.stateful:  # keeps its history current
                        self.holds(trig, s)
                    continue
                if moved is None:
                    moved = [False] * (hi - lo)
                at = [st == source and not m for st, m in zip(mine, moved, strict=True)]
                if not any(at):
                    if trig.stateful:
                        self.holds(trig, s)
                    continue
                fire = self.holds(trig, s)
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
        return new

    def _compute(self, beh: Behavior, s: Step) -> list:
        kernel = self._behavior.get(id(beh))
        if kernel is None:
            return beh(s.percepts)[0].tolist()
        return kernel(beh, s)

    def _plan(self, states: list) -> list:
        """Per role: each assemblage's terms, stateful behaviours, recording columns and the
        robots (offsets in the role) that run it, for these states (kept per states)."""
        key = tuple(states)
        found = self._cache.get(key)
        if found is None:
            found = []
            for k, lo, hi, first, asm in self._roles:
                which = [asm[st - first] for st in states[lo:hi]]
                plan = [
                    (terms, stateful, columns, [i for i, w in enumerate(which) if w == a])
                    for a, terms, stateful, columns in self._plans[k]
                ]
                found.append((lo, plan))
            if len(self._cache) > 4096:  # (a long run through many states: start again)
                self._cache.clear()
            self._cache[key] = found
        return found

    def vectors(self, s: Step, states: list) -> tuple[list, np.ndarray]:
        """Runtime._vectors and to_velocity on Python values: each robot's summed vector, and
        the [1, N, 2] velocities."""
        rt = self.runtime
        tap = rt._tap
        out = [(0.0, 0.0)] * self.n
        velocity = [(0.0, 0.0)] * self.n
        normalize, speed, max_speed = self._motion
        sqrt = math.sqrt
        check = 0.0  # stays zero while every sum is finite
        for lo, plan in self._plan(states):
            done: dict[int, list] = {}
            for terms, stateful, columns, rows in plan:
                if not rows:
                    for beh in stateful:  # nobody runs it: only keep its state current
                        self._compute(beh, s)
                    continue
                vecs = []
                for gain, beh, kernel in terms:
                    vec = done.get(id(beh))
                    if vec is None:
                        vec = kernel(beh, s) if kernel else beh(s.percepts)[0].tolist()
                        done[id(beh)] = vec
                    vecs.append((gain, vec))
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
        if check != 0.0:
            from pushpull.runtime import BehaviorFailure

            rt._blame(s.percepts, np.array([states]))  # names the behaviour
            raise BehaviorFailure(f"the summed vectors are not finite at step {s.step}")
        return out, np.array(velocity).reshape(1, self.n, 2)


def _walk(trig: Trigger):
    yield trig
    for c in getattr(trig, "children", ()):
        yield from _walk(c)
