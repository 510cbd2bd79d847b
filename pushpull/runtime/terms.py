"""The terms each assemblage sums: its behaviours that can contribute, with their gains.

A stateless behaviour used by several assemblages of a role with the same parameters
(AvoidObstacle, Wander, ...) is one object here, computed once per step; stateful ones are
listed apart, because they must see every step whether or not their assemblage runs.
"""

from __future__ import annotations

from dataclasses import dataclass

from pushpull.behaviors.base import Behavior
from pushpull.runtime.team import Team

#: One assemblage: its contributing (gain, behaviour) terms and its stateful behaviours.
Terms = tuple[list[tuple[float, Behavior]], list[Behavior]]


def _identity(beh: Behavior) -> tuple:
    """What a stateless behaviour's output depends on: its class, parameters and agents."""
    a = beh.agents
    return (type(beh), a.start, a.stop, a.step, repr(beh.params))


@dataclass(frozen=True)
class TermPlan:
    """Per role, per assemblage: its `Terms`, and for recording the column of each term
    (every term of the team in file order, as pushpull/outputs/vectors.py lays them out)."""

    terms: list[list[Terms]]
    columns: list[list[list[int]]]
    n_columns: int

    @classmethod
    def of(cls, team: Team) -> TermPlan:
        terms: list[list[Terms]] = []
        columns: list[list[list[int]]] = []
        column = 0
        for role in team.roles:
            same: dict[tuple, Behavior] = {}
            role_terms: list[Terms] = []
            role_columns: list[list[int]] = []
            for a in role.assemblages:
                active: list[tuple[float, Behavior]] = []
                cols: list[int] = []
                for g, beh in zip(a.gains, a.behaviors, strict=True):
                    column += 1
                    if not beh.contributes():
                        continue
                    if not beh.stateful:
                        beh = same.setdefault(_identity(beh), beh)
                    active.append((g, beh))
                    cols.append(column - 1)
                role_terms.append((active, [b for b in a.behaviors if b.stateful]))
                role_columns.append(cols)
            terms.append(role_terms)
            columns.append(role_columns)
        return cls(terms, columns, column)
