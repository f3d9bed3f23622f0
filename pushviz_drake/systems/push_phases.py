"""What the Khepera and the arm adapters share as Drake systems: the parameters and state of
their push phases, the input ports, the periodic phase update (decided by
:func:`pushviz_drake.core.push_phases.next_phase_state`) and the outputs read from the state.

The state is a :class:`~pushviz_drake.core.push_phases.PhaseState`, kept in one discrete state
vector (``_pack``/``_unpack`` are the only code that knows its layout) rather than in an
abstract state: an abstract state is written by unrestricted updates, which Drake runs before
every system's discrete updates of the same time, so the selector would see a new phase (and
its ``reselect`` request) one frame earlier than it does with one discrete update for all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from pushviz_drake.core.approach import STOP_REASONS, WAYPOINT_MARGIN, Phase, standoff_within
from pushviz_drake.core.homography import apply_homography, invert_homography
from pushviz_drake.core.polygon import inflate_polygon, signed_area
from pushviz_drake.core.push_phases import (
    Frame,
    PhaseState,
    assign_role,
    next_phase_state,
    point_targets,
    reselect_request,
)
from pushviz_drake.core.stall import StallWindow, StillTest, StillWindow
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.systems.controller import SelectionStatus, ServoOutput


@dataclass(frozen=True)
class PushPhaseParams:
    """Settings of the push phases common to both robot kinds."""

    #: Camera frame period (s): the phase update's period.
    period: float
    #: Distance (m) behind the contact position along the motion direction where a pusher
    #: lines up before pushing.
    standoff: float
    #: Pusher speed per image speed (m/s per px/s).
    speed_scale: float
    #: Stall detection (see :mod:`pushviz_drake.core.stall`): window (s), least decrease.
    stall_window: float
    stall_decrease: float
    #: Re-selections allowed after stalls before a stall STOPs.
    max_reselections: int
    #: Seconds without seeing the object and every pusher before STOPPED.
    lost_timeout: float
    #: The cannot-move test (see :class:`~pushviz_drake.core.stall.StillTest`): seconds of
    #: pushing (0: no test) and the least motion (m) that counts.
    cannot_move_time: float = 0.0
    still_distance: float = 0.005

    @classmethod
    def from_scenario(cls, scenario) -> PushPhaseParams:
        """From a :class:`~pushviz_drake.scenario.Scenario`'s controller settings and camera
        rate (the settings only: nothing the controller side may not know)."""
        k = scenario.controller
        return cls(
            period=1.0 / scenario.camera.rate_hz,
            standoff=float(k.approach_standoff),
            speed_scale=float(k.speed_scale),
            stall_window=float(k.stall_window),
            stall_decrease=float(k.stall_decrease),
            max_reselections=int(k.max_replans if k.planner == "auto" else k.max_reselections),
            lost_timeout=float(k.lost_timeout),
            cannot_move_time=float(k.cannot_move_time),
            still_distance=float(k.still_distance),
        )


def all_seen(features: ImageFeatures) -> bool:
    """The object and both pushers seen in this frame."""
    return features.valid and all(p.valid for p in features.pushers)


#: Where the phase sits in the packed state (read alone by ``phase``, every simulator step).
_PHASE_INDEX = 0
#: Below this commanded speed (m/s) the pushers barely press on the object (the law's speed
#: fading at its goal): no test of whether it can be moved.
STILL_PUSH_SPEED = 0.01


def _pack(state: PhaseState) -> np.ndarray:
    window, still = state.window, state.still
    return np.array(
        [
            float(state.phase),
            -1.0 if state.role is None else float(state.role),
            float(state.count),
            np.nan if window is None else window.start_time,
            np.nan if window is None else window.start_value,
            np.nan if window is None else float(window.kind),
            np.nan if state.last_seen is None else state.last_seen,
            float(STOP_REASONS.index(state.stop_reason)),
            *((np.nan,) * 5 if still is None else (*still.g, *still.a, still.pushed)),
        ]
    )


def _unpack(vector: np.ndarray) -> PhaseState:
    phase, role, count, window_t, window_v, window_kind, seen, reason = (
        float(x) for x in vector[:8])
    gx, gy, ax, ay, pushed = (float(x) for x in vector[8:])
    return PhaseState(
        phase=Phase(int(phase)),
        role=None if role < 0 else int(role),
        count=int(count),
        window=None if np.isnan(window_t) else StallWindow(window_t, window_v,
                                                            int(window_kind)),
        last_seen=None if np.isnan(seen) else seen,
        stop_reason=STOP_REASONS[int(reason)],
        still=None if np.isnan(gx) else StillWindow((gx, gy), (ax, ay), pushed),
    )


class PushPhaseAdapter(LeafSystem):
    """Base of a pusher adapter: the ``features``, ``selection`` and ``servo`` input ports,
    the phase state and its periodic update, and the ``reselect`` and ``telemetry`` outputs.

    ``radius``: the pushers' (m); the approach plans around ``footprint`` (the object's, in its
    own frame) grown by ``radius + clearance`` (``self._obstacle``). The role (the pusher
    taking P_L) is assigned once both pushers are seen, and reviewed while they travel
    (``assign_role``).

    A subclass declares its commands output with :meth:`_declare_commands` (a value with an
    ``arrived`` tuple, one flag per pusher; other outputs computed from it depend on
    :meth:`_commands_ticket`) and provides ``_telemetry_middle(context, commands)`` (its own
    telemetry columns, between the shared ``phase, role_of_left_point, selection_count`` and
    ``seen, stop_reason``) and ``_push_speed(commands)`` (the fastest pusher's commanded
    speed, m/s: whether they push, for the cannot-move test)."""

    def __init__(
        self, phases: PushPhaseParams, *, radius: float, footprint: np.ndarray, clearance: float,
        workspace=(),
    ):
        super().__init__()
        self._phases = phases
        self._radius = radius
        self._obstacle = inflate_polygon(np.asarray(footprint, float), radius + clearance)
        self._workspace = np.asarray(workspace, dtype=float) if len(workspace) else None
        # The nearest behind its contact a pusher lines up where the workspace's edge leaves
        # no more room: 1 cm outside the approach's waypoints round the obstacle.
        self._shortest_standoff = clearance + WAYPOINT_MARGIN + 0.01
        # How far inside the workspace (itself ``workspace_margin_px`` inside the image) the
        # way round keeps its corner waypoints, which a pusher drives past: half its radius
        # (a standoff, where it stops, keeps all of it inside). The whole radius sent the
        # robots of a start beside the image's edge round the far end of the box (a corner
        # 5.8 cm inside); the corner that took a robot out of view was 7 mm inside.
        self._pass_margin = 0.5 * radius
        arm = float(np.max(np.hypot(*np.asarray(footprint, float).T)))
        self._still_test = None if phases.cannot_move_time <= 0.0 else StillTest(
            duration=phases.cannot_move_time, distance=phases.still_distance, arm=arm,
            period=phases.period)
        self._features = self.DeclareAbstractInputPort(
            name="features", model_value=AbstractValue.Make(ImageFeatures())
        )
        self._selection = self.DeclareAbstractInputPort(
            name="selection", model_value=AbstractValue.Make(SelectionStatus())
        )
        self._servo = self.DeclareAbstractInputPort(
            name="servo", model_value=AbstractValue.Make(ServoOutput())
        )
        self._state = self.DeclareDiscreteState(_pack(PhaseState.initial()))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=phases.period, offset_sec=0.0, update=self._update
        )
        self._commands = None

    def _declare_commands(self, name: str, model, calc, *, columns: tuple, extra_inputs=()):
        """The commands output (abstract, ``model`` its initial value, computed by ``calc``
        from the three inputs, ``extra_inputs`` and the state), then ``reselect`` and
        ``telemetry`` (``columns``: its names)."""
        inputs = (self._features, self._selection, self._servo, *extra_inputs)
        prerequisites = {port.ticket() for port in inputs} | {self.xd_ticket()}
        self._commands = self.DeclareAbstractOutputPort(
            name=name,
            alloc=lambda: AbstractValue.Make(model),
            calc=calc,
            prerequisites_of_calc=prerequisites,
        )
        self.DeclareVectorOutputPort(
            name="reselect",
            model_value=BasicVector(1),
            calc=lambda context, output: output.SetAtIndex(
                0, float(reselect_request(self.phase_state(context)))
            ),
            prerequisites_of_calc={self.xd_ticket()},
        )
        self.DeclareVectorOutputPort(
            name="telemetry",
            model_value=BasicVector(len(columns)),
            calc=self._calc_telemetry,
            prerequisites_of_calc=prerequisites | {self._commands.cache_entry().ticket()},
        )

    def _commands_ticket(self) -> set:
        return {self._commands.cache_entry().ticket()}

    # -- the state, read by the run loop and the outputs -------------------------------------
    def phase_state(self, context) -> PhaseState:
        """The push's state in ``context``."""
        return _unpack(context.get_discrete_state(self._state).get_value())

    def set_phase_state(self, context, state: PhaseState) -> None:
        """Put the push in ``context`` into ``state`` (to start it elsewhere than TRAVEL)."""
        context.get_mutable_discrete_state(self._state).SetFromVector(_pack(state))

    def phase(self, context) -> Phase:
        """The current phase."""
        return Phase(int(context.get_discrete_state(self._state).GetAtIndex(_PHASE_INDEX)))

    def stop_reason(self, context) -> str:
        """Why the pushers were halted (one of ``STOP_REASONS``; "" while they were not)."""
        return self.phase_state(context).stop_reason

    # -- the periodic update ----------------------------------------------------------------
    def _targets(self, selection):
        """Approach targets of (P_L, P_R) for these pushers."""
        return point_targets(selection, radius=self._radius, standoff=self._phases.standoff)

    def _approach(self, H_inv: np.ndarray, selection):
        """The approach targets of (P_L, P_R) and the workspace in the object frame (None
        without one): each standoff brought inside it, the whole pusher
        (:func:`~pushviz_drake.core.approach.standoff_within`), so that beside the image's
        edge the pushers line up closer to the object instead of leaving the view."""
        targets = self._targets(selection)
        if self._workspace is None:
            return targets, None
        region = apply_homography(H_inv, self._workspace)
        if signed_area(region) < 0.0:
            region = region[::-1].copy()
        return tuple(standoff_within(t, region, self._shortest_standoff, margin=self._radius)
                     for t in targets), region

    def _assign_role(self, features: ImageFeatures, selection, current: int | None) -> int | None:
        H_inv = invert_homography(features.object_homography)
        seen = [
            apply_homography(H_inv, pusher.position) if pusher.valid else None
            for pusher in features.pushers
        ]
        targets, region = self._approach(H_inv, selection)
        return assign_role(seen, targets, self._obstacle, region, self._pass_margin, current)

    def _update(self, context, discrete_state):
        """Lost-sight halt, phase advance, stall detection and re-selection, and the roles
        (``next_phase_state``), from this frame's inputs and commands."""
        state = self.phase_state(context)
        if state.phase in (Phase.DONE, Phase.STOPPED):
            return
        status = self._selection.Eval(context)
        features = self._features.Eval(context)
        servo = self._servo.Eval(context)
        commands = self._commands.Eval(context)
        frame = Frame(
            time=context.get_time(),
            object_seen=features.valid,
            all_seen=all_seen(features),
            selected=status.selection is not None,
            selection_count=status.count,
            arrived=all(commands.arrived),
            converged=servo.converged,
            # Along a planned leg the goal moves with the object: progress is the path left.
            lyapunov=servo.lyapunov if status.remaining is None else status.remaining,
            reselections=status.replans,
            infeasible=bool(status.infeasible),
            planned=status.remaining is not None,
            object_homography=features.object_homography,
            pushing=self._push_speed(commands) >= STILL_PUSH_SPEED,
        )
        p = self._phases
        new = next_phase_state(
            state,
            frame,
            stall_window=p.stall_window,
            stall_decrease=p.stall_decrease,
            max_reselections=p.max_reselections,
            lost_timeout=p.lost_timeout,
            assign_role=lambda role: self._assign_role(features, status.selection, role),
            still_test=self._still_test,
        )
        discrete_state.get_mutable_vector(self._state).SetFromVector(_pack(new))

    # -- telemetry --------------------------------------------------------------------------
    def _calc_telemetry(self, context, output):
        state = self.phase_state(context)
        commands = self._commands.Eval(context)
        output.SetFromVector(
            [
                float(state.phase),
                -1.0 if state.role is None else float(state.role),
                float(state.count),
                *self._telemetry_middle(context, commands),
                float(all_seen(self._features.Eval(context))),
                float(STOP_REASONS.index(state.stop_reason)),
            ]
        )
