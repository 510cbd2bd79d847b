"""The paper's seven behaviours (Appendix I), MissionLab's swirl, and the base class."""

from typing import Any

from pushpull.behaviors.base import Behavior, BindError, NoParams, unit
from pushpull.behaviors.noise import Wander
from pushpull.behaviors.places import AvoidObstacle, GoToGoal, StayNear, SwirlObstacle
from pushpull.behaviors.social import FollowShill, Pursue, Repel

BUILTIN_BEHAVIORS: list[type[Behavior[Any]]] = [
    Pursue,
    Repel,
    AvoidObstacle,
    SwirlObstacle,
    StayNear,
    FollowShill,
    GoToGoal,
    Wander,
]

__all__ = [
    "BUILTIN_BEHAVIORS",
    "AvoidObstacle",
    "Behavior",
    "BindError",
    "FollowShill",
    "GoToGoal",
    "NoParams",
    "Pursue",
    "Repel",
    "StayNear",
    "SwirlObstacle",
    "Wander",
    "unit",
]
