"""Khepera-like pusher adapter: the approach, then (62)-(64) -> wheel speeds."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector

from pushviz_drake.core.approach import (
    Phase,
    approach_command,
    must_yield,
    retreat_command,
)
from pushviz_drake.core.homography import apply_homography, invert_homography, unmap_direction
from pushviz_drake.core.polygon import image_workspace
from pushviz_drake.core.push_phases import provisional_role, targets_by_pusher
from pushviz_drake.core.pusher_kinematics import heading_error, unicycle_commands
from pushviz_drake.core.turning import pivot_velocity, turn_pusher_command
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.systems.memo import declare_memo, memoized
from pushviz_drake.systems.push_phases import PushPhaseAdapter, PushPhaseParams


@dataclass(frozen=True)
class PusherCommands:
    """Per-robot unicycle commands (m/s, rad/s), indexed like the scene's pushers."""

    v: tuple[float, float] = (0.0, 0.0)
    omega: tuple[float, float] = (0.0, 0.0)
    arrived: tuple[bool, bool] = (False, False)
    #: Sent out from beside the object in TRAVEL (see ``approach_command``).
    stepping_out: tuple[bool, bool] = (False, False)


#: Telemetry layout of the adapter (one row per camera frame).
KHEPERA_TELEMETRY = (
    "phase",
    "role_of_left_point",
    "selection_count",
    "v_0",
    "omega_0",
    "v_1",
    "omega_1",
    "seen",
    "stop_reason",
)
#: Turn rate (rad/s) of a robot whose marker is not found during the approach.
SEARCH_TURN_RATE = 0.3
#: Gap (m) between a pushing robot and its contact position below which the gap-closing term
#: (``k_contact``) does nothing.
CONTACT_DEADBAND = 0.005
#: Margin (m) beyond a robot's radius around the object's footprint: the polygon the approach
#: plans around.
KHEPERA_CLEARANCE = 0.03


@dataclass(frozen=True)
class KheperaAdapterParams:
    """Settings of the Khepera adapter (see ``KheperaPusherAdapter``)."""

    phases: PushPhaseParams
    #: Robot radius, wheel radius, wheel spacing (m).
    radius: float
    wheel_radius: float
    axle_length: float
    #: Heading gain of (64) (1/s) and gap-closing gain while pushing (1/s).
    k_omega: float
    k_contact: float
    #: Speed caps (m/s) while pushing and during the approach.
    max_speed: float
    approach_speed: float
    #: How far (m) beyond its contact position along y a pushing robot steers at.
    aim_ahead: float
    #: The workspace (CCW, image frame: x = u, y = -v) the approach keeps the robots in: the
    #: standoffs the whole robot and so its marker, the way round where it can
    #: (:func:`~pushviz_drake.core.approach.standoff_within`); empty: anywhere.
    workspace: tuple = ()

    @classmethod
    def from_scenario(cls, scenario) -> KheperaAdapterParams:
        """From a :class:`~pushviz_drake.scenario.Scenario`'s controller and pusher settings."""
        k, p = scenario.controller, scenario.pushers
        return cls(
            phases=PushPhaseParams.from_scenario(scenario),
            radius=float(p.radius),
            wheel_radius=float(p.wheel_radius),
            axle_length=float(p.axle_length),
            k_omega=float(k.k_omega),
            k_contact=float(k.k_contact),
            max_speed=float(k.max_speed),
            approach_speed=float(k.approach_speed),
            aim_ahead=float(k.aim_ahead),
            workspace=tuple(map(tuple, image_workspace(
                (scenario.camera.width, scenario.camera.height), k.workspace_margin_px,
                k.workspace_px))),
        )


def wheel_speeds(v: float, omega: float, *, wheel_radius: float, axle_length: float):
    """[left, right] wheel angular speeds (rad/s) of a differential drive doing (v, omega)."""
    half = 0.5 * axle_length * omega
    return np.array([(v - half) / wheel_radius, (v + half) / wheel_radius])


