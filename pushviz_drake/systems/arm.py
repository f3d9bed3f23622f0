"""Dual-arm pusher adapter: the approach, then (5) and (65)-(67) -> finger-tip velocities."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector

from pushviz_drake.core.angles import motion_frame_axes, rotate
from pushviz_drake.core.approach import CONTACT_TOLERANCE, Phase
from pushviz_drake.core.homography import apply_homography, invert_homography, unmap_direction
from pushviz_drake.core.push_phases import provisional_role, targets_by_pusher
from pushviz_drake.core.pusher_kinematics import finger_tip_velocities
from pushviz_drake.core.values import SharedValue
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.systems.push_phases import PushPhaseAdapter, PushPhaseParams


@dataclass(frozen=True)
class TipCommands(SharedValue):
    """Per-arm tip commands, indexed like the scene's arms (0 left, 1 right)."""

    #: Horizontal tip velocities as tool-frame components [along x_F, along y_F] (m/s).
    velocity: tuple = (np.zeros(2), np.zeros(2))
    #: Tip heights to hold (m above the table).
    height: tuple = (0.0, 0.0)
    arrived: tuple = (False, False)


#: Telemetry layout of the adapter (one row per camera frame). vx_i, vy_i: the final tip
#: velocity of arm i, (66)/(67), in its tool frame (m/s).
ARM_TELEMETRY = (
    "phase",
    "role_of_left_point",
    "selection_count",
    "vx_0",
    "vy_0",
    "vx_1",
    "vy_1",
    "out_of_reach_0",
    "out_of_reach_1",
    "seen",
    "stop_reason",
)
#: Arrival tolerances (m): above the standoff point (travel height, where the marker's
#: parallax is largest), at it (contact height), and tip height.
TRAVEL_TOLERANCE = 0.03
STANDOFF_TOLERANCE = 0.01
HEIGHT_TOLERANCE = 0.006
#: Proportional gain (1/s) of the approach towards a point, below the speed cap.
APPROACH_GAIN = 2.0
#: Margin (m) beyond a tip's radius around the object's footprint: the polygon the
#: approach's pairing of arms and points plans around.
ARM_CLEARANCE = 0.02


@dataclass(frozen=True)
class ArmAdapterParams:
    """Settings of the dual-arm adapter (see ``ArmPusherAdapter``)."""

    phases: PushPhaseParams
    #: Radius (m) of the finger tip's contact cylinder.
    tip_radius: float
    #: Gain (1/s) of (65) on a tip's lateral error from its contact position.
    k_e: float
    #: Cap (m/s) of the fastest tip while pushing, and of the approach.
    max_tip_speed: float
    approach_speed: float
    #: Tool heights (m above the table) while pushing and while travelling.
    contact_height: float
    travel_height: float
    #: Oblique end game (see ``ArmPusherAdapter._oblique``): within ``oblique_radius`` px of
    #: the goal (0: never), pushing up to ``oblique_cone`` rad off a face's normal, with the
    #: servo's gains k_rho and k_phi.
    oblique_radius: float
    oblique_cone: float
    #: Push obliquely over the whole leg when the selection's bearing |alpha_bar| lies
    #: beyond ``oblique_cone`` (``arms.oblique_wide_legs`` under the ``auto`` planner).
    oblique_wide: bool
    k_rho: float
    k_phi: float

    @classmethod
    def from_scenario(cls, scenario) -> ArmAdapterParams:
        """From a :class:`~pushviz_drake.scenario.Scenario`'s controller and arms settings,
        the object's height and friction (through the scenario's own helpers, imported here
        only: the adapter itself never sees the scenario)."""
        from pushviz_drake.scenario import pushing_mu  # noqa: PLC0415
        from pushviz_drake.scene.dual_arm import contact_height  # noqa: PLC0415

        k, a = scenario.controller, scenario.arms
        return cls(
            phases=PushPhaseParams.from_scenario(scenario),
            tip_radius=float(a.tip_radius),
            k_e=float(a.k_e),
            max_tip_speed=float(a.max_tip_speed),
            approach_speed=float(a.approach_speed),
            contact_height=float(contact_height(a, scenario.object.height)),
            travel_height=float(a.travel_height),
            oblique_radius=float(k.terminal_radius_px if a.oblique_end_game else 0.0),
            oblique_cone=float(math.atan(pushing_mu(scenario))),
            oblique_wide=bool(a.oblique_end_game and a.oblique_wide_legs
                              and k.planner == "auto"),
            k_rho=float(k.k_rho),
            k_phi=float(k.k_phi),
        )


