"""Plant-side physics emulation of a differential-drive robot's no-slip wheels.

This is *not* the controller: it stands for the robot's wheels and motor loop. The controller
side sends wheel angular speeds; this system turns them into the desired state of the pusher's
three PD-servoed planar joints (see :mod:`pushviz_drake.scene.pusher`).
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, MakeVectorVariable, cos, if_then_else, sin
from pydrake.symbolic import max as sym_max
from pydrake.symbolic import min as sym_min
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer, SymbolicVectorSystem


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


class DifferentialDriveServo(Diagram):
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
    lunge forward when released. The discrete state is [q_ref, started]: until the first
    update ``started`` is 0 and the measured pose stands for q_ref, so ``set_initial_state``
    on the plant is all a user needs.

    Modelling choice: lateral no-slip of the wheels is enforced by this servo (the desired
    lateral velocity is zero and the PD holds it, up to the effort limit), not by contact with
    the table; the pushers float above the table and have no wheels.

    Implementation: the update and outputs are one ``SymbolicVectorSystem`` (evaluated in C++,
    two orders of magnitude cheaper per plant step than a Python ``LeafSystem``; the servos
    were the largest cost of a projected-mode run) between a ``Multiplexer`` of the two inputs
    and a ``Demultiplexer`` of the two outputs.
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
        r, length, w_max, dt = map(float, (wheel_radius, axle_length, max_wheel_speed, time_step))
        limit = [float(e) for e in np.asarray(saturation_error, dtype=float).reshape(3)]
        x = MakeVectorVariable(4, "servo_state")  # [q_ref (3), started]
        u = MakeVectorVariable(8, "servo_input")  # [wheel speeds (2), robot state (6)]

        def clip(value, low, high):
            return sym_min(sym_max(value, low), high)

        left, right = (clip(u[i], -w_max, w_max) for i in (0, 1))
        v, omega = r * 0.5 * (right + left), r * (right - left) / length
        started = x[3] > 0.5
        q_ref = [if_then_else(started, x[i], u[2 + i]) for i in range(3)]
        q_dot = [v * cos(q_ref[2]), v * sin(q_ref[2]), omega]
        ahead = [q_ref[i] + dt * q_dot[i] for i in range(3)]
        # Anti-windup ("slip"): the reference never leads the body by more than saturates it.
        q_next = [u[2 + i] + clip(ahead[i] - u[2 + i], -limit[i], limit[i]) for i in range(3)]
        servo = SymbolicVectorSystem(
            state=x,
            input=u,
            dynamics=[*q_next, Expression(1.0)],
            output=[*ahead, *q_dot, v, omega],
            time_period=dt,
        )
        builder = DiagramBuilder()
        servo = builder.AddNamedSystem("unicycle_reference", servo)
        inputs = builder.AddNamedSystem("inputs", Multiplexer([2, 6]))
        outputs = builder.AddNamedSystem("outputs", Demultiplexer([6, 2]))
        builder.Connect(inputs.get_output_port(0), servo.get_input_port(0))
        builder.Connect(servo.get_output_port(0), outputs.get_input_port(0))
        builder.ExportInput(inputs.get_input_port(0), "wheel_speeds")
        builder.ExportInput(inputs.get_input_port(1), "robot_state")
        builder.ExportOutput(outputs.get_output_port(0), "desired_state")
        builder.ExportOutput(outputs.get_output_port(1), "body_velocity")
        builder.BuildInto(self)
