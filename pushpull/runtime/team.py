"""The compiled team: what the runtime runs, as plain objects (numpy and bound behaviours).

`pushpull.spec.compile` makes one from a checked scenario; `pushpull.runtime.program` writes one as plain
data and reads it back where pydantic and the loaders are absent (an exported script).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pushpull.behaviors.base import Behavior
from pushpull.triggers import StateTable, Trigger
from pushpull.world import Region, World


@dataclass(frozen=True)
class Motion:
    """How a summed vector becomes a move (see `runtime.to_velocity`) and when robots move."""

    speed: float
    max_speed: float
    mode: str  # "clip" or "normalize"
    updates: str = "synchronous"  # or "asynchronous"


@dataclass
class CompiledAssemblage:
    """A weighted sum of bound behaviours."""

    name: str
    gains: list[float]
    behaviors: list[Behavior]
    labels: list[str]


@dataclass
class CompiledTransition:
    source: int  # global state id
    target: int
    trigger: Trigger


@dataclass
class CompiledRole:
    """One role's FSA as tables over global state ids."""

    name: str
    agents: slice
    mission: Any  # the loaded Mission (None where the team was read back from data)
    state_names: list[str]
    first_state: int  # global id of this role's first state
    initial: int
    assemblages: list[CompiledAssemblage]
    assemblage_of_state: np.ndarray  # [n_states] index into assemblages
    transitions: list[CompiledTransition]
    #: The bound trigger of each parsed trigger (by `id()` of the mission's TriggerNode, for the
    #: top mission and its sub-missions), as diagrams label them.
    bound: dict[int, Trigger] = field(default_factory=dict)


@dataclass
class Team:
    """Everything the runtime needs: the world, every role, and the global state tables."""

    world: World
    roles: list[CompiledRole]
    state_names: list[str]  # "role.state", by global id
    urges: np.ndarray  # [S] bool
    stop_when: Trigger | None
    measure_agents: slice
    measure_region: Region
    motion: Motion
    scenario: Any = None  # the loaded Scenario (None where read back from data)
    placements: dict[str, dict] = field(default_factory=dict)
    draws: int = 0  # uniform numbers per robot per step that random triggers need
    #: Every role's state ids, as the triggers were bound with.
    states: StateTable = field(default_factory=lambda: StateTable({}))

    def triggers(self) -> list[Trigger]:
        """Every compiled trigger expression: each transition's, then `stop_when`'s."""
        out = [t.trigger for role in self.roles for t in role.transitions]
        return out if self.stop_when is None else [*out, self.stop_when]
