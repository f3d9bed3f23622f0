"""The auto planner and a slow turn response: after the object turned far less than commanded,
the servo is steered with a larger turning radius (core.manoeuvre, core.turn_response)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.manoeuvre import Manoeuvre, PlannerContext, auto_step, replan
from pushviz_drake.core.plan_follow import FollowSettings
from pushviz_drake.core.planning import PlanSettings
from pushviz_drake.core.selection import select_task
from pushviz_drake.core.turn_response import MAX_RADIUS_SCALE
from pushviz_drake.core.unicycle import pose_matrix

BOX = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
TABLE = np.array([[-1.0, -0.75], [1.0, -0.75], [1.0, 0.75], [-1.0, 0.75]])
#: A plane-to-image homography: 400 px per m, the image frame's y up.
K = np.array([[400.0, 0.0, 640.0], [0.0, 400.0, -480.0], [0.0, 0.0, 1.0]])
RADIUS = 0.6
CONTEXT = PlannerContext(
    footprint=BOX,
    workspace_px=(K @ np.column_stack([TABLE, np.ones(4)]).T).T[:, :2],
    radius_of=lambda y: RADIUS,
    plan_settings=PlanSettings(room=0.12),
    follow_settings=FollowSettings(),
)
SETTINGS = dict(gains=Gains(k_rho=0.2, k_alpha=1.0, k_phi=0.4), mu=0.5, delta_gamma=0.1,
                margin=0.1, directions="face_normal", pusher_radius=0.035)


def _select(H, H_goal, only):
    return select_task(H, H_goal, BOX, only=only, **SETTINGS)


def _stall(turn_response):
    H = K @ pose_matrix((-0.4, -0.2, 0.0))
    H_t = K @ pose_matrix((0.4, 0.25, math.radians(40.0)))
    m = replan(CONTEXT, Manoeuvre(), H, H_t, 0.0, counted=False)
    assert m.plan is not None and m.radius_scale == 1.0
    return auto_step(CONTEXT, _select, m, H, H_t, 30.0, stall=True, current_y=None,
                     homing_ready=False, max_replans=8, turn_response=turn_response)


@pytest.mark.parametrize("ratio", [None, 0.95, 0.6])
def test_an_object_that_follows_the_turn_is_replanned_as_planned(ratio):
    step = _stall(ratio)
    assert step.manoeuvre.radius_scale == 1.0
    assert all(axis.radius == RADIUS for axis in step.manoeuvre.plan.axes)


def test_an_object_that_turns_a_fifth_keeps_its_plan_and_the_largest_factor():
    m = _stall(0.2).manoeuvre
    assert m.radius_scale == MAX_RADIUS_SCALE
    # The plan keeps the planned radius (a larger one makes long detours that leave the
    # view); the servo's limit carries the factor.
    assert all(axis.radius == RADIUS for axis in m.plan.axes)


def test_the_servo_limit_follows_the_larger_radius():
    # The leg's selection bounds the servo's curvature through (44) by its sliding radius.
    for ratio, factor in ((None, 1.0), (0.2, MAX_RADIUS_SCALE)):
        step = _stall(ratio)
        assert step.action == "leg" and not step.selection.turn
        assert step.selection.sliding_radius == pytest.approx(factor * RADIUS)
