"""Dual-arm pusher adapter: the approach, then (5) and (65)-(67) -> finger-tip velocities."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from pushviz_drake.core.angles import motion_frame_axes, rotate
from pushviz_drake.core.approach import CONTACT_TOLERANCE, Phase, approach_targets, assign_pushers
from pushviz_drake.core.homography import apply_homography, invert_homography, unmap_direction
from pushviz_drake.core.polygon import inflate_polygon
from pushviz_drake.core.pusher_kinematics import finger_tip_velocities
from pushviz_drake.core.values import SharedValue
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.systems.controller import SelectionStatus, ServoOutput
from pushviz_drake.systems.push_phases import (
    COUNT,
    REASON,
    PushPhases,
    all_seen,
    initial_mode,
)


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


class ArmPusherAdapter(PushPhases, LeafSystem):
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
    tool for ``lost_timeout`` s also STOPs. Which arm takes which pushing point: the pairing
    with the shorter longer path (:func:`~pushviz_drake.core.approach.assign_pushers`).
    """

    def __init__(
        self,
        *,
        period: float,
        tip_radius: float,
        k_e: float,
        speed_scale: float,
        max_tip_speed: float,
        approach_speed: float,
        standoff: float,
        contact_height: float,
        travel_height: float,
        footprint: np.ndarray,
        stall_window: float = 4.0,
        stall_decrease: float = 0.05,
        max_reselections: int = 3,
        lost_timeout: float = 5.0,
        oblique_radius: float = 0.0,
        oblique_cone: float = 0.0,
        k_rho: float = 0.0,
        k_phi: float = 0.0,
    ):
        super().__init__()
        self._oblique_radius = float(oblique_radius)
        self._oblique_cone = float(oblique_cone)
        self._k_rho = float(k_rho)
        self._k_phi = float(k_phi)
        self._radius = float(tip_radius)
        self._k_e = float(k_e)
        self._speed_scale = float(speed_scale)
        self._max_tip_speed = float(max_tip_speed)
        self._approach_speed = float(approach_speed)
        self._standoff = float(standoff)
        self._contact_height = float(contact_height)
        self._travel_height = float(travel_height)
        self._stall_window = float(stall_window)
        self._stall_decrease = float(stall_decrease)
        self._max_reselections = int(max_reselections)
        self._lost_timeout = float(lost_timeout)
        self._obstacle = inflate_polygon(np.asarray(footprint, float), self._radius + 0.02)
        self._features = self.DeclareAbstractInputPort(
            name="features", model_value=AbstractValue.Make(ImageFeatures())
        )
        self._selection = self.DeclareAbstractInputPort(
            name="selection", model_value=AbstractValue.Make(SelectionStatus())
        )
        self._servo = self.DeclareAbstractInputPort(
            name="servo", model_value=AbstractValue.Make(ServoOutput())
        )
        self._status = tuple(
            self.DeclareVectorInputPort(name=f"arm_status_{i}", size=4) for i in (0, 1)
        )
        self._mode = self.DeclareDiscreteState(initial_mode())
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=period, offset_sec=0.0, update=self._update
        )
        prerequisites = {
            self._features.ticket(),
            self._selection.ticket(),
            self._servo.ticket(),
            self._status[0].ticket(),
            self._status[1].ticket(),
            self.xd_ticket(),
        }
        self._commands = self.DeclareAbstractOutputPort(
            name="tip_commands",
            alloc=lambda: AbstractValue.Make(TipCommands()),
            calc=self._calc_commands,
            prerequisites_of_calc=prerequisites,
        )
        ticket = {self._commands.cache_entry().ticket()}
        for i in (0, 1):
            self.DeclareVectorOutputPort(
                name=f"tip_command_{i}",
                model_value=BasicVector(3),
                calc=lambda context, output, i=i: self._calc_tip_command(context, output, i),
                prerequisites_of_calc=ticket,
            )
        self.DeclareVectorOutputPort(
            name="reselect",
            model_value=BasicVector(1),
            calc=self._calc_reselect,
            prerequisites_of_calc={self.xd_ticket()},
        )
        self.DeclareVectorOutputPort(
            name="telemetry",
            model_value=BasicVector(len(ARM_TELEMETRY)),
            calc=self._calc_telemetry,
            prerequisites_of_calc=ticket | prerequisites,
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
    def _compute(self, context, phase: Phase, role: int) -> TipCommands:
        features = self._features.Eval(context)
        selection = self._selection.Eval(context).selection
        heights = self._heights(context)
        hold = (max(heights[0], self._contact_height), max(heights[1], self._contact_height))
        if phase in (Phase.DONE, Phase.STOPPED):
            return TipCommands(height=hold)
        if selection is None or not features.valid:
            return TipCommands(height=hold)
        tools = self._tools(features)
        if phase == Phase.RETREAT:
            up = (self._travel_height, self._travel_height)
            arrived = tuple(abs(h - self._travel_height) < HEIGHT_TOLERANCE for h in heights)
            return TipCommands(height=up, arrived=arrived)
        if role < 0:
            role = self._assign(tools, selection)
        sides = (
            (selection.push.P_L, selection.normal_L),
            (selection.push.P_R, selection.normal_R),
        )
        targets = [None, None]
        for which, arm in enumerate((role, 1 - role)):
            point, normal = sides[which]
            targets[arm] = approach_targets(
                point, normal, selection.y_O, radius=self._radius, standoff=self._standoff
            )
        if phase == Phase.PUSH:
            return self._push(context, selection, tools, targets, role)
        velocity, height, arrived = [np.zeros(2)] * 2, [0.0, 0.0], [False, False]
        for arm in (0, 1):
            valid, position, (x_F, y_F) = tools[arm]
            target = targets[arm]
            if phase == Phase.TRAVEL:
                height[arm] = self._travel_height
                goal, tolerance = target.standoff, TRAVEL_TOLERANCE
            elif phase == Phase.ALIGN:
                height[arm] = self._contact_height
                goal, tolerance = target.standoff, STANDOFF_TOLERANCE
            else:  # CONTACT: along the motion direction, on the line through the contact
                height[arm] = self._contact_height
                goal, tolerance = target.contact, None
            if not valid:
                continue
            at_height = abs(heights[arm] - height[arm]) < HEIGHT_TOLERANCE
            if tolerance is None:
                gap = float((target.contact - position) @ target.normal)
                done = gap < CONTACT_TOLERANCE
                v = np.zeros(2) if done else approach_velocity(
                    position, goal + 0.02 * selection.y_O, max_speed=0.5 * self._approach_speed
                )
            else:
                done = float(np.linalg.norm(goal - position)) < tolerance
                v = approach_velocity(position, goal, max_speed=self._approach_speed)
                if phase == Phase.ALIGN and not at_height:
                    v = 0.3 * v  # mostly descend first
            arrived[arm] = bool(done and at_height)
            velocity[arm] = to_tool_frame(v, x_F, y_F) if not arrived[arm] else np.zeros(2)
        return TipCommands(tuple(velocity), tuple(height), tuple(arrived))

    def _assign(self, tools, selection) -> int:
        """Index of the arm that takes P_L: the pairing with the shorter longer path."""
        positions = np.array([tool[1] for tool in tools])
        standoffs = tuple(
            approach_targets(
                point, normal, selection.y_O, radius=self._radius, standoff=self._standoff
            ).standoff
            for point, normal in (
                (selection.push.P_L, selection.normal_L),
                (selection.push.P_R, selection.normal_R),
            )
        )
        return assign_pushers(positions, standoffs, self._obstacle)[0]

    def _push(self, context, selection, tools, targets, role: int) -> TipCommands:
        height = (self._contact_height, self._contact_height)
        servo = self._servo.Eval(context)
        if not servo.active or servo.converged:
            return TipCommands(height=height)
        c = servo.command
        x_axis, y_axis = motion_frame_axes(selection.y_O)
        arms = (role, 1 - role)  # arms[0] pushes P_L, arms[1] P_R
        lever = [
            np.array([(p - selection.reference) @ x_axis, (p - selection.reference) @ y_axis])
            for p in (selection.push.P_L, selection.push.P_R)
        ]
        state = servo.geometry.state if servo.geometry is not None else None
        if state is not None and state.rho_bar < self._oblique_radius:
            v, omega, lateral = self._oblique(state, lever)
        else:
            v, omega, lateral = c.v * self._speed_scale, c.omega, 0.0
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
            k_e=self._k_e,
        )
        if lateral:
            for k, a in enumerate(arms):
                shift = to_tool_frame(lateral * x_axis, *tools[a][2])
                (v_FL, v_FR)[k][:] += shift
        fastest = max(np.linalg.norm(v_FL), np.linalg.norm(v_FR))
        scale = min(1.0, self._max_tip_speed / fastest) if fastest > 0 else 1.0
        velocity = [np.zeros(2), np.zeros(2)]
        for arm, v in zip(arms, (v_FL, v_FR), strict=True):
            if tools[arm][0]:
                velocity[arm] = scale * v
        return TipCommands(tuple(velocity), height, (False, False))

    def _oblique(self, state, lever) -> tuple[float, float, float]:
        """End game near the goal (rho_bar < ``oblique_radius``): finger tips can push a face
        obliquely, within ``oblique_cone`` of its normal (the friction cone less a margin), so
        the object is translated straight towards the goal when the goal's bearing alpha_bar
        lies inside that cone (clamped to it otherwise), at k_rho rho_bar times the bearing's
        cosine from the pushed direction, while omega = -k_phi phi_bar turns it, limited so
        that neither tip falls behind its face. Returns (forward m/s, omega rad/s, sideways
        m/s along the motion frame's x)."""
        bearing = float(np.clip(-state.alpha_bar, -self._oblique_cone, self._oblique_cone))
        speed = self._k_rho * state.rho_bar * self._speed_scale
        speed *= max(0.0, float(np.cos(-state.alpha_bar - bearing)))
        direction = rotate(np.array([0.0, 1.0]), bearing)  # motion-frame (x, y) components
        forward, lateral = speed * direction[1], speed * direction[0]
        omega = -self._k_phi * state.phi_bar
        arm = max(abs(lever[0][0]), abs(lever[1][0]), 1e-6)
        omega = float(np.clip(omega, -forward / arm, forward / arm))
        return forward, omega, lateral

    # -- events and outputs ----------------------------------------------------------------
    def _assign_role(self, features, selection) -> int | None:
        if not all(p.valid for p in features.pushers):
            return None
        return self._assign(self._tools(features), selection)

    def _calc_commands(self, context, output):
        phase, role = self._mode_of(context)
        output.set_value(self._compute(context, phase, role))

    def _calc_tip_command(self, context, output, i: int):
        commands = self._commands.Eval(context)
        v = commands.velocity[i]
        output.SetFromVector([v[0], v[1], commands.height[i]])

    def _calc_telemetry(self, context, output):
        phase, role = self._mode_of(context)
        commands = self._commands.Eval(context)
        output.SetFromVector(
            [
                float(phase),
                float(role),
                context.get_discrete_state(self._mode).GetAtIndex(COUNT),
                *commands.velocity[0],
                *commands.velocity[1],
                self._status[0].Eval(context)[2],
                self._status[1].Eval(context)[2],
                float(all_seen(self._features.Eval(context))),
                context.get_discrete_state(self._mode).GetAtIndex(REASON),
            ]
        )
