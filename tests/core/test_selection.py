"""Choosing the motion direction and the pushing points from two images (select_task)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.polygon import face_normals
from pushviz_drake.core.selection import select_task, servo_geometry
from pushviz_drake.core.unicycle import pose_matrix

BOX = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
GAINS = Gains(k_rho=0.2, k_alpha=1.0, k_phi=0.4)
#: A top-down camera, 500 px per metre (the controller never sees this; it makes the images).
SCALE = np.diag([500.0, 500.0, 1.0])
KW = dict(gains=GAINS, mu=0.5, delta_gamma=math.radians(10.0), margin=math.radians(5.0))


def _homography(x, y, yaw_deg):
    return SCALE @ pose_matrix((x, y, math.radians(yaw_deg)))


def _select(start, target, directions):
    return select_task(
        _homography(*start), _homography(*target), BOX, directions=directions, **KW
    )


def test_face_normals_of_a_ccw_box_point_inwards():
    normals = face_normals(BOX)
    assert np.allclose(normals, [[0, 1], [-1, 0], [0, -1], [1, 0]])


@pytest.mark.parametrize(
    "target, expected",
    [
        ((0.4, 0.0, 0.0), (1.0, 0.0)),  # goal ahead of the short face: push it from behind
        ((-0.5, 0.7, 0.0), (0.0, 1.0)),  # goal to the side: push the long face
        ((-0.5, -0.7, 10.0), (0.0, -1.0)),
        ((-1.2, 0.1, -10.0), (-1.0, 0.0)),  # goal behind: push the other short face
    ],
)
def test_face_normal_mode_pushes_the_face_that_looks_at_the_goal(target, expected):
    selection = _select((-0.5, 0.0, 0.0), target, "face_normal")
    assert np.allclose(selection.y_O, expected, atol=1e-12)
    assert selection.feasible
    push = selection.push
    # Sec. 6.1: both points at the same depth along y, symmetric about G.
    assert push.r_L_y == pytest.approx(push.r_R_y, abs=1e-12)
    assert push.r_L_x == pytest.approx(-push.r_R_x, abs=1e-12)
    assert np.allclose(selection.normal_L, expected) and np.allclose(selection.normal_R, expected)


def test_optimal_mode_tilts_the_direction_and_face_normal_mode_does_not():
    start, target = (-0.5, 0.0, 20.0), (0.3, 0.1, 0.0)
    optimal = _select(start, target, "optimal")
    normal = _select(start, target, "face_normal")
    tilt = math.degrees(math.atan2(optimal.y_O[1], optimal.y_O[0]))
    assert 1.0 < abs(tilt) < math.degrees(math.atan(0.5))  # (57): 2.6 deg, inside the cone
    assert np.allclose(normal.y_O, (1.0, 0.0))
    # The optimum of (53) has the smaller Lyapunov value; the face normal meets (42) anyway.
    assert abs(optimal.state.alpha_bar - optimal.alpha_optimal) < 1e-9
    assert normal.feasible


def test_face_normal_pushes_use_the_robots_contact_midpoint_and_friction_turning_radius():
    radius = 0.065
    selection = select_task(
        _homography(-0.5, 0.0, 0.0),
        _homography(0.4, 0.0, 0.0),
        BOX,
        directions="face_normal",
        pusher_radius=radius,
        **KW,
    )
    # The -x face is pushed: the robots' centres touch it at x = -0.4 - radius.
    assert np.allclose(selection.reference, (-0.4 - radius, 0.0))
    arms = selection.lever_arms
    y_L = selection.push.P_L[1]
    assert arms.left_x == pytest.approx(-y_L) and arms.right_x == pytest.approx(y_L)
    # G lies 0.465 m ahead of that line; with mu = 0.5 the robots can turn the object no
    # tighter than 0.93 m without sliding along the face, well above |r| = 0.136 m.
    assert selection.sliding_radius == pytest.approx((0.4 + radius) / 0.5)
    assert arms.left == arms.right == pytest.approx(selection.sliding_radius)
    g = servo_geometry(_homography(-0.5, 0.0, 0.0), _homography(0.4, 0.0, 0.0), selection)
    # rho_bar is measured between the images of the reference point at both poses.
    assert g.state.rho_bar == pytest.approx(450.0)
    assert np.allclose(g.centre, 500.0 * np.array([-0.5 - 0.4 - radius, 0.0]))


def test_optimal_mode_keeps_g_as_reference_and_the_plain_lever_arms():
    selection = _select((-0.5, 0.0, 20.0), (0.3, 0.1, 0.0), "optimal")
    assert np.allclose(selection.reference, 0.0) and selection.sliding_radius == 0.0
    assert selection.lever_arms.left == pytest.approx(selection.push.r_left)


def test_reselection_near_the_goal_prefers_the_face_that_looks_at_it():
    # Beside the goal (the law's stall): the face whose normal points at the goal wins,
    # although rho_bar measured from its reference point is a few pixels larger.
    selection = _select((0.29, 0.167, 1.0), (0.3, 0.1, 0.0), "face_normal")
    assert np.allclose(selection.y_O, (0.0, -1.0))


def test_an_unknown_direction_mode_is_rejected():
    with pytest.raises(ValueError, match="directions"):
        _select((-0.5, 0.0, 0.0), (0.4, 0.0, 0.0), "sideways")
