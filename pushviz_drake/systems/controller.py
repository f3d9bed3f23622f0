"""Controller side: direction and pushing-point selection, and the visual servo (24)-(25).

These systems see image features only (and the object's own footprint): no poses, no camera.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from pushviz_drake.core.control_law import Gains, ObjectCommand, servo_command
from pushviz_drake.core.image_state import lyapunov_value
from pushviz_drake.core.kinematic_loop import simulate_kinematic
from pushviz_drake.core.manoeuvre import Manoeuvre, PlannerContext, auto_step, stall_value
from pushviz_drake.core.plan_follow import FollowSettings
from pushviz_drake.core.planning import PlanSettings, pusher_strip, rigid_pose
from pushviz_drake.core.polygon import ContourError, image_workspace
from pushviz_drake.core.push_points import pushing_points
from pushviz_drake.core.selection import (
    Selection,
    ServoGeometry,
    select_task,
    servo_geometry,
    turning_radius_of,
)
from pushviz_drake.core.turning import (
    K_TURN,
    stop_phi_tolerance,
    turn_body,
    turn_command,
    turn_room_radius,
)
from pushviz_drake.core.unicycle import pose_matrix
from pushviz_drake.core.values import SharedValue
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.scenario import pushing_mu
from pushviz_drake.systems.memo import declare_memo, memoized


@dataclass(frozen=True)
class SelectionStatus(SharedValue):
    """The selector's output: the selection, or why there is none yet."""

    selection: Selection | None = None
    message: str = "waiting for a valid first image"
    #: Number of selections made so far (1 after the first; each re-selection, and with the
    #: ``auto`` planner each new leg on another face, adds one).
    count: int = 0
    #: The servo's goal this frame: the object homography of the goal pose (None: the
    #: target image's), and whether it is the final one (the servo converges only on it).
    goal: np.ndarray | None = None
    final: bool = True
    #: Re-selections (``paper``) or replans (``auto``) so far.
    replans: int = 0
    #: Why there is no plan (``auto``; the robots are then halted), "" otherwise.
    infeasible: str = ""
    #: The ``auto`` planner's state (None for ``paper``), and the selection that takes over
    #: when the last leg homes on the target.
    manoeuvre: Manoeuvre | None = None
    home: Selection | None = None
    #: Path (m) left on the current leg while its goal is a carrot (None: a fixed goal); the
    #: adapters' stall test watches it instead of the Lyapunov value.
    remaining: float | None = None



@dataclass(frozen=True)
class SelectorParams:
    """Settings of the :class:`DirectionAndPointSelector` (and of ``select_task``)."""

    #: Camera frame period (s).
    period: float
    #: k_rho, k_alpha, k_phi of (24)-(25), for the choice of (53).
    gains: Gains
    #: mu of the pushing region (59) (the friction cone less the margin).
    mu: float
    #: Delta gamma of (60)-(61) and the margin inside the limits (42) (rad).
    delta_gamma: float
    margin: float
    #: ``controller.directions``: how the motion direction is chosen.
    directions: str
    #: Radius (m) of the pushers' round contact part.
    pusher_radius: float
    #: ``controller.planner`` ("auto" or "paper"), and the auto planner's settings.
    planner: str = "paper"
    max_replans: int = 0
    workspace_px: tuple = ()
    workspace_margin_px: float = 0.0
    image_size: tuple = (0, 0)
    plan_clearance: float = 0.0
    turn_radius_factor: float = 1.0
    #: Plans may turn the object in place (pushers on opposite faces; not the arms).
    turn_in_place: bool = False
    #: The servo's settings and the run's length, for the prediction of the paper's leg.
    servo: ServoParams | None = None
    duration: float = 0.0

    @classmethod
    def from_scenario(cls, scenario, *, pusher_radius: float) -> SelectorParams:
        """From the scenario's camera rate and controller settings; ``pusher_radius`` from
        its robot kind."""
        k = scenario.controller
        return cls(
            period=1.0 / scenario.camera.rate_hz,
            gains=Gains(k_rho=k.k_rho, k_alpha=k.k_alpha, k_phi=k.k_phi),
            mu=pushing_mu(scenario),
            delta_gamma=math.radians(k.delta_gamma_deg),
            margin=math.radians(k.direction_margin_deg),
            directions=k.directions,
            pusher_radius=float(pusher_radius),
            planner=k.planner,
            max_replans=int(k.max_replans),
            workspace_px=tuple(tuple(float(c) for c in p) for p in k.workspace_px),
            workspace_margin_px=float(k.workspace_margin_px),
            image_size=(int(scenario.camera.width), int(scenario.camera.height)),
            plan_clearance=float(k.plan_clearance),
            turn_radius_factor=float(k.turn_radius_factor),
            turn_in_place=bool(k.turn_in_place),
            servo=ServoParams.from_scenario(scenario),
            duration=float(scenario.duration),
        )

    def planner_context(self, footprint: np.ndarray) -> PlannerContext:
        """What the ``auto`` planner plans with (:mod:`pushviz_drake.core.manoeuvre`)."""
        return planner_context(self, footprint)

    def select_task_settings(self) -> dict:
        """The keyword arguments of :func:`~pushviz_drake.core.selection.select_task`."""
        return dict(gains=self.gains, mu=self.mu, delta_gamma=self.delta_gamma,
                    margin=self.margin, directions=self.directions,
                    pusher_radius=self.pusher_radius)


