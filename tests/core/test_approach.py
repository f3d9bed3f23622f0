"""The approach planning: paths around the object, pusher assignment, retreat."""

from __future__ import annotations

import numpy as np
import pytest

from pushviz_drake.core.approach import (
    assign_pushers,
    edge_distances,
    inflate_polygon,
    path_length,
    plan_path_around,
    point_in_polygon,
    retreat_command,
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
    clear = np.array([-0.4 - RADIUS - 0.03 - 0.03, 0.1])
    assert retreat_command(clear, facing_the_object, OBSTACLE, max_speed=0.1) == (0.0, 0.0, True)


def test_edge_distances_of_a_point_beside_and_beyond_the_box():
    d = edge_distances(BOX, np.array([-0.5, 0.3]))
    # Edges: bottom, right, top, left (CCW). The point is 0.1 left of and 0.1 above the box.
    assert d == pytest.approx([np.hypot(0.1, 0.5), np.hypot(0.9, 0.1), 0.1414213562, 0.1414213562])
    assert edge_distances(BOX, np.array([0.0, 0.0])) == pytest.approx([0.2, 0.4, 0.2, 0.4])
