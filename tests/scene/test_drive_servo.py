"""DifferentialDriveServo on a bare Context, and the unicycle formula."""

import numpy as np
import pytest

from pushviz_drake.scene.drive_servo import DifferentialDriveServo, unicycle_velocity

R, L, W_MAX, DT = 0.021, 0.088, 23.8, 0.002
LIMIT = np.array([0.003, 0.003, 0.05])


def test_unicycle_velocity():
    v, omega = unicycle_velocity([2.0, 4.0], wheel_radius=R, axle_length=L, max_wheel_speed=W_MAX)
    assert v == pytest.approx(R * 3.0)
    assert omega == pytest.approx(R * 2.0 / L)
    v, omega = unicycle_velocity([100.0, -100.0], wheel_radius=R, axle_length=L,
                                 max_wheel_speed=W_MAX)
    assert v == pytest.approx(0.0)
    assert omega == pytest.approx(-2 * R * W_MAX / L)


def _servo_context(wheels, state):
    servo = DifferentialDriveServo(wheel_radius=R, axle_length=L, max_wheel_speed=W_MAX,
                                   time_step=DT, saturation_error=LIMIT)
    context = servo.CreateDefaultContext()
    servo.GetInputPort("wheel_speeds").FixValue(context, np.asarray(wheels, float))
    servo.GetInputPort("robot_state").FixValue(context, np.asarray(state, float))
    return servo, context


def test_desired_state_from_reference():
    yaw = 0.7
    state = [0.1, -0.2, yaw, 0, 0, 0]
    servo, context = _servo_context([3.0, 3.0], state)
    context.SetDiscreteState(np.array([*state[:3], 1.0]))  # q_ref = the pose, started
    desired = servo.GetOutputPort("desired_state").Eval(context)
    v = 3.0 * R
    q_dot = [v * np.cos(yaw), v * np.sin(yaw), 0.0]
    np.testing.assert_allclose(desired[3:], q_dot, atol=1e-15)
    np.testing.assert_allclose(desired[:3], np.array(state[:3]) + DT * np.array(q_dot))
    np.testing.assert_allclose(servo.GetOutputPort("body_velocity").Eval(context), [v, 0.0])


def test_before_the_first_update_the_measured_pose_is_the_reference():
    from pydrake.systems.analysis import Simulator

    state = [0.3, 0.4, -1.0, 0, 0, 0]
    servo, _ = _servo_context([2.0, 2.0], state)
    simulator = Simulator(servo)
    context = simulator.get_mutable_context()
    servo.GetInputPort("wheel_speeds").FixValue(context, np.array([2.0, 2.0]))
    servo.GetInputPort("robot_state").FixValue(context, np.asarray(state, float))
    simulator.Initialize()
    v = 2.0 * R
    step = DT * v * np.array([np.cos(-1.0), np.sin(-1.0), 0.0])
    desired = servo.GetOutputPort("desired_state").Eval(context)
    np.testing.assert_allclose(desired[:3], np.array(state[:3]) + step, atol=1e-15)
    simulator.AdvanceTo(DT)  # one update: q_ref = pose + one step, marked started
    np.testing.assert_allclose(
        context.get_discrete_state_vector().value(), [*(np.array(state[:3]) + step), 1.0],
        atol=1e-15,
    )


def test_saturated_wheels_give_the_unicycle_formula():
    wheels = [100.0, -30.0]
    servo, context = _servo_context(wheels, [0.0] * 6)
    expected = unicycle_velocity(wheels, wheel_radius=R, axle_length=L, max_wheel_speed=W_MAX)
    np.testing.assert_allclose(servo.GetOutputPort("body_velocity").Eval(context), expected,
                               atol=1e-15)


def test_reference_is_clamped_near_the_body():
    """A blocked robot: the reference integrates but never leads by more than the limit."""
    from pydrake.systems.analysis import Simulator

    servo, _ = _servo_context([20.0, 20.0], [0.0, 0.0, 0.0, 0, 0, 0])
    simulator = Simulator(servo)
    context = simulator.get_mutable_context()
    servo.GetInputPort("wheel_speeds").FixValue(context, np.array([20.0, 20.0]))
    servo.GetInputPort("robot_state").FixValue(context, np.zeros(6))
    simulator.AdvanceTo(0.2)  # free integration would lead by 20 R 0.2 = 84 mm
    np.testing.assert_allclose(context.get_discrete_state_vector().value(), [LIMIT[0], 0, 0, 1])