#: The paper's leg is predicted this long (s) at least, whatever the run's own length: whether
#: the law reaches the target does not depend on where a run is cut.
PREDICTION_HORIZON = 120.0
#: Smallest turning radius (m) a plan uses, for pushers that can turn the object about G.
MIN_PLAN_RADIUS = 0.15
#: OMPL's RRTConnect budget (s per axis and final direction, as much again to simplify), the
#: planner's last resort (:func:`~pushviz_drake.core.turn_planning.plan_with_turns`): a
#: target beside the edge can need a many-point turn that no direct, one-stop or turning
#: plan is (random 200 scenario 0046: five face switches).
RRT_BUDGET = 0.5


def planner_context(params: SelectorParams, footprint: np.ndarray) -> PlannerContext:
    """The auto planner's context: the workspace (the scenario's polygon, or the image, less
    the margin, in image-frame pixels), the turning radius of each push direction (the
    friction limit D / mu of :func:`turning_radius_of` times ``turn_radius_factor``), the
    room the pushers need (their centres stay in the workspace: their radius plus
    ``plan_clearance`` beside the object) and, for pushers that only
    push forwards and ``turn_in_place``, the disc a turn in place sweeps."""
    region = image_workspace(params.image_size, params.workspace_margin_px,
                             params.workspace_px)
    footprint = np.asarray(footprint, dtype=float)
    sideways = params.directions == "face_normal_centre"

    def radius_of(y):
        r = turning_radius_of(footprint, y, mu=params.mu, delta_gamma=params.delta_gamma,
                              directions=params.directions, pusher_radius=params.pusher_radius)
        return max(params.turn_radius_factor * r, MIN_PLAN_RADIUS)

    room = params.pusher_radius + params.plan_clearance

    def pushers_of(y):
        push = pushing_points(footprint, np.zeros(2), y, mu=params.mu,
                              delta_gamma=params.delta_gamma)
        return pusher_strip((push.P_L, push.P_R), y, params.pusher_radius, room)

    turns = not sideways and params.turn_in_place
    body = turn_body(footprint, pusher_radius=params.pusher_radius) if turns else np.zeros((0, 2))
    return PlannerContext(
        footprint=footprint, workspace_px=region, radius_of=radius_of,
        pushers_of=pushers_of,
        plan_settings=PlanSettings(
            room=room, time_limit=RRT_BUDGET,
            turn_room=turn_room_radius(footprint, pusher_radius=params.pusher_radius)
            if turns else 0.0,
            turn_body=tuple((float(x), float(y)) for x, y in body)),
        follow_settings=FollowSettings(),
        sideways=sideways,
        pusher_radius=params.pusher_radius,
        paper_path=None if params.servo is None else functools.partial(
            predicted_paper_path, servo=params.servo,
            duration=max(params.duration, PREDICTION_HORIZON)),
    )


