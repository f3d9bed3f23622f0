"""The turn in place (core.turning): pushing points on opposite faces, the swept room, the turn
rate and each robot's command, against hand-worked cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushviz_drake.core.turning import (
    K_PIVOT,
    PIVOT_SPEED,
    TURN_CLEARANCE,
    TURN_EDGE_MARGIN,
    TURN_SPEED_FRACTION,
    pivot_velocity,
    turn_body,
    turn_command,
    turn_points,
    turn_pusher_command,
    turn_rate,
    turn_room_radius,
    turn_selection,
)
from pushviz_drake.core.unicycle import pose_matrix

BOX = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
RADIUS = 0.065


def _torque(point, normal) -> float:
    return float(point[0] * normal[1] - point[1] * normal[0])


@pytest.mark.parametrize("sense", [1, -1])
def test_a_box_turns_by_its_long_faces_at_opposite_ends(sense):
    points = turn_points(BOX, sense, pusher_radius=RADIUS)
    # The long faces (y = -0.2 pushed up, y = +0.2 pushed down), each point the margin in
    # from the end that gives the wanted sense of torque: x = +-(0.4 - margin).
    end = 0.4 - TURN_EDGE_MARGIN
    np.testing.assert_allclose(points.P1, [sense * end, -0.2], atol=1e-12)
    np.testing.assert_allclose(points.P2, [-sense * end, 0.2], atol=1e-12)
    np.testing.assert_allclose(points.n1, [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(points.n2, [0.0, -1.0], atol=1e-12)
    # Both pushes give the same torque: a couple (equal and opposite forces).
    assert _torque(points.P1, points.n1) == pytest.approx(sense * end)
    assert _torque(points.P2, points.n2) == pytest.approx(sense * end)


def test_a_hexagon_turns_and_a_triangle_cannot():
    angles = np.radians(np.arange(0, 360, 60))
    hexagon = 0.3 * np.column_stack([np.cos(angles), np.sin(angles)])
    points = turn_points(hexagon, 1, pusher_radius=RADIUS)
    assert points is not None
    assert float(points.n1 @ points.n2) == pytest.approx(-1.0)
    assert _torque(points.P1, points.n1) > 0 and _torque(points.P2, points.n2) > 0
    triangle = np.array([[0.0, 0.3], [-0.3, -0.2], [0.3, -0.2]])
    assert turn_points(triangle, 1, pusher_radius=RADIUS) is None
    assert turn_room_radius(triangle, pusher_radius=RADIUS) == 0.0
    with pytest.raises(ValueError):
        turn_selection(np.eye(3), np.eye(3), triangle, 1, pusher_radius=RADIUS)


def test_the_room_of_a_turn_is_the_farther_of_the_corners_and_the_robots_centres():
    # The corners (0.4472 m from G) reach farther than the robots' centres at (0.32, -0.265)
    # (0.4155 m) ...
    assert turn_room_radius(BOX, pusher_radius=RADIUS) == pytest.approx(
        math.hypot(0.4, 0.2) + TURN_CLEARANCE)
    # ... but not than those of robots of 0.15 m radius.
    reach = math.hypot(0.4 - TURN_EDGE_MARGIN, 0.2 + 0.15)
    assert turn_room_radius(BOX, pusher_radius=0.15) == pytest.approx(reach + TURN_CLEARANCE)


def test_the_turn_rate_is_proportional_then_capped():
    assert turn_rate(0.1, max_rate=0.2, k_turn=1.0) == pytest.approx(0.1)
    assert turn_rate(2.0, max_rate=0.2, k_turn=1.0) == pytest.approx(0.2)
    assert turn_rate(-2.0, max_rate=0.2, k_turn=1.0) == pytest.approx(-0.2)


def test_the_turn_command_reads_the_yaw_error_from_the_homographies_alone():
    # Any homography of the plane (here a perspective one): the yaw error is the rigid part
    # of H^-1 H_goal, the goal turned 30 deg about G.
    H = np.array([[900.0, 40.0, 640.0], [-30.0, -850.0, 480.0], [0.05, 0.1, 1.0]])
    H_goal = H @ pose_matrix((0.0, 0.0, math.radians(30.0)))
    selection = turn_selection(H, H_goal, BOX, 1, pusher_radius=RADIUS)
    omega, error = turn_command(H, H_goal, selection, max_speed=0.1)
    assert error == pytest.approx(math.radians(30.0))
    lever = math.hypot(0.4 - TURN_EDGE_MARGIN, 0.2)
    assert omega == pytest.approx(TURN_SPEED_FRACTION * 0.1 / lever)  # capped


def test_a_robot_on_its_contact_drives_the_body_points_velocity():
    # Contact centre (0.3, -0.3), object turning CCW at 0.2 rad/s: the body point there moves
    # at 0.2 * (0.3, 0.3) = (0.06, 0.06) m/s; a robot heading that way drives at its speed and
    # turns with the object.
    contact = np.array([0.3, -0.3])
    heading = np.array([1.0, 1.0]) / math.sqrt(2.0)
    v, omega = turn_pusher_command(contact, heading, contact, np.array([0.0, 1.0]), 0.2,
                                   k_omega=2.0, max_speed=0.1, k_track=1.0)
    assert v == pytest.approx(0.06 * math.sqrt(2.0))
    assert omega == pytest.approx(0.2)


def test_a_robot_off_its_contact_steers_back_and_never_pulls_away_from_the_face():
    contact = np.array([0.3, -0.3])
    normal = np.array([0.0, 1.0])
    heading = np.array([0.0, 1.0])
    # 2 cm short of the face (a gap): driven into it at k_track times the gap beyond the
    # deadband.
    v, omega = turn_pusher_command(contact - [0.0, 0.02], heading, contact, normal, 0.0,
                                   k_omega=2.0, max_speed=0.1, k_track=1.0)
    assert v == pytest.approx(0.02 - 0.005)
    assert omega == pytest.approx(0.0)
    # 2 cm into the face (pressed): not pulled back.
    v, omega = turn_pusher_command(contact + [0.0, 0.02], heading, contact, normal, 0.0,
                                   k_omega=2.0, max_speed=0.1, k_track=1.0)
    assert (v, omega) == (0.0, 0.0)
    # 2 cm along the face to the left of its contact: turns right (towards it).
    _, omega = turn_pusher_command(contact - [0.02, 0.0], heading, contact, normal, 0.0,
                                   k_omega=2.0, max_speed=0.1, k_track=1.0)
    assert omega == pytest.approx(-2.0 * math.pi / 2.0)


def test_the_turn_body_is_the_corners_and_the_robots_centres_a_clearance_farther_out():
    body = turn_body(BOX, pusher_radius=RADIUS)
    # Four corners, and the robots' centres for either sense (four positions).
    assert body.shape == (8, 2)
    reach = np.linalg.norm(body, axis=1)
    corners, centres = reach[:4], reach[4:]
    assert corners == pytest.approx(math.hypot(0.4, 0.2) + TURN_CLEARANCE)
    assert centres == pytest.approx(math.hypot(0.4 - TURN_EDGE_MARGIN, 0.2 + RADIUS)
                                    + TURN_CLEARANCE)
    assert turn_room_radius(BOX, pusher_radius=RADIUS) == pytest.approx(reach.max())
    assert turn_body(np.array([[0.0, 0.3], [-0.3, -0.2], [0.3, -0.2]]),
                     pusher_radius=RADIUS).shape == (0, 2)


def test_the_pivot_velocity_takes_g_back_to_the_pivot_at_a_capped_speed():
    # G 1 cm along the object's x axis past the pivot, the object turned 40 deg in the image:
    # the velocity points back along -x of the object's own frame, k_pivot times the offset.
    H_goal = pose_matrix((0.5, 0.2, math.radians(40.0)))
    H = H_goal @ pose_matrix((0.01, 0.0, math.radians(-5.0)))
    velocity = pivot_velocity(H, H_goal)
    back = np.array([-math.cos(math.radians(5.0)), -math.sin(math.radians(5.0))])
    np.testing.assert_allclose(velocity, K_PIVOT * 0.01 * back, atol=1e-12)
    # 20 cm off: capped.
    far = pivot_velocity(H_goal @ pose_matrix((0.2, 0.0, 0.0)), H_goal)
    assert float(np.linalg.norm(far)) == pytest.approx(PIVOT_SPEED)


def test_the_pivot_velocity_speeds_up_the_robot_it_points_at_and_slows_the_other():
    # Both robots on their contacts (+-0.3, -+0.2 of the box), turning at 0.1 rad/s; G is to
    # be moved along +y: the robot pushing the face at y = -0.2 (inward normal +y) drives
    # faster into it, the one on the opposite face gives way.
    drift = np.array([0.0, 0.005])
    for contact, normal, sign in (((0.3, -0.265), (0.0, 1.0), 1.0),
                                  ((-0.3, 0.265), (0.0, -1.0), -1.0)):
        contact, normal = np.array(contact), np.array(normal)
        heading = normal
        plain, _ = turn_pusher_command(contact, heading, contact, normal, 0.1, k_omega=2.0,
                                       max_speed=0.1)
        moved, _ = turn_pusher_command(contact, heading, contact, normal, 0.1, k_omega=2.0,
                                       max_speed=0.1, drift=drift)
        assert moved - plain == pytest.approx(sign * 0.005)
