"""Robot side of one arm: tip velocity command -> differential IK -> desired joint state.

This system uses the arm's own kinematic model (the robot's known position and velocity
kinematics, as the paper's Sec. 6.2 says) and its own joint state (proprioception). It never
sees the object, the camera or any ground truth.
"""

from __future__ import annotations

import math
import sys

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RotationMatrix
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DifferentialInverseKinematicsStatus,
    DoDifferentialInverseKinematics,
)
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem, ValueProducer

#: Status vector layout of :class:`ArmDifferentialIK` (output ``status``).
ARM_STATUS = ("tip_height", "speed_ratio", "out_of_reach", "sigma_min")
#: Gains (1/s) of the tip height and finger orientation feedback.
HEIGHT_GAIN = 4.0
ORIENTATION_GAIN = 4.0
#: Vertical tip speed cap (m/s).
MAX_VERTICAL_SPEED = 0.08
#: Margin (rad) kept inside the joint position limits, and the fraction of the velocity limits
#: the IK may use.
LIMIT_MARGIN = math.radians(5.0)
VELOCITY_FRACTION = 0.9
#: The elbow (joint 4) is kept at least this far from straight (its singularity), rad.
ELBOW_MIN = math.radians(15.0)
#: A commanded motion counts as out of reach when the IK achieves less than this fraction of
#: it for longer than ``REACH_PATIENCE`` seconds.
REACH_RATIO = 0.5
REACH_PATIENCE = 0.5
#: Commanded positions are kept within this distance (rad) of the measured ones (anti-windup
#: when the arm is blocked).
MAX_LEAD = 0.05
#: Joint-centering gain (1/s) towards the home posture, acting in the task's nullspace.
CENTERING_GAIN = 0.5


def orientation_error(R_current: np.ndarray, R_desired: np.ndarray) -> np.ndarray:
    """Rotation vector (rad, expressed in the common frame) taking R_current to R_desired."""
    R = RotationMatrix(np.asarray(R_desired) @ np.asarray(R_current).T)
    aa = R.ToAngleAxis()
    return aa.axis() * aa.angle()


