"""Admission control: the memory a run would need, estimated before anything is allocated.

A run that cannot fit is refused at once, with the estimate and the memory this machine has
free, rather than dying of MemoryError a minute in. The estimate is a model, not a
measurement: robots x trials x the working state of a step, the neighbour pairs (dense
[B, N, N] arrays for small teams, KD-tree pair lists for large ones, whose size follows from
how densely the robots start and how far the behaviours look), the recorded trace, the
trace.csv text, and for an experiment the rows it sorts and reports. Its constants err on the
large side; `HEADROOM` leaves the rest of the machine some room.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from pushpull.errors import Problem, SpecError
from pushpull.parameters import as_dict
from pushpull.runtime.neighbors import choose
from pushpull.spec.reading import size_text

#: Bytes per robot per trial of a step's working arrays: positions, velocities, states,
#: noise, each behaviour's output and the percepts' per-robot parts.
PER_ROBOT = 2048
#: Bytes per entry of the dense [B, N, N] neighbour arrays (offsets, distances, sight, and
#: the temporaries that build them).
DENSE_ENTRY = 64
#: Bytes per neighbour pair in the KD-tree form's lists (indices, offsets, distances).
PAIR = 64
#: Bytes per robot per recorded step per trial (position and state).
TRACE_ENTRY = 24
#: Bytes per robot per step of trace.csv, held whole as text and then as bytes.
CSV_ENTRY = 120
#: Bytes per trial of an experiment's rows when they are sorted and reported.
ROW = 2048
#: The share of free memory a run may plan to use.
HEADROOM = 0.8
#: Parameter names that are how far a behaviour or trigger looks (m).
REACH = ("sphere", "radius", "range", "distance")


class TooBig(SpecError):
    """A run that would not fit in memory; the message gives the estimate and what is free."""


@dataclass
class Estimate:
    """The memory a run needs, in bytes, in parts."""

    parts: dict[str, int] = field(default_factory=dict)

    @property
    def total(self) -> int:
        return sum(self.parts.values())

    def text(self) -> str:
        parts = ", ".join(f"{k} {size_text(v)}" for k, v in self.parts.items() if v)
        return f"about {size_text(self.total)} ({parts})"


def free_memory() -> int | None:
    """The memory this process may still use: MemAvailable, or less under a cgroup limit."""
    free = None
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    free = int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        try:
            free = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            free = None
    for limit_file, used_file in (
        ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
        (
            "/sys/fs/cgroup/memory/memory.limit_in_bytes",
            "/sys/fs/cgroup/memory/memory.usage_in_bytes",
        ),
    ):
        try:
            limit = Path(limit_file).read_text().strip()
            used = int(Path(used_file).read_text().strip())
        except (OSError, ValueError):
            continue
        if limit.isdigit() and int(limit) < 2**60:
            room = max(int(limit) - used, 0)
            free = room if free is None else min(free, room)
        break
    return free


def _reach(scenario) -> float:
    """The farthest any of the team's behaviours or triggers looks (m); the arena's diagonal
    when one looks without limit."""
    a = scenario.spec.arena
    diagonal = math.hypot(a.width, a.height)
    far = 0.0
    for mission in scenario.missions.values():
        for asm in mission.assemblages.values():
            for term in asm.terms:
                for name, value in as_dict(term.params).items():
                    if name in REACH and isinstance(value, int | float):
                        far = max(far, float(value))
    return min(far, diagonal) if far > 0 else diagonal


def _crowding(scenario) -> float:
    """Robots per square metre where they start most densely (at least one per arena)."""
    spec = scenario.spec
    area = spec.arena.width * spec.arena.height
    n = sum(rs.count for rs in spec.team.values())
    densest = n / area
    per_region: dict[str, int] = {}
    for rs in spec.team.values():
        if rs.placement.uniform_in in spec.regions:
            per_region[rs.placement.uniform_in] = (
                per_region.get(rs.placement.uniform_in, 0) + rs.count
            )
        elif rs.placement.at is not None and len(rs.placement.at) == 1 and rs.count > 1:
            spread = math.pi * max(rs.placement.jitter, 0.5) ** 2
            densest = max(densest, rs.count / spread)
    for name, count in per_region.items():
        r = spec.regions[name].radius
        densest = max(densest, count / (math.pi * r * r))
    return densest


def estimate_run(
    scenario, batch: int, steps: int, record: bool = False, csv: bool = False
) -> Estimate:
    """The memory of `batch` trials of `scenario` run together for `steps` steps."""
    n = sum(rs.count for rs in scenario.spec.team.values())
    est = Estimate()
    est.parts["robots"] = PER_ROBOT * n * batch
    if choose(n, batch) == "dense":
        est.parts["neighbours"] = DENSE_ENTRY * batch * n * n
    else:
        reach = _reach(scenario)
        near = min(n, max(16.0, _crowding(scenario) * math.pi * reach * reach))
        est.parts["neighbour pairs"] = int(PAIR * batch * n * near)
    if record:
        est.parts["trace"] = TRACE_ENTRY * (steps + 1) * n * batch
    if csv:
        est.parts["trace.csv"] = CSV_ENTRY * (steps + 1) * n
    return est


def admit(est: Estimate, where: Problem, what: str, hint: str, free: int | None = None) -> None:
    """Refuse (TooBig, located at `where`) a run whose estimate does not fit in free memory."""
    free = free_memory() if free is None else free
    if free is None or est.total <= HEADROOM * free:
        return
    raise TooBig(
        [
            Problem(
                where.file,
                where.line,
                where.col,
                f"{what} needs {est.text()} of memory; this machine has {size_text(free)} free. "
                + hint,
            )
        ]
    )


__all__ = ["Estimate", "TooBig", "admit", "estimate_run", "free_memory"]
