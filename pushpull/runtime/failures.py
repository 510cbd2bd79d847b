"""What the runtime raises when a behaviour's vectors cannot be used, naming the behaviour."""

from __future__ import annotations

import numpy as np

from pushpull.errors import PushpullError
from pushpull.runtime.team import Team
from pushpull.world import Percepts


class BehaviorFailure(PushpullError, RuntimeError):
    """A behaviour returned NaN or infinite values, or the wrong shape."""

    exit_code = 1


def blame(team: Team, p: Percepts, state: np.ndarray) -> None:
    """Raise BehaviorFailure naming the first behaviour whose vectors are not finite (in the
    assemblages that `state` runs), or the assemblage whose sum is not."""
    for role in team.roles:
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
