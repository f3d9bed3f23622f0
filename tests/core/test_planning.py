"""Manoeuvre plans (core.planning): legs of pushing one face or the opposite one, found with
OMPL's Reeds-Shepp space, inside the workspace with the pushers' room."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushviz_drake.core.planning import (
    NoPlanError,
    PlanSettings,
    final_approach,
    make_checker,
    motion_signs,
    plan_manoeuvre,
    plane_polygon,
    push_axes,
    pusher_strip,
    rigid_pose,
)
from pushviz_drake.core.unicycle import pose_matrix

BOX = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
TABLE = np.array([[-1.0, -0.75], [1.0, -0.75], [1.0, 0.75], [-1.0, 0.75]])
#: Turning radius of G by push direction: 0.55 m along the short axis, 0.95 m along the long.
RADIUS = {0: 0.95, 1: 0.55}
SETTINGS = PlanSettings(room=0.15)
#: How near (m, rad) a plan's last pose must be to the goal.
GOAL_TOL, GOAL_YAW_TOL = 1e-6, 1e-6


def _radius(y):
    return RADIUS[int(abs(y[1]) > 0.5)]


AXES = push_axes(BOX, _radius)


def _in_frame_of(start, pose, polygon=None):
    """``pose`` (and ``polygon``) in the frame of the object at ``start`` (the plan frame)."""
    X = np.linalg.inv(pose_matrix(start)) @ pose_matrix(pose)
    rel = np.array([X[0, 2], X[1, 2], math.atan2(X[1, 0], X[0, 0])])
    if polygon is None:
        return rel
    P = np.linalg.inv(pose_matrix(start)) @ np.column_stack([polygon, np.ones(len(polygon))]).T
    return rel, P[:2].T.copy()


def _plan(start, target):
    goal, workspace = _in_frame_of(start, target, TABLE)
    return plan_manoeuvre(goal, BOX, workspace, AXES, SETTINGS), goal, workspace


def test_a_box_has_two_axes_each_pushed_from_both_faces():
    assert len(AXES) == 2
    assert all(axis.reversible for axis in AXES)
    assert [axis.radius for axis in AXES] == [0.55, 0.95]  # the agile axis first
    assert abs(AXES[0].y[1]) == pytest.approx(1.0)  # pushing the long (0.8 m) face


def test_a_triangle_is_pushed_forwards_only():
    triangle = np.array([[0.0, 0.0], [0.3, 0.0], [0.15, 0.25]])
    axes = push_axes(triangle - triangle.mean(axis=0), lambda y: 0.5)
    assert len(axes) == 3 and not any(axis.reversible for axis in axes)


def test_rigid_pose_recovers_the_relative_pose_through_any_camera_homography():
    # An arbitrary plane-to-image homography (perspective): the relative pose is exact.
    K = np.array([[700.0, 12.0, 640.0], [-30.0, 650.0, -480.0], [1e-4, 3e-4, 1.0]])
    a, b = (0.1, -0.2, 0.3), (0.5, 0.1, -2.0)
    rel = rigid_pose(K @ pose_matrix(a), K @ pose_matrix(b))
    assert np.allclose(rel, _in_frame_of(a, b), atol=1e-9)


def test_plane_polygon_maps_the_image_workspace_into_the_object_frame():
    K = np.array([[500.0, 0.0, 100.0], [0.0, 500.0, -50.0], [0.0, 0.0, 1.0]])
    start = (0.2, 0.1, 0.5)
    image = (K @ np.column_stack([TABLE, np.ones(4)]).T).T[:, :2]
    mapped = plane_polygon(K @ pose_matrix(start), image)
    assert np.allclose(mapped, _in_frame_of(start, (0, 0, 0), TABLE)[1], atol=1e-9)


def test_a_target_straight_ahead_is_one_forward_leg():
    plan, goal, _ = _plan((-0.3, 0.0, 0.0), (0.3, 0.0, 0.0))
    # +x in the world is -y of... the box at yaw 0 pushes along its short axis (world y); a
    # target 0.6 m along the long axis is reached by pushing a short face.
    assert len(plan.legs) == 1 and plan.direct
    assert np.allclose(plan.legs[-1].goal, goal, atol=GOAL_TOL)
    assert plan.legs[0].length == pytest.approx(0.6, abs=0.02)


def test_a_target_behind_needs_no_turn_only_the_opposite_face():
    # The target 0.4 m behind the object along its agile axis: one leg pushing the far face.
    plan, goal, _ = _plan((0.0, 0.1, 0.0), (0.0, -0.3, 0.0))
    assert len(plan.legs) == 1 and plan.face_switches == 0
    y = plan.legs[0].direction(plan.axes)
    assert y == pytest.approx([0.0, -1.0], abs=1e-9)  # pushing the +y face towards -y
    assert plan.legs[0].length == pytest.approx(0.4, abs=0.02)


def test_a_quarter_turn_in_place_switches_faces_and_stays_on_the_table():
    plan, goal, workspace = _plan((0.0, 0.0, 0.0), (0.0, 0.0, math.pi / 2))
    assert plan.face_switches >= 1
    assert np.allclose(plan.legs[-1].goal[:2], goal[:2], atol=GOAL_TOL)
    assert abs(math.remainder(plan.legs[-1].goal[2] - goal[2], 2 * math.pi)) < GOAL_YAW_TOL
    checker = make_checker(BOX, workspace, SETTINGS.room, np.zeros(3), goal)
    for leg in plan.legs:
        assert np.max(checker.violations(leg.poses)) <= 1e-9  # the box never leaves it
    assert plan.planning_time < 5.0


#: Of the random central draws below, at least this many have a plan (measured: 7 of 12).
MIN_PLANNED = 6


def test_random_plans_keep_the_box_and_the_pushers_room_inside():
    planned = 0
    for seed in range(12):
        rng = np.random.default_rng(seed)
        start = (rng.uniform(-0.3, 0.3), rng.uniform(-0.15, 0.15), rng.uniform(-math.pi, math.pi))
        target = (rng.uniform(-0.3, 0.3), rng.uniform(-0.15, 0.15),
                  rng.uniform(-math.pi, math.pi))
        try:
            plan, goal, workspace = _plan(start, target)
        except NoPlanError:
            continue
        planned += 1
        checker = make_checker(BOX, workspace, SETTINGS.room, np.zeros(3), goal)
        poses = np.vstack([leg.poses for leg in plan.legs])
        assert np.max(checker.violations(poses)) <= 1e-9
        for leg in plan.legs:  # one direction of motion per leg
            signs = motion_signs(leg.poses, plan.axes[leg.axis])
            assert np.mean(signs[:-1] == (1 if leg.forward else -1)) > 0.9
        assert np.allclose(plan.legs[-1].goal[:2], goal[:2], atol=GOAL_TOL)
    assert planned >= MIN_PLANNED


def test_the_last_leg_ends_in_a_straight_push_onto_the_target():
    approach = final_approach(np.array([0.2, 0.1, 0.5]), AXES[0], 1, 0.3)
    assert np.allclose(approach[-1], [0.2, 0.1, 0.5])
    assert np.allclose(approach[:, 2], 0.5)
    assert math.hypot(*(approach[-1, :2] - approach[0, :2])) == pytest.approx(0.3)
    # Along the axis's +y turned by the target's yaw: G moves that way onto the target.
    y = np.array([-math.sin(0.5), math.cos(0.5)]) * np.sign(AXES[0].y[1])
    assert np.allclose((approach[-1, :2] - approach[0, :2]) / 0.3, y)


#: Pushing points on the long faces (x = -+0.25 m, the face at y = -+0.2 m), pushers of
#: 0.065 m radius: where they stand.
POINTS = {1: ((-0.25, -0.2), (0.25, -0.2)), -1: ((0.25, 0.2), (-0.25, 0.2))}
PUSHER_RADIUS = 0.065


def test_the_pushers_strip_spans_their_discs_and_the_room_behind_the_face():
    strip = pusher_strip(POINTS[1], np.array([0.0, 1.0]), PUSHER_RADIUS, SETTINGS.room)
    assert strip[:, 0].min() == pytest.approx(-0.315) and strip[:, 0].max() == pytest.approx(0.315)
    assert strip[:, 1].max() == pytest.approx(-0.2)  # the face itself
    assert strip[:, 1].min() == pytest.approx(-0.2 - SETTINGS.room)


def test_a_corner_near_the_edge_leaves_the_face_beside_it_pushable():
    # The box turned 20 deg, its (0.4, -0.2) corner 2 cm inside the table's right edge: the
    # whole long face's strip would cross the edge, the pushers' own span stays 6 cm in.
    yaw = math.radians(20.0)
    corner = np.array([0.4 * math.cos(yaw) + 0.2 * math.sin(yaw),
                       0.4 * math.sin(yaw) - 0.2 * math.cos(yaw)])
    start = (1.0 - 0.02 - corner[0], 0.0, yaw)
    workspace = _in_frame_of(start, (0.0, 0.0, 0.0), TABLE)[1]
    staged = push_axes(BOX, _radius, lambda n: pusher_strip(
        POINTS[1 if n[1] > 0 else -1], n, PUSHER_RADIUS, SETTINGS.room))
    # 0.3 m along the box's +y, pushed on its -y face (the one with the corner).
    push = np.column_stack([np.zeros(30), np.linspace(0.0, 0.3, 30), np.zeros(30)])
    checker = make_checker(BOX, workspace, SETTINGS.room, np.zeros(3), push[-1])
    assert not checker.path_valid(push, AXES[0])  # the whole face's strip: beyond the edge
    assert checker.path_valid(push, staged[0])


def test_a_target_off_the_table_has_no_plan():
    with pytest.raises(NoPlanError, match="target"):
        plan_manoeuvre(np.array([3.0, 0.0, 0.0]), BOX, TABLE, AXES, SETTINGS)


def test_a_table_too_small_to_turn_on_has_no_plan():
    tight = np.array([[-0.6, -0.4], [0.6, -0.4], [0.6, 0.4], [-0.6, 0.4]])
    with pytest.raises(NoPlanError):
        plan_manoeuvre(np.array([0.0, 0.0, math.pi / 2]), BOX, tight, AXES, SETTINGS)


def test_a_half_turn_on_the_spot_is_beyond_one_face_at_a_time():
    # Turning the 0.8 x 0.4 m box by 180 deg where it stands needs more than the 2 x 1.5 m
    # table gives a car of 0.55 m turning radius with 0.15 m of pushers around it; moved
    # 0.3 m along its long axis on the way, it fits (the plan has several face switches).
    with pytest.raises(NoPlanError):
        _plan((0.0, 0.0, 0.0), (0.0, 0.0, math.pi))
    plan, _, _ = _plan((0.0, 0.0, 0.0), (0.3, 0.0, math.pi))
    assert plan.face_switches >= 2