def tool_axes(heading) -> tuple[np.ndarray, np.ndarray]:
    """(x_F, y_F) of a tool frame from its heading x_F (y_F = x_F turned by +90 deg)."""
    x_F = np.asarray(heading, dtype=float)
    x_F = x_F / np.linalg.norm(x_F)
    return x_F, np.array([-x_F[1], x_F[0]])


def to_tool_frame(velocity, x_F, y_F) -> np.ndarray:
    """Components [along x_F, along y_F] of a planar velocity."""
    velocity = np.asarray(velocity, dtype=float)
    return np.array([velocity @ x_F, velocity @ y_F])


def approach_velocity(position, goal, *, max_speed: float, gain: float = APPROACH_GAIN):
    """Planar velocity towards ``goal``: ``gain`` times the error, capped at ``max_speed``."""
    error = np.asarray(goal, dtype=float) - np.asarray(position, dtype=float)
    distance = float(np.linalg.norm(error))
    if distance < 1e-9:
        return np.zeros(2)
    return error / distance * min(max_speed, gain * distance)


class ArmPusherAdapter(PushPhaseAdapter):
    """Two finger tips on arms: approach, then push with (5) and (65)-(67).

    .. pydrake_system::

        name: ArmPusherAdapter
        input_ports:
        - features
        - selection
        - servo
        - arm_status_0
        - arm_status_1
        output_ports:
        - tip_commands
        - tip_command_0
        - tip_command_1
        - reselect
        - telemetry

    - ``features``: ``ImageFeatures`` (the tools' markers play the pushers); ``selection``:
      ``SelectionStatus``; ``servo``: ``ServoOutput`` of the VisualServoController.
    - ``arm_status_i`` (4,): ``ARM_STATUS`` of arm i's differential IK (its measured tip height
      from its own joint state, and whether its last motion was out of reach).
    - ``tip_commands``: ``TipCommands``; ``tip_command_i`` (3,): [v_Fx, v_Fy, z_target] of arm
      i for its differential IK (m/s in the tool frame, m above the table).
    - ``reselect`` (1,), ``telemetry``: as the Khepera adapter's (``ARM_TELEMETRY``).

    Everything planar happens in the object frame O (metres), reached from the image through
    the object's measured homography: the tools' marker plates are held in the plane of the
    object's top face while pushing. Each tool's frame (x_F, y_F) is its marker's heading seen
    in the image, unmapped into O, so the tool-frame components of (66)-(67) need no camera
    model; the arm's IK applies them along its own tool axes.

    Phases: TRAVEL (tips at ``travel_height``, above the object, to above the standoff points
    ``standoff`` behind the contact positions), ALIGN (descend to ``contact_height`` over the
    standoff points), CONTACT (advance along the motion direction until touching), PUSH (the
    visual servo's (v, omega) through (5), (65)-(67), all tips scaled together to at most
    ``max_tip_speed``), DONE. Stalls while pushing (the Lyapunov value (54) not falling by
    ``stall_decrease`` over ``stall_window`` s) send the tips up (RETREAT) and ask for a new
    selection, at most ``max_reselections`` times, then STOPPED; losing sight of the object or a
    tool for ``lost_timeout`` s also STOPs (:mod:`pushviz_drake.core.push_phases`). Which arm
    takes which pushing point: the pairing with the shorter longer path, once both tools are
    seen (:func:`~pushviz_drake.core.push_phases.assign_role`).
    """

    def __init__(self, *, params: ArmAdapterParams, footprint: np.ndarray):
        super().__init__(
            params.phases, radius=params.tip_radius, footprint=footprint, clearance=ARM_CLEARANCE
        )
        self._params = params
        self._status = tuple(
            self.DeclareVectorInputPort(name=f"arm_status_{i}", size=4) for i in (0, 1)
        )
        self._declare_commands(
            "tip_commands",
            TipCommands(),
            self._calc_commands,
            columns=ARM_TELEMETRY,
            extra_inputs=self._status,
        )
        for i in (0, 1):
            self.DeclareVectorOutputPort(
                name=f"tip_command_{i}",
                model_value=BasicVector(3),
                calc=lambda context, output, i=i: self._calc_tip_command(context, output, i),
                prerequisites_of_calc=self._commands_ticket(),
            )

    # -- measurements ---------------------------------------------------------------------
    def _tools(self, features: ImageFeatures):
        """Per arm: (valid, position in O, (x_F, y_F) in O)."""
        H = features.object_homography
        H_inv = invert_homography(H)
        tools = []
        for tool in features.pushers:
            if not tool.valid:
                tools.append((False, np.zeros(2), (np.array([1.0, 0.0]), np.array([0.0, 1.0]))))
                continue
            position = apply_homography(H_inv, tool.position)
            heading = unmap_direction(H, position, tool.heading)
            tools.append((True, position, tool_axes(heading)))
        return tools

    def _heights(self, context) -> tuple[float, float]:
        return tuple(float(port.Eval(context)[0]) for port in self._status)

    # -- the one place that decides what the tips do --------------------------------------
    def _compute(self, context, phase: Phase, role: int | None) -> TipCommands:
        p = self._params
        features = self._features.Eval(context)
        selection = self._selection.Eval(context).selection
        heights = self._heights(context)
        hold = (max(heights[0], p.contact_height), max(heights[1], p.contact_height))
        if phase in (Phase.DONE, Phase.STOPPED):
            return TipCommands(height=hold)
        if selection is None or not features.valid:
            return TipCommands(height=hold)
        tools = self._tools(features)
        if phase == Phase.RETREAT:
            up = (p.travel_height, p.travel_height)
            arrived = tuple(abs(h - p.travel_height) < HEIGHT_TOLERANCE for h in heights)
            return TipCommands(height=up, arrived=arrived)
        by_point = self._targets(selection)
        if role is None:
            positions = np.array([tool[1] for tool in tools])
            role = provisional_role(positions, by_point, self._obstacle)
        targets = targets_by_pusher(by_point, role)
        if phase == Phase.PUSH:
            return self._push(context, selection, tools, targets, role)
        velocity, height, arrived = [np.zeros(2)] * 2, [0.0, 0.0], [False, False]
        for arm in (0, 1):
            valid, position, (x_F, y_F) = tools[arm]
            target = targets[arm]
            if phase == Phase.TRAVEL:
                height[arm] = p.travel_height
                goal, tolerance = target.standoff, TRAVEL_TOLERANCE
            elif phase == Phase.ALIGN:
                height[arm] = p.contact_height
                goal, tolerance = target.standoff, STANDOFF_TOLERANCE
            else:  # CONTACT: along the motion direction, on the line through the contact
                height[arm] = p.contact_height
                goal, tolerance = target.contact, None
            if not valid:
                continue
            at_height = abs(heights[arm] - height[arm]) < HEIGHT_TOLERANCE
            if tolerance is None:
                gap = float((target.contact - position) @ target.normal)
                done = gap < CONTACT_TOLERANCE
                v = np.zeros(2) if done else approach_velocity(
                    position, goal + 0.02 * selection.y_O, max_speed=0.5 * p.approach_speed
                )
            else:
                done = float(np.linalg.norm(goal - position)) < tolerance
                v = approach_velocity(position, goal, max_speed=p.approach_speed)
                if phase == Phase.ALIGN and not at_height:
                    v = 0.3 * v  # mostly descend first
            arrived[arm] = bool(done and at_height)
            velocity[arm] = to_tool_frame(v, x_F, y_F) if not arrived[arm] else np.zeros(2)
        return TipCommands(tuple(velocity), tuple(height), tuple(arrived))

    def _push(self, context, selection, tools, targets, role: int) -> TipCommands:
        p = self._params
        height = (p.contact_height, p.contact_height)
        servo = self._servo.Eval(context)
        if not servo.active or servo.converged:
            return TipCommands(height=height)
        c = servo.command
        x_axis, y_axis = motion_frame_axes(selection.y_O)
        arms = (role, 1 - role)  # arms[0] pushes P_L, arms[1] P_R
        lever = [
            np.array([(q - selection.reference) @ x_axis, (q - selection.reference) @ y_axis])
            for q in (selection.push.P_L, selection.push.P_R)
        ]
        state = servo.geometry.state if servo.geometry is not None else None
        if state is not None and (state.rho_bar < p.oblique_radius or self._wide(selection)):
            v, omega, lateral = self._oblique(state, lever)
        else:
            v, omega, lateral = c.v * p.phases.speed_scale, c.omega, 0.0
        # (5) in metres: the servo's v (px/s) times speed_scale (m/s per px/s), omega (rad/s);
        # plus, in the oblique end game, a sideways translation of the object.
        v_FL, v_FR = finger_tip_velocities(
            v,
            omega,
            y_O=selection.y_O,
            r_L=lever[0],
            r_R=lever[1],
            tips=[tools[a][1] for a in arms],
            contacts=[targets[a].contact for a in arms],
            tip_axes=[tools[a][2] for a in arms],
            k_e=p.k_e,
        )
        if lateral:
            for k, a in enumerate(arms):
                shift = to_tool_frame(lateral * x_axis, *tools[a][2])
                (v_FL, v_FR)[k][:] += shift
        fastest = max(np.linalg.norm(v_FL), np.linalg.norm(v_FR))
        scale = min(1.0, p.max_tip_speed / fastest) if fastest > 0 else 1.0
        velocity = [np.zeros(2), np.zeros(2)]
        for arm, v in zip(arms, (v_FL, v_FR), strict=True):
            if tools[arm][0]:
                velocity[arm] = scale * v
        return TipCommands(tuple(velocity), height, (False, False))

    def _wide(self, selection) -> bool:
        """Whether the leg of ``selection`` is pushed obliquely from its start: its bearing
        at selection, |alpha_bar|, lies beyond the oblique cone."""
        p = self._params
        return p.oblique_wide and abs(float(selection.state.alpha_bar)) > p.oblique_cone

    def _oblique(self, state, lever) -> tuple[float, float, float]:
        """End game near the goal (rho_bar < ``oblique_radius``), and a wide leg's whole
        length (:meth:`_wide`): finger tips can push a face obliquely, within
        ``oblique_cone`` of its normal (the friction cone less a margin), so the object is
        translated straight towards the goal when the goal's bearing alpha_bar lies inside
        that cone (clamped to it otherwise), at k_rho rho_bar times the bearing's
        cosine from the pushed direction, while omega = -k_phi phi_bar turns it, limited so
        that neither tip falls behind its face. Returns (forward m/s, omega rad/s, sideways
        m/s along the motion frame's x)."""
        p = self._params
        bearing = float(np.clip(-state.alpha_bar, -p.oblique_cone, p.oblique_cone))
        speed = p.k_rho * state.rho_bar * p.phases.speed_scale
        speed *= max(0.0, float(np.cos(-state.alpha_bar - bearing)))
        direction = rotate(np.array([0.0, 1.0]), bearing)  # motion-frame (x, y) components
        forward, lateral = speed * direction[1], speed * direction[0]
        omega = -p.k_phi * state.phi_bar
        arm = max(abs(lever[0][0]), abs(lever[1][0]), 1e-6)
        omega = float(np.clip(omega, -forward / arm, forward / arm))
        return forward, omega, lateral

    # -- events and outputs ----------------------------------------------------------------
    def _calc_commands(self, context, output):
        state = self.phase_state(context)
        output.set_value(self._compute(context, state.phase, state.role))

    def _calc_tip_command(self, context, output, i: int):
        commands = self._commands.Eval(context)
        v = commands.velocity[i]
        output.SetFromVector([v[0], v[1], commands.height[i]])

    def _telemetry_middle(self, context, commands: TipCommands) -> tuple:
        return (
            *commands.velocity[0],
            *commands.velocity[1],
            self._status[0].Eval(context)[2],
            self._status[1].Eval(context)[2],
        )

    @staticmethod
    def _push_speed(commands: TipCommands) -> float:
        return float(max(np.hypot(*v) for v in commands.velocity))
