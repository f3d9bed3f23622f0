"""The unicycle (7): exact arcs, forward Euler, and the stop protocol of simulate_unicycle."""

import math

import numpy as np
import pytest

from pushviz_drake.core.unicycle import simulate_unicycle, unicycle_arc

V, OMEGA = 0.1, 0.5  # m/s, rad/s
HEADING = 0.3  # rad: body angle of the motion direction


def _constant(k, pose):
    return V, OMEGA


def _circle_pose(t):
    """Closed form of (7) for constant (V, omega) from (0, 0, 0): a circle of radius V / omega."""
    R = V / OMEGA
    return np.array([
        R * (math.sin(HEADING + OMEGA * t) - math.sin(HEADING)),
        -R * (math.cos(HEADING + OMEGA * t) - math.cos(HEADING)),
        OMEGA * t,
    ])


def test_exact_integration_follows_the_circle_of_constant_commands():
    pose = simulate_unicycle((0.0, 0.0, 0.0), _constant, dt=0.1, steps=31, heading=HEADING)
    assert np.allclose(pose, _circle_pose(3.0), atol=1e-12)


def test_euler_integration_converges_to_the_circle_at_first_order():
    errors = []
    for dt in (0.01, 0.005):
        steps = round(3.0 / dt) + 1
        pose = simulate_unicycle(
            (0.0, 0.0, 0.0), _constant, dt=dt, steps=steps, heading=HEADING,
            integration="euler",
        )
        errors.append(float(np.linalg.norm(pose[:2] - _circle_pose(3.0)[:2])))
    assert errors[0] > 1e-5
    assert errors[1] == pytest.approx(errors[0] / 2, rel=0.05)


def test_stop_and_last_command_do_not_move_the_pose():
    calls = []

    def stop_at_3(k, pose):
        calls.append((k, pose.copy()))
        return None if k == 3 else (V, 0.0)

    pose = simulate_unicycle((1.0, 2.0, 0.0), stop_at_3, dt=1.0, steps=10)
    assert [k for k, _ in calls] == [0, 1, 2, 3]
    assert np.allclose(pose, calls[-1][1]) and pose[0] == pytest.approx(1.0 + 3 * V)
    calls.clear()
    pose = simulate_unicycle((0.0, 0.0, 0.0), stop_at_3, dt=1.0, steps=2)
    assert len(calls) == 2 and pose[0] == pytest.approx(V)  # moved once, not after the last


def test_exact_integration_wraps_yaw_and_euler_does_not():
    turn = lambda k, pose: (0.0, 1.0)  # noqa: E731
    exact = simulate_unicycle((0.0, 0.0, 3.0), turn, dt=0.5, steps=3)
    euler = simulate_unicycle((0.0, 0.0, 3.0), turn, dt=0.5, steps=3, integration="euler")
    assert euler[2] == pytest.approx(4.0)
    assert exact[2] == pytest.approx(4.0 - 2 * math.pi)


def test_arc_step_is_the_simulators_exact_step():
    """unicycle_arc, for loops that keep their own pose, is simulate_unicycle's exact step:
    one command from the same pose lands on the same floats (turning and straight)."""
    for V, omega in ((0.08, 0.3), (0.05, 0.0), (0.1, -2.0)):
        pose = simulate_unicycle(
            (0.2, -0.1, 3.1), lambda k, p, c=(V, omega): c, dt=0.1, steps=2, heading=0.4
        )
        assert unicycle_arc(0.2, -0.1, 3.1, V, omega, dt=0.1, heading=0.4) == tuple(pose)
