"""The approach planning: paths around the object, pusher assignment, retreat."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushviz_drake.core.approach import (
    ESCAPE_CONE,
    WAYPOINT_TOLERANCE,
    Phase,
    _path_via_corners,
    approach_command,
    approach_targets,
    assign_pushers,
    escape_command,
    path_length,
    plan_path_around,
    retreat_command,
    standoff_within,
    step_out_point,
)
from pushviz_drake.core.polygon import (
    edge_distances,
    inflate_polygon,
    point_in_polygon,
    segment_hits_polygon,
)

BOX = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
RADIUS = 0.065
OBSTACLE = inflate_polygon(BOX, RADIUS + 0.03)


def test_the_path_around_never_crosses_the_object():
    start, goal = np.array([-0.6, 0.0]), np.array([0.6, 0.0])
    path = plan_path_around(start, goal, OBSTACLE)
    points = [start, *path]
    assert np.allclose(path[-1], goal)
    for a, b in zip(points[:-1], points[1:], strict=True):
        assert not segment_hits_polygon(a, b, OBSTACLE)
    # Around the short side: two corners of the grown box, then the goal.
    expected = 2 * np.hypot(0.6 - 0.495 - 0.02, 0.295 + 0.02) + 2 * (0.495 + 0.02)
    assert path_length(start, goal, OBSTACLE) == pytest.approx(expected, rel=0.05)


def test_a_clear_line_is_the_path():
    start, goal = np.array([-0.6, 0.5]), np.array([0.6, 0.5])
    assert path_length(start, goal, OBSTACLE) == pytest.approx(1.2)


def test_the_pusher_in_front_takes_the_far_target():
    # Both pushers behind the -x face; the targets lie along the +y face. Pusher 0, nearer the
    # +y corner, leads along that side, so it must take the far target (x = +0.27), or it
    # parks in front of the other one at the near target.
    positions = np.array([[-0.51, 0.10], [-0.53, -0.16]])
    far, near = np.array([0.27, 0.385]), np.array([-0.27, 0.385])
    assert assign_pushers(positions, (far, near), OBSTACLE) == (0, 1)
    assert assign_pushers(positions, (near, far), OBSTACLE) == (1, 0)


def test_a_pusher_parked_on_the_others_way_in_trades_targets():
    # Both behind the -x face (x = -0.495 with the growth): pusher 1 has reached its standoff
    # at y = -0.12, pusher 0 stands 0.13 m below it on the same line, bound for y = +0.12 past
    # it, and waits there for good (must_yield). Traded, the longer way is 0.24 m instead of
    # 0.37 m: the pairing in use gives way. Not for a gain under REPAIR_GAIN.
    positions = np.array([[-0.58, -0.25], [-0.585, -0.119]])
    targets = (np.array([-0.585, 0.119]), np.array([-0.585, -0.119]))
    assert assign_pushers(positions, targets, OBSTACLE, current=(0, 1)) == (1, 0)
    # Side by side, each 0.02 m off the middle, 0.115 m behind: crossed, the longer way is
    # 0.18 m; straight, 0.15 m.
    closer = np.array([[-0.7, -0.02], [-0.7, 0.02]])
    assert assign_pushers(closer, targets, OBSTACLE) == (1, 0)
    assert assign_pushers(closer, targets, OBSTACLE, current=(0, 1)) == (0, 1)
    assert assign_pushers(closer, targets, OBSTACLE, current=(1, 0)) == (1, 0)


def test_separate_sides_keep_the_direct_pairing():
    positions = np.array([[-0.2, 0.5], [-0.2, -0.5]])
    targets = (np.array([0.1, 0.385]), np.array([0.1, -0.385]))
    assert assign_pushers(positions, targets, OBSTACLE) == (0, 1)


def test_retreat_backs_out_of_the_grown_object_and_then_stops():
    touching = np.array([-0.4 - RADIUS, 0.1])
    assert point_in_polygon(touching, OBSTACLE)
    facing_the_object = np.array([1.0, 0.0])
    v, omega, done = retreat_command(touching, facing_the_object, OBSTACLE, max_speed=0.1)
    assert (v, omega, done) == (-0.1, 0.0, False)
    # A pusher that has turned its back to the object drives forwards to get away.
    v, _, _ = retreat_command(touching, -facing_the_object, OBSTACLE, max_speed=0.1)
    assert v == 0.1
    # A robot that was turning the object (heading along the face) turns on the spot before
    # it drives out, rather than drag the object along the face.
    v, omega, done = retreat_command(touching, np.array([0.0, 1.0]), OBSTACLE, max_speed=0.1)
    assert v == 0.0 and omega != 0.0 and not done
    clear = np.array([-0.4 - RADIUS - 0.03 - 0.03, 0.1])
    assert retreat_command(clear, facing_the_object, OBSTACLE, max_speed=0.1) == (0.0, 0.0, True)


def test_edge_distances_of_a_point_beside_and_beyond_the_box():
    d = edge_distances(BOX, np.array([-0.5, 0.3]))
    # Edges: bottom, right, top, left (CCW). The point is 0.1 left of and 0.1 above the box.
    assert d == pytest.approx([np.hypot(0.1, 0.5), np.hypot(0.9, 0.1), 0.1414213562, 0.1414213562])
    assert edge_distances(BOX, np.array([0.0, 0.0])) == pytest.approx([0.2, 0.4, 0.2, 0.4])


def test_escape_leaves_the_grown_footprint_through_the_nearest_edge():
    grown = inflate_polygon(BOX, 0.1)
    inside = np.array([0.1, 0.27])  # 3 cm off the top face, inside the grown footprint
    # Facing out: forwards; facing the box: backwards; sideways: turn towards the way out.
    assert escape_command(inside, np.array([0.0, 1.0]), grown, max_speed=0.1) == (0.1, 0.0)
    assert escape_command(inside, np.array([0.0, -1.0]), grown, max_speed=0.1) == (-0.1, 0.0)
    v, omega = escape_command(inside, np.array([1.0, 0.2]), grown, max_speed=0.1)
    assert v == 0.0 and omega > 0.0  # turn left, towards +y
    edge = np.array([math.cos(ESCAPE_CONE + 0.05), math.sin(ESCAPE_CONE + 0.05)])
    assert escape_command(inside, edge, grown, max_speed=0.1)[0] == 0.0


def test_travel_from_inside_the_grown_footprint_escapes_before_planning():
    grown = inflate_polygon(BOX, 0.1)
    targets = approach_targets(np.array([0.0, -0.2]), np.array([0.0, 1.0]), np.array([0.0, 1.0]),
                               radius=0.065, standoff=0.12)
    command = approach_command(
        Phase.TRAVEL, position=np.array([0.1, 0.27]), heading=np.array([0.0, 1.0]),
        targets=targets, obstacle=grown, max_speed=0.1)
    assert command == (0.1, 0.0, False, False)  # straight out, away from the box


def test_a_start_right_beside_the_object_first_steps_straight_out():
    # 1 cm outside the obstacle at the middle of its left end, goal behind the object: the
    # first waypoint is straight out (-x), beyond the corner waypoints; the rest goes round.
    start = np.array([OBSTACLE[:, 0].min() - 0.01, 0.0])
    goal = np.array([0.0, -0.5])
    path = plan_path_around(start, goal, OBSTACLE)
    first = path[0]
    assert first[1] == pytest.approx(0.0, abs=1e-12)
    assert first[0] < OBSTACLE[:, 0].min() - 0.02  # beyond the 2 cm waypoint margin
    points = [start, *path]
    for a, b in zip(points[:-1], points[1:], strict=True):
        assert not segment_hits_polygon(a, b, OBSTACLE)
    np.testing.assert_allclose(path[-1], goal)


def test_a_pusher_at_a_corner_waypoint_is_sent_on_the_same_way_whatever_the_noise():
    """A pusher that reached a corner waypoint sits on the waypoint polygon: a millimetre in
    or out (measurement noise) must not change where it is sent next (it used to alternate
    between a 1 cm step out and the next corner, turning on the spot for ever)."""
    corners = inflate_polygon(OBSTACLE, 0.02)
    corner = corners[np.argmax(corners[:, 0] - corners[:, 1])]  # bottom right (+x, -y)
    goal = np.array([0.3, 0.45])  # behind the object: round the right end
    nexts = []
    for dx in (-0.001, 0.0, 0.001):
        for dy in (-0.001, 0.0, 0.001):
            start = corner + np.array([-0.006 + dx, dy])  # just inside the bottom edge
            nexts.append(plan_path_around(start, goal, OBSTACLE)[0])
    np.testing.assert_allclose(nexts, [nexts[0]] * len(nexts))
    assert nexts[0][1] > corner[1] + 0.1  # on to the next corner, not 1 cm out


def test_a_pusher_sent_out_keeps_stepping_out_until_it_has_left_the_waypoint_polygon():
    """Hysteresis at the tolerance band's inner edge. A pusher at the bottom left corner
    waypoint, just over WAYPOINT_TOLERANCE inside the bottom edge, on its way up the left
    side: sent out (down) once, it must go on out, not be sent up the side as soon as noise
    puts it back within the band (it turned on the spot between the two for ever)."""
    corners = inflate_polygon(OBSTACLE, 0.02)
    corner = corners[np.argmin(corners[:, 0] + corners[:, 1])]  # bottom left (-x, -y)
    goal = np.array([-0.3, 0.45])  # behind the object, round its left end
    heading = np.array([0.0, -1.0])  # facing down: the way out through the bottom edge
    targets = approach_targets(goal, np.array([0.0, -1.0]), np.array([0.0, -1.0]),
                               radius=0.0, standoff=0.0)

    def command(depth: float, stepping_out: bool):
        position = corner + np.array([0.008, depth])  # 8 mm in from the left edge
        return approach_command(
            Phase.TRAVEL, position=position, heading=heading, targets=targets,
            obstacle=OBSTACLE, max_speed=0.1,
            stepping_out=stepping_out)

    v, omega, arrived, stepping = command(WAYPOINT_TOLERANCE + 0.0002, False)
    assert stepping and v > 0.0 and omega == pytest.approx(0.0, abs=1e-9)  # out, straight on
    for depth in (WAYPOINT_TOLERANCE - 0.0002, 0.002, 0.0002):  # noise, then on its way out
        v, omega, arrived, stepping = command(depth, True)
        assert stepping and v > 0.0 and omega == pytest.approx(0.0, abs=1e-9)
    # Out of the polygon: on to the next corner up the side (a turn on the spot first).
    v, omega, arrived, stepping = command(-0.0002, True)
    assert not stepping and v == 0.0 and abs(omega) > 0.0
    # Not sent out before, the same start within the band goes up the side.
    assert command(WAYPOINT_TOLERANCE - 0.0002, False)[3] is False
    start = corner + np.array([0.008, WAYPOINT_TOLERANCE - 0.0002])
    assert step_out_point(start, goal, OBSTACLE) is None
    assert step_out_point(start, goal, OBSTACLE, stepping_out=True)[1] < corners[:, 1].min()


def test_a_standoff_beyond_the_workspace_edge_comes_in_no_nearer_than_the_shortest():
    # Pushing the face y = -0.2 of a box along +y: the contact 0.065 m out, the standoff
    # 0.12 m behind that, at y = -0.385; the workspace's edge at y = -0.33.
    targets = approach_targets(np.array([0.1, -0.2]), np.array([0.0, 1.0]),
                               np.array([0.0, 1.0]), radius=0.065, standoff=0.12)
    region = np.array([[-1.0, -0.33], [1.0, -0.33], [1.0, 1.0], [-1.0, 1.0]])
    inside = standoff_within(targets, region, shortest=0.06)
    assert inside.standoff == pytest.approx([0.1, -0.33])  # on the edge: 0.065 m behind
    assert inside.contact == pytest.approx(targets.contact)
    tight = np.array([[-1.0, -0.28], [1.0, -0.28], [1.0, 1.0], [-1.0, 1.0]])
    assert standoff_within(targets, tight, shortest=0.06).standoff == pytest.approx(
        [0.1, -0.265 - 0.06])  # no room even there: the shortest standoff
    roomy = np.array([[-1.0, -0.5], [1.0, -0.5], [1.0, 1.0], [-1.0, 1.0]])
    assert standoff_within(targets, roomy, shortest=0.06) is targets
    # The whole robot inside (its radius in from the edge): 0.065 m farther in, so shortest.
    assert standoff_within(targets, region, shortest=0.06, margin=0.065).standoff == \
        pytest.approx([0.1, -0.265 - 0.06])


def test_the_way_round_keeps_the_pusher_in_view_where_the_other_side_allows():
    # From above the box to below it: the shorter way passes its right-hand corners, which
    # lie beyond the workspace's right edge (x = 0.5); the way round the left stays inside.
    obstacle = inflate_polygon(np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]]),
                               0.095)
    start, goal = np.array([0.3, 0.45]), np.array([0.3, -0.45])
    free = _path_via_corners(start, goal, obstacle, waypoint_margin=0.02)
    assert max(p[0] for p in free) > 0.5
    region = np.array([[-1.0, -1.0], [0.5, -1.0], [0.5, 1.0], [-1.0, 1.0]])
    kept = _path_via_corners(start, goal, obstacle, waypoint_margin=0.02, region=region,
                             margin=0.065)
    assert max(p[0] for p in kept[:-1]) < 0.5 - 0.065 and np.allclose(kept[-1], goal)
    # Boxed in on both sides: the shortest way, as without a workspace.
    narrow = np.array([[-0.45, -1.0], [0.45, -1.0], [0.45, 1.0], [-0.45, 1.0]])
    assert np.allclose(_path_via_corners(start, goal, obstacle, waypoint_margin=0.02,
                                         region=narrow, margin=0.065), free)