def predicted_paper_path(H_now, H_target, selection, *, servo: ServoParams, duration: float):
    """The object's poses (N, 3) in the frame of the object now, along the paper's single leg
    on ``selection`` as the servo would drive it (:func:`drive_selection` through ``H_now``:
    in the object's own frame the image is that map). None when it would not converge within
    ``duration``."""
    run = drive_selection(selection, np.zeros(3), rigid_pose(H_now, H_target), H_now,
                          servo=servo, duration=duration)
    if run.termination != "converged":
        return None
    ref = selection.reference
    c, s = np.cos(run.poses[:, 2]), np.sin(run.poses[:, 2])
    return np.column_stack([run.poses[:, 0] - c * ref[0] + s * ref[1],
                            run.poses[:, 1] - s * ref[0] - c * ref[1], run.poses[:, 2]])


def drive_selection(selection, pose, goal, H, *, servo: ServoParams, duration: float):
    """The paper's leg on ``selection`` as the unicycle (7) of its reference point M under
    (24)-(25) with (43)-(44) and the servo's settings, from the object at ``pose`` to
    ``goal`` (planar poses in the plane ``H`` maps into the image): simulate_kinematic's
    result, in poses of M."""
    ref, arms, scale = selection.reference, selection.lever_arms, servo.speed_scale
    point = np.array([ref[0], ref[1], 1.0])
    return simulate_kinematic(
        start=np.array([*(pose_matrix(pose) @ point)[:2], pose[2]]),
        target=np.array([*(pose_matrix(goal) @ point)[:2], goal[2]]),
        H=H, gains=servo.gains, max_speed=servo.max_speed / scale, speed_scale=scale,
        dt=servo.period, duration=duration, r_left=arms.left / scale,
        r_right=arms.right / scale, r_left_x=arms.left_x / scale,
        r_right_x=arms.right_x / scale, y_O=selection.y_O, rho_tol_px=servo.rho_tolerance,
        phi_tol=servo.phi_tolerance, terminal_radius=servo.terminal_radius,
    )


@dataclass(frozen=True)
class ServoParams:
    """Settings of the :class:`VisualServoController` (units as its docstring says)."""

    period: float
    gains: Gains
    #: m/s per px/s, and the pushers' speed cap (m/s).
    speed_scale: float
    max_speed: float
    #: Convergence: rho_bar below rho_tolerance (px) and |phi_bar| below phi_tolerance (rad).
    rho_tolerance: float
    phi_tolerance: float
    #: Inside this image distance (px) the servo steers phi_bar directly (0: off).
    terminal_radius: float

    @classmethod
    def from_scenario(cls, scenario) -> ServoParams:
        k = scenario.controller
        return cls(
            period=1.0 / scenario.camera.rate_hz,
            gains=Gains(k_rho=k.k_rho, k_alpha=k.k_alpha, k_phi=k.k_phi),
            speed_scale=float(k.speed_scale),
            max_speed=float(k.max_speed),
            rho_tolerance=float(k.rho_tolerance_px),
            phi_tolerance=math.radians(k.phi_tolerance_deg),
            terminal_radius=float(k.terminal_radius_px),
        )


def object_command(selection: Selection, H: np.ndarray, H_goal: np.ndarray, state,
                   params: ServoParams) -> ObjectCommand:
    """The servo's object command for ``selection`` towards the goal image ``H_goal`` (the
    object now: ``H``; ``state``: the image state (6) for the selection): (24)-(25) with
    (43)-(44) and the speed cap in the units of :class:`VisualServoController`, or for a turn
    in place the turn law (v = 0, omega in rad/s)."""
    if selection.turn:
        omega, error = turn_command(H, H_goal, selection, max_speed=params.max_speed)
        return ObjectCommand(0.0, omega, 0.0, K_TURN * error, False, 1.0)
    arms, k = selection.lever_arms, 1.0 / params.speed_scale
    return servo_command(
        state, params.gains, r_left=k * arms.left, r_right=k * arms.right,
        r_left_x=k * arms.left_x, r_right_x=k * arms.right_x,
        max_speed=params.max_speed / params.speed_scale, terminal_radius=params.terminal_radius,
    )


