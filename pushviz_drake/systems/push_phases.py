"""What the Khepera and the arm adapters share: the discrete state of their push phases and
the small outputs read from it.

Discrete state layout (one vector, indices below): phase, pusher index taking P_L (-1: not
assigned), number of the selection being executed (0: none yet), start time and Lyapunov
value of the stall window (nan: no window open), last time the object and both pushers were
seen (nan: never), and why STOPPED was entered (an index into ``STOP_REASONS``).
"""

from __future__ import annotations

import numpy as np

from pushviz_drake.core.approach import STOP_REASONS, Phase
from pushviz_drake.core.stall import StallWindow, stall_step
from pushviz_drake.perception.features import ImageFeatures

PHASE, ROLE, COUNT, WINDOW_T, WINDOW_V, SEEN, REASON = range(7)


def initial_mode() -> np.ndarray:
    """The discrete state at the start: travelling, nothing assigned, nothing seen."""
    return np.array([float(Phase.TRAVEL), -1.0, 0.0, np.nan, np.nan, np.nan, 0.0])


def all_seen(features: ImageFeatures) -> bool:
    """The object and both pushers seen in this frame."""
    return features.valid and all(p.valid for p in features.pushers)


class PushPhases:
    """Mixin for a pusher adapter (LeafSystem) whose discrete state ``self._mode`` has the
    layout above. The adapter provides the ports ``self._features``, ``self._selection``,
    ``self._servo`` and ``self._commands`` (its own commands output), the settings
    ``self._lost_timeout``, ``self._stall_window``, ``self._stall_decrease`` and
    ``self._max_reselections``, and ``_assign_role(features, selection)``: the index of the
    pusher that takes P_L, or None when it cannot be told yet."""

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

    def _update(self, context, discrete_state):
        """The periodic phase update: lost-sight halt, phase advance, stall detection and
        re-selection, and the pusher roles (``_assign_role``)."""
        mode = context.get_discrete_state(self._mode).get_value().copy()
        phase, role, count = Phase(int(mode[PHASE])), int(mode[ROLE]), int(mode[COUNT])
        status = self._selection.Eval(context)
        selection = status.selection
        features = self._features.Eval(context)
        if phase in (Phase.DONE, Phase.STOPPED):
            return
        now = context.get_time()
        if all_seen(features):
            mode[SEEN] = now
        elif now - (0.0 if np.isnan(mode[SEEN]) else mode[SEEN]) > self._lost_timeout:
            # Out of sight too long (the object or a robot left the image, or is hidden):
            # halt rather than act on stale or missing features.
            mode[PHASE] = float(Phase.STOPPED)
            mode[REASON] = float(STOP_REASONS.index("lost sight"))
            discrete_state.get_mutable_vector(self._mode).SetFromVector(mode)
            return
        if selection is None or not features.valid:
            discrete_state.get_mutable_vector(self._mode).SetFromVector(mode)
            return
        arrived = all(self._commands.Eval(context).arrived)  # this frame's commands
        if count == 0:
            count = status.count
        servo = self._servo.Eval(context)
        if servo.converged:
            phase = Phase.DONE
        elif phase == Phase.RETREAT:
            if arrived and status.count > count:
                phase, role, count = Phase.TRAVEL, -1, status.count
        elif phase == Phase.PUSH:
            window = (
                None
                if np.isnan(mode[WINDOW_T])
                else StallWindow(mode[WINDOW_T], mode[WINDOW_V])
            )
            window, stalled = stall_step(
                window,
                now,
                servo.lyapunov,
                duration=self._stall_window,
                min_decrease=self._stall_decrease,
            )
            mode[WINDOW_T], mode[WINDOW_V] = window.start_time, window.start_value
            if stalled:
                reselections = status.count - 1
                phase = Phase.RETREAT if reselections < self._max_reselections else Phase.STOPPED
                if phase == Phase.STOPPED:
                    mode[REASON] = float(STOP_REASONS.index("stalled"))
                mode[WINDOW_T : WINDOW_V + 1] = np.nan
        elif arrived:  # TRAVEL, ALIGN, CONTACT
            phase = Phase(int(phase) + 1)
        if role < 0 and phase != Phase.RETREAT:
            assigned = self._assign_role(features, selection)
            role = role if assigned is None else assigned
        mode[PHASE], mode[ROLE], mode[COUNT] = float(phase), float(role), float(count)
        discrete_state.get_mutable_vector(self._mode).SetFromVector(mode)
