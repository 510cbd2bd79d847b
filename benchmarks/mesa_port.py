"""The paper's push/pull model written for Mesa, the agent-based modelling library: a peer to
time pushpull against (benchmarks/peer.py).

It is the model of scenarios/default.yaml and its missions and assemblages (the paper's
Appendix II as this project reads it), written the way a Mesa model is written: one `Agent` per
robot whose `step` senses its neighbours through a `ContinuousSpace` and picks its vector, and
whose `advance` moves it, so that every robot senses the same positions (as in pushpull, where
all robots sense, then all move). The numbers are the same as the YAML files':

- mark: AnchoredWander (StayNear start/goal 10 m, AvoidObstacle 6 m + 0.5 m margin, Repel all
  2 m, Wander x0.75) until it sees at least its threshold (1 or 2) of urging robots, then
  FollowShill (closest seen shill within 10 m, Repel pusher 10 m x1.35, AvoidObstacle x0.92,
  Repel marks and shills 3.5 m, Wander x0.25);
- shill: AnchoredWander until the pusher pushes (or 50 steps when there is no pusher), then
  GoToGoal + Wander x0.7 held for a mean of 2 steps + AvoidObstacle 3.2 m;
- pusher: a 50-step pause, then PushToGoal (Pursue 6 m behind the seen marks within 15 m that
  are not in the goal, Spread from pushers 5 m and marks 2.5 m, AvoidObstacle 6 m) until every
  mark is in the goal.

Robots see each other when the segment between them misses every obstacle. Velocities are
clipped (speed 0.221, at most 0.265 m a step) and robots kept in the arena and out of obstacles.
Random numbers come from Mesa's own generator, so the runs are not pushpull's runs; the
benchmark compares time per robot-step of the same computation, and prints how many marks each
moved as a check that the two are the same model.

Needs Mesa 3.3 or later (`pip install -e '.[bench]'`).
"""

from __future__ import annotations

import math

import mesa
from mesa.space import ContinuousSpace

EPS = 1e-9
START, GOAL, REGION_R = (20.0, 40.0), (220.0, 40.0), 10.0
WIDTH, HEIGHT = 240.0, 60.0
SPEED, MAX_SPEED = 0.221, 0.265
PAUSE = 50


def _unit(dx: float, dy: float) -> tuple[float, float, float]:
    d = math.hypot(dx, dy)
    return (dx / d, dy / d, d) if d > EPS else (0.0, 0.0, d)


class Robot(mesa.Agent):
    """One robot: its role, its FSA state and the vector it will move along."""

    def __init__(self, model: PushPull, role: str, threshold: int = 0):
        super().__init__(model)
        self.role = role
        self.threshold = threshold
        self.state = {"mark": "AnchoredWander", "shill": "AnchoredWander", "pusher": "Pause"}[role]
        self.time_in = 0
        self.held = None  # the GoToGoal wander's held direction
        self.vx = self.vy = 0.0

    # --- what a robot perceives ---------------------------------------------------------------
    def near(self, radius: float, roles: tuple[str, ...] | None = None):
        """(other, offset x, offset y, distance) of the seen robots within `radius`."""
        x, y = self.pos
        out = []
        for other in self.model.space.get_neighbors(self.pos, radius, include_center=True):
            if other is self or (roles is not None and other.role not in roles):
                continue
            ox, oy = x - other.pos[0], y - other.pos[1]
            if self.model.sees(self.pos, other.pos):
                out.append((other, ox, oy, math.hypot(ox, oy)))
        return out

    def urges(self) -> bool:
        return self.state in ("FollowShill", "GoToGoal", "PushToGoal")

    # --- behaviours -----------------------------------------------------------------------------
    def stay_near(self) -> tuple[float, float]:
        vx = vy = 0.0
        for cx, cy in (START, GOAL):
            ux, uy, d = _unit(cx - self.pos[0], cy - self.pos[1])
            if d <= REGION_R:
                vx, vy = vx + ux * d / REGION_R, vy + uy * d / REGION_R
        return vx, vy

    def avoid(self, sphere: float, margin: float = 0.5) -> tuple[float, float]:
        vx = vy = 0.0
        for (cx, cy), radius in self.model.obstacles:
            r = radius + margin
            top = r + sphere
            ux, uy, d = _unit(self.pos[0] - cx, self.pos[1] - cy)
            mag = 1e6 if d <= r else (top - d) / (top - r) if d <= top else 0.0
            vx, vy = vx + ux * mag, vy + uy * mag
        return vx, vy

    def repel(self, sphere: float, roles: tuple[str, ...] | None = None) -> tuple[float, float]:
        vx = vy = 0.0
        for _, ox, oy, d in self.near(sphere, roles):
            if EPS < d < sphere:
                w = (sphere - d) / (sphere * d)
                vx, vy = vx + w * ox, vy + w * oy
        return vx, vy

    def follow(self, sphere: float) -> tuple[float, float]:
        seen = self.near(sphere, ("shill",))
        if not seen:
            return 0.0, 0.0
        _, ox, oy, d = min(seen, key=lambda s: s[3])
        return (-ox / sphere, -oy / sphere) if d > EPS else (0.0, 0.0)

    def pursue(self) -> tuple[float, float]:
        sx = sy = 0.0
        count = 0
        for other, _, _, d in self.near(15.0, ("mark",)):
            gx, gy = other.pos[0] - GOAL[0], other.pos[1] - GOAL[1]
            if d <= 15.0 and gx * gx + gy * gy > REGION_R**2:
                sx, sy, count = sx + other.pos[0], sy + other.pos[1], count + 1
        if not count:
            return 0.0, 0.0
        cx, cy = sx / count, sy / count
        ax, ay, _ = _unit(cx - GOAL[0], cy - GOAL[1])
        ux, uy, _ = _unit(cx + 6.0 * ax - self.pos[0], cy + 6.0 * ay - self.pos[1])
        return ux, uy

    # --- one step: sense and choose (step), then move (advance) ----------------------------------
    def step(self) -> None:
        u0, u1 = self.model.random.random(), self.model.random.random()
        angle = 2.0 * math.pi * u0
        fresh = (math.cos(angle), math.sin(angle))
        if self.held is None or u1 < 1.0 / 2.0:
            self.held = fresh
        new = self.transition()
        if new != self.state:
            self.state, self.time_in = new, 0
        terms: list[tuple[float, tuple[float, float]]] = []
        if self.state == "AnchoredWander":
            terms = [(1, self.stay_near()), (1, self.avoid(6.0)), (1, self.repel(2.0))]
            terms.append((0.75, fresh))
        elif self.state == "FollowShill":
            terms = [(1, self.follow(10.0)), (1.35, self.repel(10.0, ("pusher",)))]
            terms += [(0.92, self.avoid(6.0)), (1, self.repel(3.5, ("mark", "shill")))]
            terms.append((0.25, fresh))
        elif self.state == "GoToGoal":
            ux, uy, _ = _unit(GOAL[0] - self.pos[0], GOAL[1] - self.pos[1])
            terms = [(1, (ux, uy)), (0.7, self.held), (1, self.avoid(3.2))]
        elif self.state == "PushToGoal":
            terms = [(1, self.pursue()), (1, self.repel(5.0, ("pusher",)))]
            terms += [(1, self.repel(2.5, ("mark",))), (1, self.avoid(6.0))]
        vx = sum(g * v[0] for g, v in terms)
        vy = sum(g * v[1] for g, v in terms)
        length = SPEED * math.hypot(vx, vy)
        scale = MAX_SPEED / length if length > MAX_SPEED else 1.0
        self.vx, self.vy = SPEED * vx * scale, SPEED * vy * scale

    def transition(self) -> str:
        model = self.model
        if self.role == "mark" and self.state == "AnchoredWander":
            urging = sum(1 for other, *_ in self.near(math.inf) if other.urges())
            return "FollowShill" if urging >= self.threshold else self.state
        if self.role == "shill" and self.state == "AnchoredWander":
            go = model.pushing if model.pushers else self.time_in >= PAUSE
            return "GoToGoal" if go else self.state
        if self.role == "pusher":
            if self.state == "Pause" and self.time_in >= PAUSE:
                return "PushToGoal"
            if self.state == "PushToGoal" and model.all_in:
                return "Done"
        return self.state

    def advance(self) -> None:
        x = min(max(self.pos[0] + self.vx, 0.0), WIDTH)
        y = min(max(self.pos[1] + self.vy, 0.0), HEIGHT)
        for (cx, cy), r in self.model.obstacles:
            d = math.hypot(x - cx, y - cy)
            if d < r:
                x, y = (cx + (x - cx) * r / d, cy + (y - cy) * r / d) if d > 0 else (cx + r, cy)
        self.model.space.move_agent(self, (x, y))
        self.time_in += 1