class DirectionAndPointSelector(LeafSystem):
    """Chooses the motion direction (Sec. 4) and the pushing points (Sec. 5).

    .. pydrake_system::

        name: DirectionAndPointSelector
        input_ports:
        - features
        - reselect
        output_ports:
        - selection

    - ``features``: ``ImageFeatures`` of the current image.
    - ``reselect`` (1,), optional: the number of the selection that the pushers gave up on
      (a stall); when it equals the current count, the task is chosen again from the current
      image. Unconnected, the selection is made once.
    - ``selection``: ``SelectionStatus``; its ``selection`` is set at the first frame with
      valid features and then kept until a re-selection is asked for.

    The target features (from the target image, through the same extractor) and the
    object's footprint in its own frame are constructor parameters.
    """

    def __init__(
        self, *, params: SelectorParams, target_features: ImageFeatures, footprint: np.ndarray
    ):
        super().__init__()
        if not target_features.valid:
            raise ValueError("the target image has no detectable object")
        self._target = target_features
        self._footprint = np.asarray(footprint, dtype=float)
        self._settings = params.select_task_settings()
        self._max_replans = params.max_replans
        self._planner = (
            params.planner_context(self._footprint) if params.planner == "auto" else None
        )
        self._features = self.DeclareAbstractInputPort(
            name="features", model_value=AbstractValue.Make(ImageFeatures())
        )
        self._reselect = self.DeclareVectorInputPort(name="reselect", size=1)
        self._state = self.DeclareAbstractState(AbstractValue.Make(SelectionStatus()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=params.period, offset_sec=0.0, update=self._update
        )
        self.DeclareStateOutputPort(name="selection", state_index=self._state)

    def _update(self, context, state):
        status = context.get_abstract_state(int(self._state)).get_value()
        if self._planner is not None:
            new = self._auto_update(context, status)
            if new is not status:
                state.get_mutable_abstract_state(int(self._state)).set_value(new)
            return
        if status.selection is not None:
            if not self._reselect.HasValue(context):
                return
            if int(self._reselect.Eval(context)[0]) != status.count:
                return
        features = self._features.Eval(context)
        if not features.valid:
            return
        try:
            selection = select_task(
                features.object_homography,
                self._target.object_homography,
                self._footprint,
                **self._settings,
            )
            message = "selected" if status.count == 0 else f"re-selected ({status.count})"
            status = SelectionStatus(selection=selection, message=message, count=status.count + 1,
                                     replans=status.count)
        except (ContourError, ValueError) as e:
            status = SelectionStatus(
                selection=None, message=f"no selection: {e}", count=status.count
            )
        state.get_mutable_abstract_state(int(self._state)).set_value(status)

    # -- the auto planner (decisions in pushviz_drake.core.manoeuvre) -----------------------
    def _select(self, H, H_goal, only):
        return select_task(H, H_goal, self._footprint, only=only, **self._settings)

    def _auto_update(self, context, status: SelectionStatus) -> SelectionStatus:
        """Plan at the first valid frame; then follow the legs, a new selection at each face
        switch, and replan after a stall (the adapter's ``reselect`` request) or a drift off
        the plan (:func:`~pushviz_drake.core.manoeuvre.auto_step`)."""
        if status.infeasible:
            return status
        features = self._features.Eval(context)
        if not features.valid:
            return status
        stall = (status.manoeuvre is not None and self._reselect.HasValue(context)
                 and int(self._reselect.Eval(context)[0]) == status.count)
        try:
            step = auto_step(
                self._planner, self._select, status.manoeuvre, features.object_homography,
                self._target.object_homography, context.get_time(), stall=stall,
                current_y=None if status.selection is None or status.selection.turn
                else status.selection.y_O,
                homing_ready=status.home is not None, max_replans=self._max_replans,
            )
        except (ContourError, ValueError) as e:
            return dataclasses.replace(status, selection=None, message=f"no selection: {e}")
        m = step.manoeuvre
        if step.action == "wait":
            return status
        if step.action == "infeasible":
            return SelectionStatus(message=step.message, count=status.count,
                                   replans=m.replans, infeasible=m.infeasible, manoeuvre=m)
        if step.action == "home":
            return dataclasses.replace(status, selection=status.home, home=None, goal=None,
                                       final=True, manoeuvre=m, remaining=None)
        if step.action == "follow":
            return dataclasses.replace(status, goal=step.goal, final=m.final, manoeuvre=m,
                                       remaining=stall_value(m, step.goal is None))
        return SelectionStatus(
            selection=step.selection, message=step.message,
            count=status.count + 1 if step.new_face else status.count, goal=step.goal,
            final=m.final, replans=m.replans, manoeuvre=m, home=step.home,
            remaining=stall_value(m, step.goal is None),
        )


@dataclass(frozen=True)
class ServoOutput(SharedValue):
    """One frame of the servo: what it measured and what it asks the object to do."""

    #: False while there is no selection or the features are invalid (command is zero).
    active: bool = False
    #: True once rho_bar and |phi_bar| have been within tolerance (latched; command zero).
    converged: bool = False
    geometry: ServoGeometry | None = None
    command: ObjectCommand | None = None
    #: The Lyapunov value (54) of the image state (nan while inactive).
    lyapunov: float = math.nan


#: Camera frames over which the servo averages rho_bar and |phi_bar| before it stops: with
#: 1 px of corner noise a single frame read a box 2.2 cm off as 2 px from its target (random
#: 200 scenario 3). The kinematic loops, without noise, stop at the first frame within.
CONVERGE_FRAMES = 5

#: Telemetry layout of the controller (one row per camera frame).
CONTROLLER_TELEMETRY = (
    "active",
    "converged",
    "rho_bar",
    "alpha_bar",
    "phi_bar",
    "psi_bar",
    "v",
    "omega",
    "v_raw",
    "omega_raw",
    "lyapunov",
)


class VisualServoController(LeafSystem):
    """The control law (24)-(25) with the forward-motion limits (42)-(44), in the image.

    .. pydrake_system::

        name: VisualServoController
        input_ports:
        - features
        - selection
        output_ports:
        - servo
        - telemetry

    - ``features``: ``ImageFeatures`` of the current image; ``selection``: ``SelectionStatus``.
    - ``servo``: ``ServoOutput``: the image state and the object command (v in px/s, omega in
      rad/s) after (43)-(44) and the pusher speed cap.

    Units. A robot is sent ``speed_scale`` (m/s per px/s, the documented gain of the units
    rule) times an image speed, so v reaches the object as ``speed_scale * v`` m/s, while
    omega (rad/s) is what the robots' speed difference makes the object turn at: (62)-(63) are
    evaluated with the pushing points' lever arms from the object's own geometry (metres)
    divided by ``speed_scale``. In those units (43)-(44) say exactly that no robot is asked to
    back off, and ``max_speed`` (m/s) becomes ``max_speed / speed_scale``.
    - ``telemetry``: vector, see ``CONTROLLER_TELEMETRY``.

    A turn selection (``Selection.turn``) is driven by the turn law instead
    (:func:`~pushviz_drake.core.turning.turn_command`: v = 0, omega in rad/s of the object's
    own plane from the yaw error to the goal).

    Stops (command zero, latched in state) once the means of rho_bar and |phi_bar| over the
    last ``CONVERGE_FRAMES`` frames of the last leg are below ``rho_tolerance`` (px) and
    ``phi_tolerance`` (rad): one frame of noisy corners can read the object several pixels
    nearer than it is, while the mean of a few still stops a servo whose noisy readings
    straddle the tolerance.
    """

    def __init__(self, *, params: ServoParams, target_features: ImageFeatures):
        super().__init__()
        self._target = target_features
        self._params = params
        self._rho_tolerance = params.rho_tolerance
        self._phi_tolerance = params.phi_tolerance
        period = params.period
        self._features = self.DeclareAbstractInputPort(
            name="features", model_value=AbstractValue.Make(ImageFeatures())
        )
        self._selection = self.DeclareAbstractInputPort(
            name="selection", model_value=AbstractValue.Make(SelectionStatus())
        )
        # [converged (latched), frames of the last leg so far (up to CONVERGE_FRAMES), the
        # last CONVERGE_FRAMES values of rho_bar, then of |phi_bar|]
        self._converged = self.DeclareDiscreteState(2 + 2 * CONVERGE_FRAMES)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=period, offset_sec=0.0, update=self._update
        )
        prerequisites = {
            self._features.ticket(),
            self._selection.ticket(),
            self.xd_ticket(),
        }
        self._memo = declare_memo(self, "last servo output")
        self._servo = self.DeclareAbstractOutputPort(
            name="servo",
            alloc=lambda: AbstractValue.Make(ServoOutput()),
            calc=self._calc_servo,
            prerequisites_of_calc=prerequisites,
        )
        self.DeclareVectorOutputPort(
            name="telemetry",
            model_value=BasicVector(len(CONTROLLER_TELEMETRY)),
            calc=self._calc_telemetry,
            prerequisites_of_calc={self._servo.cache_entry().ticket()},
        )

    def _measure(self, context) -> ServoOutput:
        features = self._features.Eval(context)
        status = self._selection.Eval(context)
        selection = status.selection
        converged = bool(context.get_discrete_state(self._converged).GetAtIndex(0) > 0.5)
        if selection is None or not features.valid:
            return ServoOutput(active=False, converged=converged)
        goal = self._target.object_homography if status.goal is None else status.goal
        geometry = servo_geometry(features.object_homography, goal, selection)
        command = object_command(selection, features.object_homography, goal, geometry.state,
                                 self._params)
        if converged:
            command = ObjectCommand(0.0, 0.0, command.v_raw, command.omega_raw, True, 0.0)
        g = self._params.gains
        try:
            value = lyapunov_value(geometry.state, k_rho=g.k_rho, k_alpha=g.k_alpha,
                                   k_phi=g.k_phi)
        except ValueError:  # gains that break (29) have no V of (54): nothing to watch
            value = math.nan
        return ServoOutput(
            active=True, converged=converged, geometry=geometry, command=command, lyapunov=value
        )

    def _update(self, context, discrete_state):
        out = self._servo.Eval(context)
        if out.converged:
            return
        state = discrete_state.get_mutable_vector(self._converged)
        status = self._selection.Eval(context)
        if not (out.active and status.final):
            state.SetAtIndex(1, 0.0)
            return
        k, s = CONVERGE_FRAMES, out.geometry.state
        values = state.get_value()
        rho = np.append(values[2:2 + k], s.rho_bar)[1:]
        phi = np.append(values[2 + k:], abs(s.phi_bar))[1:]
        count = min(values[1] + 1.0, k)
        phi_tolerance = stop_phi_tolerance(status.selection, self._phi_tolerance)
        done = (count >= k and float(np.mean(rho)) < self._rho_tolerance
                and float(np.mean(phi)) < phi_tolerance)
        state.SetFromVector(np.concatenate([[float(done), count], rho, phi]))

    def _calc_servo(self, context, output):
        inputs = (self._features.Eval(context), self._selection.Eval(context))
        converged = float(context.get_discrete_state(self._converged).GetAtIndex(0))
        output.set_value(
            memoized(self._memo, context, inputs, (converged,), lambda: self._measure(context))
        )

    def _calc_telemetry(self, context, output):
        out = self._servo.Eval(context)
        row = np.full(len(CONTROLLER_TELEMETRY), math.nan)
        row[0], row[1] = float(out.active), float(out.converged)
        if out.geometry is not None:
            s, c = out.geometry.state, out.command
            row[2:] = [
                s.rho_bar,
                s.alpha_bar,
                s.phi_bar,
                s.psi_bar,
                c.v,
                c.omega,
                c.v_raw,
                c.omega_raw,
                out.lyapunov,
            ]
        output.SetFromVector(row)
