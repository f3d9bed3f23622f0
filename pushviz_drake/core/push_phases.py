"""The decisions both pusher adapters (Khepera, dual arm) share, one frame at a time.

Phases: ``TRAVEL -> ALIGN -> CONTACT -> PUSH`` (each advance once every pusher has arrived),
``DONE`` once the servo has converged. While pushing, a stall (the Lyapunov value (54) not
falling by a fraction ``stall_decrease`` over ``stall_window`` seconds, :mod:`.stall`) sends the
pushers to ``RETREAT`` and asks for a new selection; once they are clear and the new selection
is there, the approach starts again from ``TRAVEL``. After ``max_reselections`` re-selections a
further stall ends in ``STOPPED``, and so does losing sight of the object or of a pusher for
more than ``lost_timeout`` seconds, and pushing an object that does not move (``StillTest``:
"cannot move"). Which pusher takes P_L (its role) is decided once every
pusher is seen, and decided again after each re-selection; while they travel, the pushers
trade points when that makes the longer way clearly shorter.

Everything here is in the object frame O (metres) or in image units as given; no camera model.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.approach import (
    STOP_REASONS,
    ApproachTargets,
    Phase,
    approach_targets,
    assign_pushers,
)
from pushviz_drake.core.stall import StallWindow, StillTest, StillWindow, stall_step, still_step


@dataclass(frozen=True)
class PhaseState:
    """Where the push of one object stands (the adapters' state between frames)."""

    phase: Phase
    #: Index of the pusher that takes P_L; None while not assigned.
    role: int | None
    #: Number of the selection being executed (0: none yet).
    count: int
    #: The stall detector's open window while pushing (None: no window open).
    window: StallWindow | None
    #: Last time (s) the object and every pusher were seen (None: never).
    last_seen: float | None
    #: Why STOPPED was entered: one of ``STOP_REASONS`` ("" while not stopped).
    stop_reason: str
    #: The cannot-move test's window (None: not started).
    still: StillWindow | None = None

    @classmethod
    def initial(cls) -> PhaseState:
        """At the start: travelling, nothing assigned, nothing seen."""
        return cls(Phase.TRAVEL, None, 0, None, None, STOP_REASONS[0])

    def __post_init__(self):
        if self.stop_reason not in STOP_REASONS:
            raise ValueError(f"stop_reason {self.stop_reason!r} not in {STOP_REASONS}")


@dataclass(frozen=True)
class Frame:
    """What one camera frame tells the phase logic."""

    #: Simulation time of the frame (s).
    time: float
    #: The object is seen (its homography measured).
    object_seen: bool
    #: The object and every pusher are seen.
    all_seen: bool
    #: A selection (direction and pushing points) is available.
    selected: bool
    #: Number of the current selection (0: none yet).
    selection_count: int
    #: Every pusher has arrived where this frame's commands were taking it.
    arrived: bool
    #: The visual servo has converged.
    converged: bool
    #: The servo's Lyapunov value (54) in this frame, or (``planned``) the planner's measure
    #: of the path left on a leg.
    lyapunov: float
    #: Re-selections (or replans) the selector has made so far.
    reselections: int = 0
    #: The planner found no way to the target: halt before moving.
    infeasible: bool = False
    #: ``lyapunov`` is the planner's path left, not V (the stall window restarts on a change).
    planned: bool = False
    #: The object's homography (read only when ``object_seen``) and whether the pushers push
    #: it in this frame's commands (for the cannot-move test).
    object_homography: np.ndarray | None = None
    pushing: bool = False


def sight_lost(last_seen: float | None, time: float, lost_timeout: float) -> bool:
    """Everything has not been seen together for more than ``lost_timeout`` seconds by
    ``time`` (counted from time 0 when it never was)."""
    return time - (0.0 if last_seen is None else last_seen) > lost_timeout


def next_phase_state(
    state: PhaseState,
    frame: Frame,
    *,
    stall_window: float,
    stall_decrease: float,
    max_reselections: int,
    lost_timeout: float,
    assign_role: Callable[[int | None], int | None],
    still_test: StillTest | None = None,
) -> PhaseState:
    """The state after ``frame``: lost-sight halt, phase advance, stall detection and
    re-selection, and the role. ``assign_role(role)`` gives the pusher taking P_L from this
    frame, the one in use being ``role`` (None: still open), or None while it cannot be told
    (a pusher unseen; a role in use is kept then); it is called while the role is open and
    the pushers are not retreating, and on every frame of TRAVEL. With ``still_test`` an
    object that has not moved over its duration of pushing halts the pushers ("cannot
    move")."""
    if state.phase in (Phase.DONE, Phase.STOPPED):
        return state
    if still_test is not None:
        still, cannot_move = still_step(
            state.still, frame.object_homography if frame.object_seen else None,
            pushing=frame.pushing and state.phase == Phase.PUSH, test=still_test)
        state = dataclasses.replace(state, still=still)
        if cannot_move:
            return dataclasses.replace(state, phase=Phase.STOPPED, stop_reason="cannot move")
    if frame.all_seen:
        state = dataclasses.replace(state, last_seen=frame.time)
    elif sight_lost(state.last_seen, frame.time, lost_timeout):
        # Out of sight too long (the object or a pusher left the image, or is hidden): halt
        # rather than act on stale or missing features.
        return dataclasses.replace(state, phase=Phase.STOPPED, stop_reason="lost sight")
    if frame.infeasible:
        return dataclasses.replace(state, phase=Phase.STOPPED, stop_reason="infeasible")
    if not frame.selected or not frame.object_seen:
        return state
    phase, role, window, reason = state.phase, state.role, state.window, state.stop_reason
    count = state.count if state.count != 0 else frame.selection_count
    if frame.converged:
        phase = Phase.DONE
    elif frame.selection_count > count and phase != Phase.RETREAT:
        # A new leg on another face (the planner's): leave the object, then approach anew.
        if phase in (Phase.CONTACT, Phase.PUSH):
            phase, window = Phase.RETREAT, None
        else:
            phase, role, count = Phase.TRAVEL, None, frame.selection_count
    elif phase == Phase.RETREAT:
        if frame.arrived and frame.selection_count > count:
            phase, role, count = Phase.TRAVEL, None, frame.selection_count
    elif phase == Phase.PUSH:
        window, stalled = stall_step(
            window,
            frame.time,
            frame.lyapunov,
            duration=stall_window,
            min_decrease=stall_decrease,
            kind=int(frame.planned),
        )
        if stalled:
            phase = after_stall(frame.reselections, max_reselections)
            if phase == Phase.STOPPED:
                reason = "stalled"
            window = None
    elif frame.arrived:  # TRAVEL, ALIGN, CONTACT
        phase = Phase(int(phase) + 1)
    if (role is None and phase != Phase.RETREAT) or phase == Phase.TRAVEL:
        assigned = assign_role(role)
        role = role if assigned is None else assigned
    return PhaseState(phase, role, count, window, state.last_seen, reason, state.still)


def after_stall(reselections: int, max_reselections: int) -> Phase:
    """RETREAT (for a new selection) while the re-selections (or replans) so far are fewer
    than ``max_reselections``, STOPPED after that."""
    return Phase.RETREAT if reselections < max_reselections else Phase.STOPPED


def reselect_request(state: PhaseState) -> int:
    """For the selector: while retreating, the number of the selection given up on; -1
    otherwise."""
    return state.count if state.phase == Phase.RETREAT else -1


def point_targets(
    selection, *, radius: float, standoff: float
) -> tuple[ApproachTargets, ApproachTargets]:
    """Approach targets (:func:`approach_targets`) of the pushing points (P_L, P_R) of
    ``selection`` (a :class:`~pushviz_drake.core.selection.Selection`) for a pusher of
    ``radius``, ``standoff`` behind the contact along the direction each point is pushed in
    (``Selection.push_directions``)."""
    return tuple(
        approach_targets(point, normal, direction, radius=radius, standoff=standoff)
        for point, normal, direction in zip(
            (selection.push.P_L, selection.push.P_R),
            (selection.normal_L, selection.normal_R),
            selection.push_directions,
            strict=True,
        )
    )


def targets_by_pusher(
    targets: tuple[ApproachTargets, ApproachTargets], role: int
) -> tuple[ApproachTargets, ApproachTargets]:
    """``targets`` (of P_L, P_R) reordered by pusher: pusher ``role`` takes P_L."""
    return (targets[0], targets[1]) if role == 0 else (targets[1], targets[0])


def assign_role(
    positions: Sequence[np.ndarray | None],
    targets: tuple[ApproachTargets, ApproachTargets],
    obstacle: np.ndarray,
    region: np.ndarray | None = None,
    margin: float = 0.0,
    current: int | None = None,
) -> int | None:
    """The pusher that takes P_L: the pairing of pushers (at ``positions``, None for one that
    is not seen) with the standoffs of ``targets`` (of P_L, P_R) whose longer path around
    ``obstacle`` (kept ``margin`` inside the workspace ``region`` where it can) is shorter
    (:func:`assign_pushers`; the role in use, ``current``, changes only for a clearly
    shorter one). None while a pusher is not seen: its position is not known."""
    if any(position is None for position in positions):
        return None
    return provisional_role(np.array(positions), targets, obstacle, region, margin, current)


def provisional_role(
    positions: np.ndarray, targets: tuple[ApproachTargets, ApproachTargets], obstacle: np.ndarray,
    region: np.ndarray | None = None, margin: float = 0.0, current: int | None = None,
) -> int:
    """The pairing of :func:`assign_role` from ``positions`` as they are read, for one frame's
    commands while the role is still open (a pusher not seen is not driven then, so where it
    is read to be only decides which point the other heads for meanwhile)."""
    standoffs = (targets[0].standoff, targets[1].standoff)
    pairing = None if current is None else (current, 1 - current)
    return assign_pushers(positions, standoffs, obstacle, region, margin, pairing)[0]
