"""Plant-side physics emulation of a differential-drive robot's no-slip wheels.

This is *not* the controller: it stands for the robot's wheels and motor loop. The controller
side sends wheel angular speeds; this system turns them into the desired state of the pusher's
three PD-servoed planar joints (see :mod:`pushviz_drake.scene.pusher`).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem


def unicycle_velocity(
    wheel_speeds, *, wheel_radius: float, axle_length: float, max_wheel_speed: float
) -> tuple[float, float]:
    """(v, omega) of a differential drive from (left, right) wheel speeds (rad/s).

    Each wheel speed is first clipped to +-``max_wheel_speed`` (motor saturation, independently
    per wheel, as real motors do). Then, with r the wheel radius and L the axle length:
    v = r (w_R + w_L) / 2 (m/s, along the robot's +x) and omega = r (w_R - w_L) / L (rad/s).
    """
    left, right = (min(max(float(w), -max_wheel_speed), max_wheel_speed) for w in wheel_speeds)
    return wheel_radius * 0.5 * (right + left), wheel_radius * (right - left) / axle_length


class DifferentialDriveServo(LeafSystem):
    """Wheel speeds -> desired planar-joint state of one pusher (no-slip wheel emulation).

    .. pydrake_system::

        name: DifferentialDriveServo
        input_ports:
        - wheel_speeds
        - robot_state
        output_ports:
        - desired_state
        - body_velocity

    - ``wheel_speeds`` (2,): [left, right] wheel angular speeds (rad/s), clipped at
      ``max_wheel_speed``.
    - ``robot_state`` (6,): [x, y, yaw, x_dot, y_dot, yaw_dot] of the pusher's joints (m, rad,
      m/s, rad/s), i.e. ``plant.get_state_output_port(pusher_instance)``.
    - ``desired_state`` (6,): [x_d, y_d, yaw_d, x_dot_d, y_dot_d, yaw_dot_d], for
      ``plant.get_desired_state_input_port(pusher_instance)``.
    - ``body_velocity`` (2,): the commanded (v, omega) after saturation (m/s, rad/s).

    Unicycle model (:func:`unicycle_velocity`): v = r (w_R + w_L) / 2, omega = r (w_R - w_L) / L,
    and the desired joint velocities are (v cos(yaw_ref), v sin(yaw_ref), omega).

    Desired positions: the servo *integrates* a reference pose q_ref (discrete state, updated
    every plant step ``time_step``) with that velocity, i.e. perfect wheel odometry, and outputs
    q_ref one step ahead (the value the plant's implicit PD should reach at the end of the
    step). We chose this over "desired position = current position" (a pure velocity servo)
    because it tracks better: a velocity servo has a steady-state velocity error of
    load / Kd and its heading drifts under contact torques, while with an integrated reference
    the proportional term removes both, as non-slipping wheels would. When the load exceeds
    the actuators' effort limits (the wheels "slip"), q_ref is kept within
    ``saturation_error`` of the measured pose (anti-windup), so a blocked robot does not
    lunge forward when released. q_ref is set to the measured pose at initialization (an
    initialization event), so ``set_initial_state`` on the plant is all a user needs.

    Modelling choice: lateral no-slip of the wheels is enforced by this servo (the desired
    lateral velocity is zero and the PD holds it, up to the effort limit), not by contact with
    the table; the pushers float above the table and have no wheels.
    """

    def __init__(
        self,
        *,
        wheel_radius: float,
        axle_length: float,
        max_wheel_speed: float,
        time_step: float,
        saturation_error,
    ):
        super().__init__()
        if min(wheel_radius, axle_length, max_wheel_speed, time_step) <= 0:
            raise ValueError("DifferentialDriveServo: all parameters must be positive")
        self._wheel_radius = float(wheel_radius)
        self._axle_length = float(axle_length)
        self._max_wheel_speed = float(max_wheel_speed)
        self._time_step = float(time_step)
        self._error_limit = np.asarray(saturation_error, dtype=float).reshape(3)
        self._wheel_speeds = self.DeclareVectorInputPort(name="wheel_speeds", size=2)
        self._robot_state = self.DeclareVectorInputPort(name="robot_state", size=6)
        self._q_ref = self.DeclareDiscreteState(3)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._time_step, offset_sec=0.0, update=self._update
        )
        self._desired_state = self.DeclareVectorOutputPort(
            name="desired_state",
            model_value=BasicVector(6),
            calc=self._calc_desired_state,
            prerequisites_of_calc={
                self.xd_ticket(),
                self._wheel_speeds.ticket(),
            },
        )
        self.DeclareVectorOutputPort(
            name="body_velocity",
            model_value=BasicVector(2),
            calc=self._calc_body_velocity,
            prerequisites_of_calc={self._wheel_speeds.ticket()},
        )

    def _velocity(self, context) -> tuple[float, float]:
        return unicycle_velocity(
            self._wheel_speeds.Eval(context),
            wheel_radius=self._wheel_radius,
            axle_length=self._axle_length,
            max_wheel_speed=self._max_wheel_speed,
        )

    def _q_dot(self, context, yaw: float) -> np.ndarray:
        v, omega = self._velocity(context)
        return np.array([v * math.cos(yaw), v * math.sin(yaw), omega])

    def _initialize(self, context, discrete_state):
        discrete_state.set_value(self._q_ref, self._robot_state.Eval(context)[:3])
        return EventStatus.Succeeded()

    def _update(self, context, discrete_state):
        q = self._robot_state.Eval(context)[:3]
        # q_ref + time_step * q_dot(q_ref), as the plant was just given it (cached).
        q_next = self._desired_state.Eval(context)[:3]
        # Anti-windup ("slip"): the reference never leads the body by more than saturates it.
        q_next = q + np.clip(q_next - q, -self._error_limit, self._error_limit)
        discrete_state.set_value(self._q_ref, q_next)
        return EventStatus.Succeeded()

    def _calc_desired_state(self, context, output):
        q_ref = context.get_discrete_state(self._q_ref).get_value()
        q_dot = self._q_dot(context, q_ref[2])
        output.SetFromVector(np.concatenate([q_ref + self._time_step * q_dot, q_dot]))

    def _calc_body_velocity(self, context, output):
        output.SetFromVector(np.array(self._velocity(context)))
