"""Plans with a turn in place (core.turn_planning): where the single-face car cannot turn round,
one turn about G inside the workspace does, and every pose stays inside with its room."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pushviz_drake.core.angles import wrap_angle
from pushviz_drake.core.planning import (
    NoPlanError,
    PlanSettings,
    legs_cost,
    make_checker,
    outside_by,
    plan_manoeuvre,
    push_axes,
)
from pushviz_drake.core.turn_planning import (
    pivot_points,
    plan_with_turns,
    sweep_clear,
    turn_fits,
)
from pushviz_drake.core.turning import turn_body, turn_room_radius

BOX = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
#: A table 1.8 x 1.4 m: too small for the single-face car to turn the box round.
TABLE = np.array([[-0.9, -0.7], [0.9, -0.7], [0.9, 0.7], [-0.9, 0.7]])
ROOM = 0.15
TURN_ROOM = turn_room_radius(BOX, pusher_radius=0.065)
AXES = push_axes(BOX, lambda y: 0.68 if abs(y[1]) > 0.5 else 1.2)
#: How near (m, rad) a plan's last pose must be to the goal.
GOAL_TOL = 1e-6
#: How near (m) a straight leg's length must be to the planned one.
PATH_TOL = 1e-6


def _settings(turns: bool) -> PlanSettings:
    return PlanSettings(room=ROOM, turn_room=TURN_ROOM if turns else 0.0)


def test_pivots_leave_the_whole_disc_inside_the_workspace():
    pivots = pivot_points(TABLE, 0.5, extra=[[0.0, 0.0], [0.7, 0.0]])
    assert len(pivots) > 0
    assert np.all(np.abs(pivots[:, 0]) <= 0.9 - 0.5 + 1e-12)
    assert np.all(np.abs(pivots[:, 1]) <= 0.7 - 0.5 + 1e-12)
    assert any(np.allclose(p, [0.0, 0.0]) for p in pivots)  # an extra point that fits
    assert not any(np.allclose(p, [0.7, 0.0]) for p in pivots)  # and one that does not


def test_a_half_turn_on_the_spot_needs_the_turn_and_stays_inside():
    goal = np.array([0.0, 0.0, math.pi])
    with pytest.raises(NoPlanError):
        plan_manoeuvre(goal, BOX, TABLE, AXES, _settings(False))
    plan = plan_with_turns(goal, BOX, TABLE, AXES, _settings(True))
    turns = [leg for leg in plan.legs if leg.turn]
    assert len(turns) == 1
    turn = turns[0]
    # The turn keeps G still, turns the object by a half turn (either way round), and its
    # disc lies inside the table.
    assert np.ptp(turn.poses[:, 0]) == 0.0 and np.ptp(turn.poses[:, 1]) == 0.0
    assert abs(abs(turn.poses[-1, 2] - turn.poses[0, 2]) - math.pi) < math.radians(25.0)
    x, y = turn.poses[0, :2]
    assert abs(x) <= 0.9 - TURN_ROOM + 1e-9 and abs(y) <= 0.7 - TURN_ROOM + 1e-9
    # The legs join up and end on the goal; every pose keeps the box on the table.
    for a, b in zip(plan.legs, plan.legs[1:], strict=False):
        assert np.allclose(a.goal[:2], b.poses[0, :2], atol=0.02)
    assert np.allclose(plan.legs[-1].goal[:2], goal[:2], atol=GOAL_TOL)
    assert abs(wrap_angle(plan.legs[-1].goal[2] - goal[2])) < GOAL_TOL
    checker = make_checker(BOX, TABLE, ROOM, np.zeros(3), goal)
    for leg in plan.legs:
        assert np.max(checker.violations(leg.poses)) <= 1e-9
    # The turn on the spot is the whole plan: it ends on the target, no push after it.
    assert len(plan.legs) == 1


def test_a_turn_is_only_taken_when_it_is_cheaper():
    # A short push straight ahead: no turn.
    goal = np.array([0.0, 0.3, 0.0])
    plan = plan_with_turns(goal, BOX, TABLE, AXES, _settings(True))
    assert not any(leg.turn for leg in plan.legs)
    assert legs_cost(plan.legs) == pytest.approx(
        legs_cost(plan_manoeuvre(goal, BOX, TABLE, AXES, _settings(False)).legs))


def test_a_turn_onto_the_final_push_line_leaves_a_short_final_push():
    # A quarter turn with the target 0.1 m from the start and 0.4 m from the table's long
    # edge, where no turn fits (the start, 0.5 m from it, has room): the turn at the start
    # lines the object up on a final push onto the target, turned_approach long, not the
    # final_approach a curve into it needs.
    start = np.array([-0.3, 0.2])
    table = TABLE - start
    goal = np.array([0.0, 0.1, -math.pi / 2])
    settings = _settings(True)
    assert not turn_fits(goal, goal[2], BOX, table, settings)
    plan = plan_with_turns(goal, BOX, table, AXES, settings)
    last, turn = plan.legs[-1], plan.legs[-2]
    assert turn.turn and not last.turn
    assert last.length == pytest.approx(settings.turned_approach, abs=PATH_TOL)
    assert np.ptp(last.poses[:, 2]) == 0.0  # straight, at the target's heading
    assert np.allclose(turn.goal, last.poses[0], atol=GOAL_TOL)
    assert np.allclose(last.goal, goal, atol=GOAL_TOL)
    # The same search with the long final push after turns too costs more.
    long = plan_with_turns(goal, BOX, table, AXES, dataclasses.replace(
        settings, turned_approach=settings.final_approach))
    assert legs_cost(plan.legs) < legs_cost(long.legs) - 0.1


def test_a_near_target_half_a_turn_round_is_two_turns_and_the_straight_push_between():
    # 6 cm and 143 deg from the start at the table's centre: turn towards the target, push
    # straight onto its position, turn there to its heading. G travels the shift and no more
    # (a final push onto the target would add its offset from the target's line), and the
    # last turn ends the plan on the target.
    goal = np.array([0.05, 0.03, 2.5])
    plan = plan_with_turns(goal, BOX, TABLE, AXES, _settings(True))
    assert [bool(leg.turn) for leg in plan.legs] == [True, False, True]
    first, push, last = plan.legs
    assert np.all(np.ptp(first.poses[:, :2], axis=0) == 0.0)
    assert np.all(np.ptp(last.poses[:, :2], axis=0) == 0.0)
    assert np.ptp(push.poses[:, 2]) == 0.0  # straight, at the heading the first turn left
    assert push.length == pytest.approx(math.hypot(*goal[:2]), abs=PATH_TOL)
    assert np.allclose(last.poses[0, :2], goal[:2], atol=GOAL_TOL)
    assert abs(wrap_angle(last.goal[2] - goal[2])) < GOAL_TOL
    # The motion direction of the push points from the start at the target.
    y = push.direction(plan.axes)
    c, s = math.cos(push.poses[0, 2]), math.sin(push.poses[0, 2])
    moving = np.array([c * y[0] - s * y[1], s * y[0] + c * y[1]])
    assert float(moving @ goal[:2]) == pytest.approx(math.hypot(*goal[:2]), abs=PATH_TOL)


def test_a_table_too_small_for_the_disc_has_no_turn():
    small = np.array([[-0.6, -0.4], [0.6, -0.4], [0.6, 0.4], [-0.6, 0.4]])
    assert len(pivot_points(small, TURN_ROOM)) == 0
    with pytest.raises(NoPlanError, match="nor with a turn in place"):
        plan_with_turns(np.array([0.0, 0.0, math.pi]), BOX, small, AXES, _settings(True))


BODY = tuple(map(tuple, turn_body(BOX, pusher_radius=0.065)))
#: The table's top edge 0.35 m from G, 0.15 m beyond the box's long side: the disc a turn
#: could sweep (0.47 m) crosses it.
EDGE = TABLE + np.array([0.0, 0.35 - 0.7])


def test_a_turn_beside_the_edge_fits_when_its_own_sweep_does_not_cross_it():
    with_body = PlanSettings(room=ROOM, turn_room=TURN_ROOM, turn_body=BODY)
    disc_only = _settings(True)
    # A 10 deg turn lifts a corner to 0.28 m and a robot's centre to 0.33 m (clearance
    # included): inside.
    small = math.radians(10.0)
    assert not sweep_clear(EDGE, disc_only, (0.0, 0.0), 0.0, small)
    assert sweep_clear(EDGE, with_body, (0.0, 0.0), 0.0, small)
    # A quarter turn stands the box's 0.4 m half length up against an edge 0.3 m away.
    assert not sweep_clear(EDGE, with_body, (0.0, 0.0), 0.0, math.pi / 2)
    # Where the sweep fits, so does each of its poses, checked densely here.
    headings = np.linspace(0.0, small, 200)
    poses = np.column_stack([np.zeros(200), np.zeros(200), headings])
    assert np.max(outside_by(np.array(BODY), poses, EDGE)) <= 0.0


def test_plans_beside_the_edge_use_turns_whose_sweep_stays_on_the_table():
    with_body = PlanSettings(room=ROOM, turn_room=TURN_ROOM, turn_body=BODY)
    goal = np.array([-0.3, -0.05, math.radians(150.0)])
    plan = plan_with_turns(goal, BOX, EDGE, AXES, with_body)
    for leg in plan.legs:
        if leg.turn:
            fine = np.linspace(leg.poses[0, 2], leg.poses[-1, 2], 400)
            poses = np.column_stack([np.full(400, leg.poses[0, 0]),
                                     np.full(400, leg.poses[0, 1]), fine])
            assert np.max(outside_by(np.array(BODY), poses, EDGE)) <= 1e-4
    checker = make_checker(BOX, EDGE, ROOM, np.zeros(3), goal)
    for leg in plan.legs:
        assert np.max(checker.violations(leg.poses)) <= 1e-9
    assert np.allclose(plan.legs[-1].goal, goal, atol=GOAL_TOL)


def test_a_target_with_room_for_a_short_final_push_only_gets_one():
    # The box's long axis along x, the target 0.2 m ahead of it. The workspace ends 0.17 m
    # behind the box (the pushers' 0.15 m and 2 cm) and 2 cm beyond the target: a final
    # push of 0.3 m would start 0.1 m back, with its pushers beyond the edge, and no other
    # direction fits; 0.2 m (FINAL_APPROACH_SHARES) is one straight leg from where it is.
    workspace = np.array([[-0.57, -0.4], [0.62, -0.4], [0.62, 0.4], [-0.57, 0.4]])
    goal = np.array([0.2, 0.0, 0.0])
    settings = _settings(turns=False)
    with pytest.raises(NoPlanError):
        plan_manoeuvre(goal, BOX, workspace, AXES, settings)
    plan = plan_with_turns(goal, BOX, workspace, AXES, settings)
    assert len(plan.legs) == 1 and plan.face_switches == 0
    assert np.allclose(plan.legs[-1].goal, goal, atol=GOAL_TOL)
    poses = plan.legs[0].poses
    assert np.allclose(poses[:, 1:], 0.0, atol=1e-9)  # straight along x
    checker = make_checker(BOX, workspace, ROOM, np.zeros(3), goal)
    assert checker.path_valid(poses, AXES[plan.legs[0].axis])


def test_the_rrt_budget_leaves_plans_without_it_as_they_are():
    # RRTConnect (PlanSettings.time_limit, wall time) is tried only where nothing else
    # plans: a task the exact searches plan is planned the same with the budget, and a
    # task nothing plans says what was searched.
    goal = np.array([0.0, 0.0, math.pi])
    budget = dataclasses.replace(_settings(True), time_limit=0.2)
    exact, searched = (plan_with_turns(goal, BOX, TABLE, AXES, s)
                       for s in (_settings(True), budget))
    assert len(exact.legs) == len(searched.legs)
    for a, b in zip(exact.legs, searched.legs, strict=True):
        assert (a.axis, a.forward, a.turn) == (b.axis, b.forward, b.turn)
        assert np.array_equal(a.poses, b.poses)
    tight = np.array([[-0.45, -0.25], [0.45, -0.25], [0.45, 0.25], [-0.45, 0.25]])
    with pytest.raises(NoPlanError, match="RRTConnect"):
        plan_with_turns(goal, BOX, tight, AXES, budget)
