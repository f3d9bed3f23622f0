"""What the Khepera and the arm adapters share: the discrete state of their push phases and
the small outputs read from it.

Discrete state layout (one vector, indices below): phase, pusher index taking P_L (-1: not
assigned), number of the selection being executed (0: none yet), start time and Lyapunov
value of the stall window (nan: no window open), last time the object and both pushers were
seen (nan: never), and why STOPPED was entered (an index into ``STOP_REASONS``).
"""

from __future__ import annotations

import numpy as np

from pushviz_drake.core.approach import Phase
from pushviz_drake.perception.features import ImageFeatures

PHASE, ROLE, COUNT, WINDOW_T, WINDOW_V, SEEN, REASON = range(7)


def initial_mode() -> np.ndarray:
    """The discrete state at the start: travelling, nothing assigned, nothing seen."""
    return np.array([float(Phase.TRAVEL), -1.0, 0.0, np.nan, np.nan, np.nan, 0.0])


def all_seen(features: ImageFeatures) -> bool:
    """The object and both pushers seen in this frame."""
    return features.valid and all(p.valid for p in features.pushers)


class PushPhases:
    """Mixin for a LeafSystem whose discrete state ``self._mode`` has the layout above."""

    def _mode_of(self, context) -> tuple[Phase, int]:
        mode = context.get_discrete_state(self._mode).get_value()
        return Phase(int(mode[PHASE])), int(mode[ROLE])

    def _calc_reselect(self, context, output):
        mode = context.get_discrete_state(self._mode).get_value()
        retreating = int(mode[PHASE]) == Phase.RETREAT
        output.SetAtIndex(0, mode[COUNT] if retreating else -1.0)

    def stop_reason_index(self, context) -> int:
        """Index into STOP_REASONS of why the pushers were halted (0: they were not)."""
        return int(context.get_discrete_state(self._mode).GetAtIndex(REASON))