class KheperaPusherAdapter(PushPhaseAdapter):
    """Two differential-drive pushers: approach, then push with (62)-(64).

    .. pydrake_system::

        name: KheperaPusherAdapter
        input_ports:
        - features
        - selection
        - servo
        output_ports:
        - pusher_commands
        - wheel_speeds_0
        - wheel_speeds_1
        - reselect
        - telemetry

    - ``features``: ``ImageFeatures``; ``selection``: ``SelectionStatus``; ``servo``:
      ``ServoOutput`` of the VisualServoController.
    - ``pusher_commands``: ``PusherCommands`` (v in m/s, omega in rad/s) for pushers 0 and 1.
    - ``wheel_speeds_i`` (2,): [left, right] wheel speeds (rad/s) of pusher i.
    - ``reselect`` (1,): while retreating from a stall, the number of the selection given up
      on (for the selector's ``reselect`` input); -1 otherwise.
    - ``telemetry``: vector, see ``KHEPERA_TELEMETRY``.

    Phases (``PhaseState``, advanced once per frame when both pushers have arrived):
    TRAVEL -> ALIGN -> CONTACT -> PUSH -> DONE (servo converged). While pushing, a stall (the
    Lyapunov value (54) not falling by ``stall_decrease`` over ``stall_window`` seconds, see
    :mod:`pushviz_drake.core.push_phases`) sends the pushers to RETREAT and asks for a new
    selection; once they are clear of the object and the new selection is there, the approach starts
    again (TRAVEL). After ``max_reselections`` re-selections a further stall ends in STOPPED
    (robots halted), and so does losing sight of the object or of a robot for more than
    ``lost_timeout`` seconds (meanwhile a robot whose marker is not found turns slowly on the
    spot during the approach, at ``SEARCH_TURN_RATE``, and is not driven).
    The approach is planned in the object frame, reached through the measured object
    homography (pusher markers and the object's top face share one plane). Which pusher takes
    which pushing point is decided at the start, once both robots are seen: the pairing whose
    longer path around the object is shorter (``assign_role``; until then each frame's
    commands use that pairing from the positions as read); on the way they trade points when
    the other pairing's longer path becomes ``REPAIR_GAIN`` shorter (one robot parked on the
    other's way in would otherwise hold it up for good). A robot that TRAVEL sends out from
    beside the object keeps stepping out until it has left the planner's waypoint polygon (a
    second discrete state, one flag per robot, ``stepping_out``; see ``approach_command``).

    While pushing, robot i at image position p_i with heading h_i pushes point P_i:
    v_i = (v + r_ix omega) (62)-(63), with r_ix the lateral lever arm from the object's
    geometry in metres over ``speed_scale`` (see VisualServoController: the object then turns
    at omega), plus ``k_contact`` times its gap to the contact position beyond
    ``CONTACT_DEADBAND`` (an addition to the paper that closes gaps opened by slip or by a
    robot knocked off the object), times ``speed_scale`` (m/s per px/s), clipped
    to [0, ``max_speed``]; omega_i = -k_omega alpha_i (64), with alpha_i measured in the object
    frame (through the measured homography) towards the point ``aim_ahead`` metres beyond the
    robot's contact position along y. Steering at P_i itself, as (64) is printed, turns a
    robot that has drifted sideways by e to atan(e / radius) off the motion direction; as the
    contact sticks, the object then moves that much off y, which the unicycle model (7) does
    not know and which holds alpha_bar and phi_bar at a few degrees while rho_bar goes to zero.
    Aiming far ahead keeps each robot pushing along y within atan(e / aim_ahead).

    A turn selection (``Selection.turn``: the points on opposite faces) is pushed by the turn
    law instead: each robot drives its contact point round G at the servo's omega
    (:func:`~pushviz_drake.core.turning.turn_pusher_command`).
    """

    def __init__(self, *, params: KheperaAdapterParams, footprint: np.ndarray):
        super().__init__(
            params.phases, radius=params.radius, footprint=footprint, clearance=KHEPERA_CLEARANCE,
            workspace=params.workspace,
        )
        self._params = params
        # Per pusher, 1 while TRAVEL is stepping it out from beside the object (the
        # planner's hysteresis, see approach_command).
        self._stepping = self.DeclareDiscreteState(2)
        self._memo = declare_memo(self, "last pusher commands")
        self._declare_commands(
            "pusher_commands", PusherCommands(), self._calc_commands, columns=KHEPERA_TELEMETRY
        )
        for i in (0, 1):
            self.DeclareVectorOutputPort(
                name=f"wheel_speeds_{i}",
                model_value=BasicVector(2),
                calc=lambda context, output, i=i: self._calc_wheels(context, output, i),
                prerequisites_of_calc=self._commands_ticket(),
            )

    def stepping_out(self, context) -> tuple[bool, bool]:
        """Per robot: TRAVEL is stepping it out from beside the object (latched)."""
        return tuple(bool(x) for x in context.get_discrete_state(self._stepping).get_value())

    # -- the one place that decides what the pushers do -------------------------------------
    def _compute(self, context, phase: Phase, role: int | None) -> PusherCommands:
        features = self._features.Eval(context)
        selection = self._selection.Eval(context).selection
        if selection is None or not features.valid or phase in (Phase.DONE, Phase.STOPPED):
            return PusherCommands()
        if phase == Phase.RETREAT:
            return self._retreat(features)
        p = self._params
        H = features.object_homography
        H_inv = invert_homography(H)
        targets, region = self._approach(H_inv, selection)
        if role is None:
            role = provisional_role(np.array(self._positions(features)), targets, self._obstacle,
                                    region, self._pass_margin)
        if phase == Phase.PUSH:
            if selection.turn:
                return self._turn(features, context, selection, role)
            return self._push(features, context, selection, role)
        v, omega, arrived = [0.0, 0.0], [0.0, 0.0], [False, False]
        stepping = [False, False]
        latched = self.stepping_out(context)
        positions, headings, remaining = np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2)
        for robot, target in enumerate(targets_by_pusher(targets, role)):
            pusher = features.pushers[robot]
            if not pusher.valid:
                # Its marker is not found (seen edge-on from a low camera, say): turn slowly
                # on the spot, which changes how the marker looks without driving blind.
                omega[robot] = SEARCH_TURN_RATE
                continue
            position = apply_homography(H_inv, pusher.position)
            heading = unmap_direction(H, position, pusher.heading)
            positions[robot], headings[robot] = position, heading
            remaining[robot] = float(np.linalg.norm(target.standoff - position))
            v[robot], omega[robot], arrived[robot], stepping[robot] = approach_command(
                phase,
                position=position,
                heading=heading,
                targets=target,
                obstacle=self._obstacle,
                max_speed=p.approach_speed,
                stepping_out=latched[robot],
                region=region,
                margin=self._pass_margin,
            )
        if phase == Phase.TRAVEL and all(pusher.valid for pusher in features.pushers):
            for robot, stop in enumerate(
                must_yield(positions, headings, remaining, radius=p.radius)
            ):
                if stop:
                    v[robot] = 0.0
        return PusherCommands(tuple(v), tuple(omega), tuple(arrived), tuple(stepping))

    def _retreat(self, features: ImageFeatures) -> PusherCommands:
        H_inv = invert_homography(features.object_homography)
        v, omega, arrived = [0.0, 0.0], [0.0, 0.0], [True, True]
        for robot, pusher in enumerate(features.pushers):
            if pusher.valid:
                position = apply_homography(H_inv, pusher.position)
                heading = unmap_direction(features.object_homography, position, pusher.heading)
                v[robot], omega[robot], arrived[robot] = retreat_command(
                    position, heading, self._obstacle, max_speed=self._params.approach_speed
                )
        return PusherCommands(tuple(v), tuple(omega), tuple(arrived))

    @staticmethod
    def _positions(features: ImageFeatures) -> list[np.ndarray]:
        """Each robot's marker position in the object frame, as read (seen or not)."""
        H_inv = invert_homography(features.object_homography)
        return [apply_homography(H_inv, p.position) for p in features.pushers]

    def _push(self, features: ImageFeatures, context, selection, role: int) -> PusherCommands:
        servo = self._servo.Eval(context)
        if not servo.active or servo.converged:
            return PusherCommands()
        p = self._params
        speed_scale = p.phases.speed_scale
        c = servo.command
        arms = selection.lever_arms
        alphas, gaps = [0.0, 0.0], [0.0, 0.0]
        for which, _, position, heading, contact, normal in self._contacts(
                features, selection, role):
            aim = contact + p.aim_ahead * selection.y_O
            alphas[which] = heading_error(position, heading, aim)
            # Only a real gap (more than the contact's compliance and the marker's noise) is
            # closed: a robot pressed into the face is not slowed.
            gap = float((contact - position) @ normal) - CONTACT_DEADBAND
            gaps[which] = max(gap, 0.0) / speed_scale
        v_L, w_L, v_R, w_R = unicycle_commands(
            c.v,
            c.omega,
            r_left_x=arms.left_x / speed_scale,
            r_right_x=arms.right_x / speed_scale,
            alpha_left=alphas[0],
            alpha_right=alphas[1],
            k_omega=p.k_omega,
        )
        speeds = [
            float(np.clip((vi + p.k_contact * gap) * speed_scale, 0.0, p.max_speed))
            for vi, gap in ((v_L, gaps[0]), (v_R, gaps[1]))
        ]
        v, omega = [0.0, 0.0], [0.0, 0.0]
        v[role], omega[role] = speeds[0], w_L
        v[1 - role], omega[1 - role] = speeds[1], w_R
        return PusherCommands(tuple(v), tuple(omega), (False, False))

    def _turn(self, features: ImageFeatures, context, selection, role: int) -> PusherCommands:
        """A turn in place: each robot drives its contact point round G
        (:func:`~pushviz_drake.core.turning.turn_pusher_command`)."""
        servo = self._servo.Eval(context)
        if not servo.active or servo.converged:
            return PusherCommands()
        p = self._params
        goal = self._selection.Eval(context).goal
        drift = (np.zeros(2) if goal is None
                 else pivot_velocity(features.object_homography, goal))
        v, omega = [0.0, 0.0], [0.0, 0.0]
        for _, robot, position, heading, contact, normal in self._contacts(
                features, selection, role):
            v[robot], omega[robot] = turn_pusher_command(
                position, heading, contact, normal, servo.command.omega, k_omega=p.k_omega,
                max_speed=p.max_speed, drift=drift)
        return PusherCommands(tuple(v), tuple(omega), (False, False))

    def _contacts(self, features: ImageFeatures, selection, role: int):
        """Per seen robot pushing P_L (``which`` 0, the robot ``role``) or P_R (1): (which,
        robot, its position and heading, its centre's contact position, the face's inward
        normal), in the object frame, reached through the measured homography."""
        H = features.object_homography
        H_inv = invert_homography(H)
        sides = ((selection.push.P_L, selection.normal_L), (selection.push.P_R, selection.normal_R))
        for which, robot in enumerate((role, 1 - role)):
            pusher = features.pushers[robot]
            if not pusher.valid:
                continue
            position = apply_homography(H_inv, pusher.position)
            heading = unmap_direction(H, position, pusher.heading)
            point, normal = sides[which]
            yield which, robot, position, heading, point - self._params.radius * normal, normal

    # -- events and outputs ------------------------------------------------------------------

    def _update(self, context, discrete_state):
        super()._update(context, discrete_state)
        stepping = self._commands.Eval(context).stepping_out
        discrete_state.get_mutable_vector(self._stepping).SetFromVector(
            np.array(stepping, dtype=float)
        )

    def _calc_commands(self, context, output):
        state = self.phase_state(context)
        inputs = (
            self._features.Eval(context),
            self._selection.Eval(context),
            self._servo.Eval(context),
        )
        numbers = (state.phase, state.role, self.stepping_out(context))
        output.set_value(
            memoized(
                self._memo,
                context,
                inputs,
                numbers,
                lambda: self._compute(context, state.phase, state.role),
            )
        )

    def _calc_wheels(self, context, output, i: int):
        commands = self._commands.Eval(context)
        output.SetFromVector(
            wheel_speeds(
                commands.v[i],
                commands.omega[i],
                wheel_radius=self._params.wheel_radius,
                axle_length=self._params.axle_length,
            )
        )

    def _telemetry_middle(self, context, commands: PusherCommands) -> tuple:
        return (commands.v[0], commands.omega[0], commands.v[1], commands.omega[1])

    @staticmethod
    def _push_speed(commands: PusherCommands) -> float:
        return float(max(commands.v))