class PushPull(mesa.Model):
    """The default world (4 marks, 1 shill, 1 pusher) or any team and circular obstacles."""

    def __init__(
        self,
        marks: int = 4,
        shills: int = 1,
        pushers: int = 1,
        obstacles: tuple = (),
        seed: int | None = None,
    ):
        super().__init__(seed=seed)
        # Mesa's space leaves out its upper edges, where the arena's walls hold robots: a
        # little more room (the walls themselves are kept by `advance`).
        self.space = ContinuousSpace(WIDTH + 1.0, HEIGHT + 1.0, torus=False)
        self.obstacles = tuple(((float(c[0]), float(c[1])), float(r)) for c, r in obstacles)
        self.pushers = pushers
        self.robots: list[Robot] = []
        for i in range(marks):
            self.robots.append(Robot(self, "mark", threshold=1 if i < (marks + 1) // 2 else 2))
        self.robots += [Robot(self, "shill") for _ in range(shills)]
        self.robots += [Robot(self, "pusher") for _ in range(pushers)]
        for robot in self.robots:
            if robot.role == "pusher":
                at = (10.0, 40.0)
            else:  # uniform in the start region
                r = REGION_R * math.sqrt(self.random.random())
                a = 2.0 * math.pi * self.random.random()
                at = (START[0] + r * math.cos(a), START[1] + r * math.sin(a))
            self.space.place_agent(robot, at)
        self.marks = [r for r in self.robots if r.role == "mark"]
        self.pushing = False
        self.all_in = False

    def sees(self, a, b) -> bool:
        """Whether the segment from a to b misses every obstacle."""
        for (cx, cy), r in self.obstacles:
            sx, sy = b[0] - a[0], b[1] - a[1]
            len2 = sx * sx + sy * sy
            t = (sx * (cx - a[0]) + sy * (cy - a[1])) / len2 if len2 > 0 else 0.0
            t = min(max(t, 0.0), 1.0)
            gx, gy = a[0] + t * sx - cx, a[1] + t * sy - cy
            if gx * gx + gy * gy <= r * r:
                return False
        return True

    def in_goal(self) -> int:
        """Marks inside the goal region."""
        return sum(math.dist(m.pos, GOAL) <= REGION_R for m in self.marks)

    def step(self) -> None:
        self.pushing = any(r.state == "PushToGoal" for r in self.robots if r.role == "pusher")
        self.all_in = bool(self.marks) and self.in_goal() == len(self.marks)
        self.agents.do("step")
        self.agents.do("advance")
