"""Pushing-point velocities (5) and pusher commands (62)-(67), against hand-computed values."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pushviz_drake.core.angles import rotate
from pushviz_drake.core.pusher_kinematics import (
    finger_tip_velocities,
    heading_error,
    pushing_point_velocities,
    tip_tracking_velocity,
    tip_velocity,
    unicycle_commands,
)

SPEED_TOL = 1e-12
ANGLE_TOL = 1e-12


def test_pushing_point_velocities_by_hand():
    v_L, v_R = pushing_point_velocities(2.0, 0.5, r_L=(-0.3, -0.2), r_R=(0.3, -0.2))
    assert np.allclose(v_L, [0.1, 2.0 - 0.15], atol=SPEED_TOL)  # [-r_Ly w, v + r_Lx w]
    assert np.allclose(v_R, [0.1, 2.0 + 0.15], atol=SPEED_TOL)


@given(st.floats(-10, 10), st.floats(-3, 3), st.tuples(st.floats(-1, 1), st.floats(-1, 1)))
def test_pushing_point_velocity_is_rigid_body_velocity(v, omega, r):
    """(5) equals G_dot + w x r of (2) with G_dot = v y, y = [0, 1, 0]."""
    v_L, _ = pushing_point_velocities(v, omega, r_L=r, r_R=(0.0, 0.0))
    expected = np.array([0.0, v, 0.0]) + np.cross([0.0, 0.0, omega], [r[0], r[1], 0.0])
    assert np.allclose(v_L, expected[:2], atol=1e-12)


def test_heading_error_sign_turns_towards_target():
    # Robot at the origin heading +x, target up-left of the heading at 45 deg.
    err = heading_error([0.0, 0.0], 0.0, [1.0, 1.0])
    assert abs(err - math.radians(-45.0)) < ANGLE_TOL
    k_omega = 2.0
    assert -k_omega * err > 0.0  # (64) turns left (CCW), towards the target
    # Heading given as a vector gives the same.
    assert abs(heading_error([0.0, 0.0], [3.0, 0.0], [1.0, 1.0]) - err) < ANGLE_TOL


def test_heading_error_target_behind_is_plus_pi():
    assert abs(heading_error([1.0, 1.0], math.pi / 2, [1.0, -5.0]) - math.pi) < ANGLE_TOL
    assert abs(heading_error([0.0, 0.0], math.pi, [1.0, 0.0]) - math.pi) < ANGLE_TOL


def test_heading_error_closed_loop_converges():
    """Integrating omega = -k alpha for a robot turning on the spot aligns it with the target."""
    heading, dt = 2.5, 0.05
    for _ in range(400):
        heading += -2.0 * heading_error([0.0, 0.0], heading, [0.0, -1.0]) * dt
    assert abs(heading_error([0.0, 0.0], heading, [0.0, -1.0])) < 1e-6


def test_unicycle_commands_by_hand():
    v_L, w_L, v_R, w_R = unicycle_commands(
        10.0, 0.2, r_left_x=-30.0, r_right_x=25.0, alpha_left=0.1, alpha_right=-0.05, k_omega=2.0
    )
    assert abs(v_L - 4.0) < SPEED_TOL  # 10 - 30 * 0.2 (62)
    assert abs(v_R - 15.0) < SPEED_TOL  # 10 + 25 * 0.2 (63)
    assert abs(w_L + 0.2) < SPEED_TOL and abs(w_R - 0.1) < SPEED_TOL  # (64)
    # (62)-(63) are the y components of (5).
    pv_L, pv_R = pushing_point_velocities(10.0, 0.2, r_L=(-30.0, -5.0), r_R=(25.0, -5.0))
    assert abs(pv_L[1] - v_L) < SPEED_TOL and abs(pv_R[1] - v_R) < SPEED_TOL
    # Equal r_y: the lateral components are equal and are what a unicycle cannot produce.
    assert abs(pv_L[0] - pv_R[0]) < SPEED_TOL
    with pytest.raises(ValueError):
        unicycle_commands(
            1.0, 0.0, r_left_x=-1, r_right_x=1, alpha_left=0, alpha_right=0, k_omega=0.0
        )


def test_tip_tracking_velocity_by_hand():
    x_axis = np.array([1.0, 0.0])
    e = np.array([0.1, 0.3])  # tip -> point: 0.1 along x (corrected), 0.3 along y (ignored)
    v_T = tip_tracking_velocity(e, x_axis, [1.0, 0.0], [0.0, 1.0], k_e=2.0)
    assert np.allclose(v_T, [0.2, 0.0], atol=SPEED_TOL)
    # Tip frame rotated by 90 deg: x_F = +y, y_F = -x.
    v_T = tip_tracking_velocity(e, x_axis, [0.0, 1.0], [-1.0, 0.0], k_e=2.0)
    assert np.allclose(v_T, [0.0, -0.2], atol=SPEED_TOL)
    with pytest.raises(ValueError):
        tip_tracking_velocity(e, x_axis, [1.0, 0.0], [0.0, 1.0], k_e=0.0)


def test_tip_tracking_reduces_lateral_error():
    """Integrating (65) in the tip frame makes the lateral error decay exponentially."""
    point = np.array([0.3, 0.5])
    tip = np.array([-0.2, 0.1])
    x_axis = rotate(np.array([1.0, 0.0]), 0.4)
    x_F, y_F = rotate(np.array([1.0, 0.0]), -1.0), rotate(np.array([0.0, 1.0]), -1.0)
    e0 = (point - tip) @ x_axis
    dt, k_e = 0.01, 3.0
    for _ in range(100):  # 1 s
        c = tip_tracking_velocity(point - tip, x_axis, x_F, y_F, k_e=k_e)
        tip = tip + dt * (c[0] * x_F + c[1] * y_F)
    e1 = (point - tip) @ x_axis
    assert abs(e1 / e0 - (1 - k_e * dt) ** 100) < 1e-12


def test_tip_velocity_by_hand():
    x_F, y_F = np.array([0.0, 1.0]), np.array([-1.0, 0.0])
    v = tip_velocity([2.0, 3.0], [0.5, -0.25], x_F, y_F)
    assert np.allclose(v, [3.0 + 0.5, -2.0 - 0.25], atol=SPEED_TOL)


def test_finger_tip_velocities_by_hand():
    """(5) then (65)-(67) for two tips, worked out on paper.

    y_O = +y, so x (the object's lateral axis) = +x. v = 0.02, omega = 0.1, lever arms
    r_L = (-0.15, 0), r_R = (0.15, 0): (5) gives v_L = (0, 0.02 - 0.015) = (0, 0.005) and
    v_R = (0, 0.035). The left tip is 1 cm left of its contact position: e = (0.01, 0), so (65)
    with k_e = 2 asks for (0.02, 0); its tool axes are x_F = +y, y_F = -x, so (66) is
    [0.005, 0] + [0, -0.02]. The right tip is 1 cm behind its contact position (no lateral
    error, nothing to track) with x_F = +x, y_F = +y: (67) is [0, 0.035].
    """
    v_FL, v_FR = finger_tip_velocities(
        0.02,
        0.1,
        y_O=[0.0, 1.0],
        r_L=[-0.15, 0.0],
        r_R=[0.15, 0.0],
        tips=[[-0.16, -0.22], [0.15, -0.23]],
        contacts=[[-0.15, -0.22], [0.15, -0.22]],
        tip_axes=[([0.0, 1.0], [-1.0, 0.0]), ([1.0, 0.0], [0.0, 1.0])],
        k_e=2.0,
    )
    assert np.allclose(v_FL, [0.005, -0.02], atol=SPEED_TOL)
    assert np.allclose(v_FR, [0.0, 0.035], atol=SPEED_TOL)