class ArmDifferentialIK(LeafSystem):
    """Tip velocity in the tool frame + tip height -> desired joint state of one arm.

    .. pydrake_system::

        name: ArmDifferentialIK
        input_ports:
        - tip_command
        - arm_state
        output_ports:
        - desired_state
        - status

    - ``tip_command`` (3,): [v_Fx, v_Fy, z_target]: the tip's horizontal velocity in its own
      tool frame (x_F, y_F; m/s, the output of (66)/(67)) and the height (m above the table)
      the tip should be at.
    - ``arm_state`` (14,): measured [q, v] of the arm (rad, rad/s), the plant's state output for
      the arm's model instance.
    - ``desired_state`` (14,): [q_d, v_d] for the plant's desired-state input (implicit PD).
    - ``status`` (4,): see ``ARM_STATUS``: measured tip height (m above the table), achieved /
      commanded task speed (1 when the motion is fully achieved), 1 while a commanded motion
      has been out of reach (joint position or velocity limits) for ``REACH_PATIENCE`` s, and
      the smallest singular value of the translational Jacobian (m/rad).

    Every ``period`` s, ``DoDifferentialInverseKinematics`` finds joint velocities v whose tip
    twist is as close as possible to [w, v_tip] in direction and size, where v_tip =
    v_Fx x_F + v_Fy y_F + HEIGHT_GAIN (z_target - z) z, and w turns the finger back to the
    home orientation (vertical, the home yaw), subject to joint position limits (less
    ``LIMIT_MARGIN``, the elbow kept ``ELBOW_MIN`` from straight), velocity limits
    (``VELOCITY_FRACTION``) and a nullspace pull towards the home posture. The commanded
    position is integrated from those velocities (q_d = q_k + v (t - t_k) between updates).
    When less than ``REACH_RATIO`` of a commanded motion is achieved for ``REACH_PATIENCE``
    s, the arm reports it on stderr once per episode and in ``status``.

    ``plant``/``tool_frame``: the arm's own kinematic model with its base at the identity
    (:func:`pushviz_drake.scene.dual_arm.arm_kinematics_plant`); ``base_height``: the base's
    height above the table (m); ``home``: home joint positions (rad).
    """

    def __init__(
        self,
        *,
        plant,
        tool_frame,
        home,
        base_height: float,
        period: float,
        name: str = "arm",
        position_limits=None,
        velocity_limits=None,
    ):
        super().__init__()
        self._plant = plant
        self._frame = tool_frame
        self._world = plant.world_frame()
        self._home = np.asarray(home, dtype=float)
        self._base_height = float(base_height)
        self._period = float(period)
        self._label = name
        n = plant.num_positions()
        self._n = n
        lower = plant.GetPositionLowerLimits() if position_limits is None else position_limits[0]
        upper = plant.GetPositionUpperLimits() if position_limits is None else position_limits[1]
        lower = np.asarray(lower, float) + LIMIT_MARGIN
        upper = np.asarray(upper, float) - LIMIT_MARGIN
        # The elbow stays bent to the side it has at home.
        if self._home[3] >= 0:
            lower[3] = max(lower[3], ELBOW_MIN)
        else:
            upper[3] = min(upper[3], -ELBOW_MIN)
        self._lower, self._upper = lower, upper
        vmax = plant.GetVelocityUpperLimits() if velocity_limits is None else velocity_limits
        vmax = VELOCITY_FRACTION * np.asarray(vmax, float)
        params = DifferentialInverseKinematicsParameters(num_positions=n, num_velocities=n)
        params.set_time_step(self._period)
        params.set_joint_position_limits((lower, upper))
        params.set_joint_velocity_limits((-vmax, vmax))
        params.set_nominal_joint_position(self._home)
        params.set_joint_centering_gain(CENTERING_GAIN * np.eye(n))
        self._params = params
        home_context = plant.CreateDefaultContext()
        plant.SetPositions(home_context, self._home)
        self._R_home = (
            plant.CalcRelativeTransform(home_context, self._world, self._frame)
            .rotation()
            .matrix()
        )

        self._command = self.DeclareVectorInputPort(name="tip_command", size=3)
        self._state = self.DeclareVectorInputPort(name="arm_state", size=2 * n)
        # Discrete state: q_k (n), v_k (n), t_k, speed ratio, time the shortfall began (nan:
        # none), reported flag, sigma_min.
        self._xd = self.DeclareDiscreteState(2 * n + 5)
        # The arm model's kinematics at the measured and at the commanded joint positions:
        # plant Contexts held in this system's cache (per Context, never in self).
        self._measured = self._kinematics_entry(
            "measured kinematics", lambda c: self._state.Eval(c)[:n], {self._state.ticket()}
        )
        self._commanded = self._kinematics_entry(
            "commanded kinematics",
            self._commanded_positions,
            {self.xd_ticket(), self.time_ticket(), self._state.ticket()},
        )
        self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._period, offset_sec=0.0, update=self._update
        )
        self.DeclareVectorOutputPort(
            name="desired_state",
            model_value=BasicVector(2 * n),
            calc=self._calc_desired_state,
            prerequisites_of_calc={self.xd_ticket(), self.time_ticket()},
        )
        self.DeclareVectorOutputPort(
            name="status",
            model_value=BasicVector(len(ARM_STATUS)),
            calc=self._calc_status,
            prerequisites_of_calc={self.xd_ticket(), self._state.ticket()},
        )

    # -- kinematics of the robot's own model ---------------------------------------------
    def _kinematics_entry(self, description: str, positions, prerequisites):
        def calc(context, value):
            self._plant.SetPositions(value.get_mutable_value(), positions(context))

        return self.DeclareCacheEntry(
            description,
            ValueProducer(
                allocate=lambda: AbstractValue.Make(self._plant.CreateDefaultContext()),
                calc=calc,
            ),
            prerequisites,
        )

    def _tool_pose(self, plant_context):
        """(R_BF 3 x 3, p_BF (3,)) of the tool frame in the base frame."""
        X = self._plant.CalcRelativeTransform(plant_context, self._world, self._frame)
        return X.rotation().matrix(), X.translation()

    def _commanded_positions(self, context) -> np.ndarray:
        """q_k + v_k (t - t_k), within MAX_LEAD of the measured positions and the limits."""
        n = self._n
        x = context.get_discrete_state(self._xd).get_value()
        q_cmd = x[:n] + x[n : 2 * n] * (context.get_time() - x[2 * n])
        q_meas = self._state.Eval(context)[:n]
        q_cmd = q_meas + np.clip(q_cmd - q_meas, -MAX_LEAD, MAX_LEAD)
        return np.clip(q_cmd, self._lower, self._upper)

    def solve(self, plant_context, v, command):
        """One differential IK step from the arm model's ``plant_context`` (at positions q) and
        velocities v: (v_next, speed ratio, sigma_min)."""
        q = self._plant.GetPositions(plant_context)
        R, p = self._tool_pose(plant_context)
        x_F = R[:, 0].copy()
        y_F = R[:, 1].copy()
        x_F[2] = y_F[2] = 0.0
        x_F /= max(np.linalg.norm(x_F), 1e-9)
        y_F /= max(np.linalg.norm(y_F), 1e-9)
        v_Fx, v_Fy, z_target = (float(c) for c in command)
        v_z = HEIGHT_GAIN * (z_target - (p[2] + self._base_height))
        v_z = float(np.clip(v_z, -MAX_VERTICAL_SPEED, MAX_VERTICAL_SPEED))
        v_tip = v_Fx * x_F + v_Fy * y_F + np.array([0.0, 0.0, v_z])
        w = ORIENTATION_GAIN * orientation_error(R, self._R_home)
        V = np.concatenate([w, v_tip])
        J = self._plant.CalcJacobianSpatialVelocity(
            plant_context,
            JacobianWrtVariable.kV,
            self._frame,
            np.zeros(3),
            self._world,
            self._world,
        )
        sigma_min = float(np.linalg.svd(J[3:], compute_uv=False)[-1])
        result = DoDifferentialInverseKinematics(
            q_current=np.asarray(q, float),
            v_current=np.asarray(v, float),
            V=V,
            J=J,
            parameters=self._params,
        )
        if (
            result.status != DifferentialInverseKinematicsStatus.kSolutionFound
            or result.joint_velocities is None
        ):
            return np.zeros(self._n), 0.0 if np.linalg.norm(V) > 1e-6 else 1.0, sigma_min
        v_next = np.asarray(result.joint_velocities, float).reshape(-1)
        demanded = float(np.linalg.norm(V))
        ratio = 1.0 if demanded < 1e-4 else float(np.linalg.norm(J @ v_next) / demanded)
        return v_next, min(ratio, 1.0), sigma_min

    # -- events and outputs ----------------------------------------------------------------
    def _initialize(self, context, discrete_state):
        q = self._state.Eval(context)[: self._n]
        x = np.zeros(2 * self._n + 5)
        x[: self._n] = q
        x[2 * self._n] = context.get_time()
        x[2 * self._n + 1] = 1.0
        x[2 * self._n + 2] = np.nan
        discrete_state.get_mutable_vector(self._xd).SetFromVector(x)
        return EventStatus.Succeeded()

    def _update(self, context, discrete_state):
        n = self._n
        x = context.get_discrete_state(self._xd).get_value().copy()
        t = context.get_time()
        commanded = self._commanded.Eval(context)
        q_cmd = self._plant.GetPositions(commanded)
        command = self._command.Eval(context)
        v_next, ratio, sigma_min = self.solve(commanded, x[n : 2 * n], command)
        short = ratio < REACH_RATIO
        since, reported = x[2 * n + 2], x[2 * n + 3]
        if short:
            if np.isnan(since):
                since = t
            if t - since >= REACH_PATIENCE and reported < 0.5:
                print(
                    f"\n{self._label}: commanded tip motion out of reach at t = {t:.2f} s "
                    f"(achieving {100 * ratio:.0f} % of it: joint position or velocity limits)",
                    file=sys.stderr,
                )
                reported = 1.0
        else:
            since, reported = np.nan, 0.0
        x[:n], x[n : 2 * n], x[2 * n] = q_cmd, v_next, t
        x[2 * n + 1], x[2 * n + 2], x[2 * n + 3], x[2 * n + 4] = ratio, since, reported, sigma_min
        discrete_state.get_mutable_vector(self._xd).SetFromVector(x)
        return EventStatus.Succeeded()

    def _calc_desired_state(self, context, output):
        n = self._n
        x = context.get_discrete_state(self._xd).get_value()
        v = x[n : 2 * n]
        q = x[:n] + v * (context.get_time() - x[2 * n])
        output.SetFromVector(np.concatenate([q, v]))

    def _calc_status(self, context, output):
        n = self._n
        x = context.get_discrete_state(self._xd).get_value()
        tip_height = self._tool_pose(self._measured.Eval(context))[1][2] + self._base_height
        output.SetFromVector([tip_height, x[2 * n + 1], x[2 * n + 3], x[2 * n + 4]])
