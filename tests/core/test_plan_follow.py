"""Following a plan frame by frame (core.plan_follow) and the auto planner's decisions
(core.manoeuvre)."""

from __future__ import annotations

import dataclasses
import math
import types

import numpy as np
import pytest

from pushviz_drake.core.manoeuvre import (
    Manoeuvre,
    PlannerContext,
    auto_step,
    on_next_leg,
    pursuit_pose,
    stall_value,
)
from pushviz_drake.core.plan_follow import FollowSettings, Progress, follow_step
from pushviz_drake.core.planning import TURN_ARC, Leg, Plan, PlanSettings, PushAxis
from pushviz_drake.core.turn_planning import turn_fits
from pushviz_drake.core.unicycle import pose_matrix

AXIS = PushAxis(y=np.array([0.0, 1.0]), radius=0.5, reversible=True)
SETTINGS = FollowSettings()


def _straight_leg(length, forward=True, n=101):
    """A leg along +y (or -y) of the object at yaw 0, from the origin."""
    s = np.linspace(0.0, length, n)
    sign = 1.0 if forward else -1.0
    poses = np.column_stack([np.zeros(n), sign * s, np.zeros(n)])
    return Leg(axis=0, forward=forward, poses=poses, arc=s)


def _plan(*legs):
    return Plan(legs=tuple(legs), axes=(AXIS,), goal=legs[-1].goal, direct=True,
                planning_time=0.0)


def test_the_carrot_leads_by_the_lookahead_along_the_leg():
    plan = _plan(_straight_leg(1.0), _straight_leg(0.5, forward=False))
    step = follow_step(plan, Progress(), np.array([0.0, 0.2, 0.0]), SETTINGS)
    assert step.event == "follow"
    assert step.progress.arc == pytest.approx(0.2, abs=0.011)
    assert step.goal[1] == pytest.approx(0.2 + SETTINGS.lookahead, abs=0.011)


def test_past_the_end_of_a_leg_the_carrot_runs_on_and_the_leg_ends():
    plan = _plan(_straight_leg(0.5), _straight_leg(0.5, forward=False))
    near = follow_step(plan, Progress(0, 0.3), np.array([0.0, 0.3, 0.0]), SETTINGS)
    assert near.event == "follow" and near.goal[1] == pytest.approx(0.7, abs=1e-9)  # beyond
    done = follow_step(plan, Progress(0, 0.45), np.array([0.0, 0.49, 0.0]), SETTINGS)
    assert done.event == "leg done" and done.progress == Progress(1, 0.0)


def test_the_last_leg_gives_way_to_the_target_near_its_end():
    plan = _plan(_straight_leg(1.0))
    far = follow_step(plan, Progress(), np.array([0.0, 0.2, 0.0]), SETTINGS)
    assert far.goal is not None
    near = follow_step(plan, Progress(0, 0.6), np.array([0.0, 1.0 - 0.9 * SETTINGS.home_distance,
                                                            0.0]), SETTINGS)
    assert near.goal is None and near.event == "follow"


def test_a_drift_off_the_path_asks_for_a_new_plan():
    plan = _plan(_straight_leg(1.0), _straight_leg(0.5, forward=False))
    off = np.array([SETTINGS.drift_distance + 0.05, 0.2, 0.0])
    assert follow_step(plan, Progress(), off, SETTINGS).event == "drift"
    turned = np.array([0.0, 0.2, SETTINGS.drift_angle + 0.1])
    assert follow_step(plan, Progress(), turned, SETTINGS).event == "drift"


def test_pursuit_points_the_motion_direction_at_the_carrot():
    carrot = np.array([0.3, 0.4, 1.0])
    for y in (np.array([0.0, 1.0]), np.array([1.0, 0.0]), np.array([0.0, -1.0])):
        goal = pursuit_pose(np.zeros(3), carrot, y)
        c, s = math.cos(goal[2]), math.sin(goal[2])
        direction = np.array([c * y[0] - s * y[1], s * y[0] + c * y[1]])
        assert np.allclose(direction, carrot[:2] / np.linalg.norm(carrot[:2]))
        assert np.allclose(goal[:2], carrot[:2])


def test_the_stall_value_falls_by_a_fixed_path_length_per_fraction():
    plan = _plan(_straight_leg(1.0))
    a = stall_value(Manoeuvre(plan=plan, progress=Progress(0, 0.1)), False)
    b = stall_value(Manoeuvre(plan=plan, progress=Progress(0, 0.12)), False)
    c = stall_value(Manoeuvre(plan=plan, progress=Progress(0, 0.82)), False)
    d = stall_value(Manoeuvre(plan=plan, progress=Progress(0, 0.84)), False)
    assert (a - b) / a == pytest.approx((c - d) / c)  # 2 cm is the same fraction anywhere
    assert stall_value(Manoeuvre(plan=plan), True) is None


def test_the_multiface_bound_is_the_longer_of_the_shift_and_the_turn():
    from pushviz_drake.evaluation.metrics import multiface_bound  # noqa: PLC0415

    assert multiface_bound((0, 0, 0), (0.3, 0.4, 0.1), 0.5) == pytest.approx(0.5)  # the shift
    assert multiface_bound((0, 0, 0), (0.1, 0.0, math.pi), 0.5) == pytest.approx(0.5 * math.pi)
    assert multiface_bound((0, 0, 3.0), (0, 0, -3.0), 1.0) == pytest.approx(2 * math.pi - 6.0)


def test_a_turn_in_place_aims_at_its_end_pose_and_ends_within_its_tolerance():
    turn = Leg.turning(np.zeros(3), math.radians(90.0))
    assert turn.turn == 1 and turn.length == pytest.approx(TURN_ARC * math.pi / 2)
    plan = _plan(turn, _straight_leg(0.5))
    step = follow_step(plan, Progress(), np.array([0.0, 0.0, math.radians(30.0)]), SETTINGS)
    assert step.event == "follow"
    np.testing.assert_allclose(step.goal, [0.0, 0.0, math.radians(90.0)])
    # Progress is the angle turned, as arc: what the stall test watches.
    assert step.progress.arc == pytest.approx(TURN_ARC * math.radians(30.0))
    # Just before the last leg a turn ends within final_turn_tolerance (0.5 deg), elsewhere
    # within turn_tolerance (2 deg).
    near = np.array([0.01, 0.0, math.radians(89.0)])
    assert follow_step(plan, step.progress, near, SETTINGS).event == "follow"
    closer = np.array([0.01, 0.0, math.radians(89.7)])
    done = follow_step(plan, step.progress, closer, SETTINGS)
    assert done.event == "leg done" and done.progress == Progress(1, 0.0)
    longer = _plan(turn, _straight_leg(0.5), _straight_leg(0.5))
    done = follow_step(longer, step.progress, near, SETTINGS)
    assert done.event == "leg done" and done.progress == Progress(1, 0.0)
    # G pushed off the pivot by more than the drift distance: plan again.
    off = np.array([SETTINGS.drift_distance + 0.01, 0.0, math.radians(60.0)])
    assert follow_step(plan, step.progress, off, SETTINGS).event == "drift"
    # The short way round, clockwise.
    assert Leg.turning(np.zeros(3), math.radians(-120.0)).turn == -1


def test_the_next_leg_is_driven_as_planned_only_from_near_its_start():
    # Plan frame = the image (H_plan = I, a metric image for the test): after the first
    # leg, the second starts at (0, 1); the object a few cm from there keeps the plan, one
    # beyond half the drift distance gets a new one. A turn also needs its room there.
    back = Leg.along(0, False, np.column_stack([np.zeros(51), np.linspace(1.0, 0.5, 51),
                                                np.zeros(51)]))
    plan = _plan(_straight_leg(1.0), back)
    m = Manoeuvre(plan=plan, H_plan=np.eye(3), progress=Progress(1, 0.0))
    box = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
    table = np.array([[-1.0, -0.5], [1.0, -0.5], [1.0, 2.0], [-1.0, 2.0]])
    context = PlannerContext(footprint=box, workspace_px=table, radius_of=lambda y: 0.5,
                             plan_settings=PlanSettings(room=0.115, turn_room=0.47),
                             follow_settings=SETTINGS)
    near = pose_matrix((0.03, 1.02, math.radians(5.0)))
    far = pose_matrix((0.0, 1.0 + 0.6 * SETTINGS.drift_distance, 0.0))
    assert on_next_leg(m, near, context)
    assert not on_next_leg(m, far, context)
    turn = _plan(_straight_leg(1.0), Leg.turning(np.array([0.0, 1.0, 0.0]), math.pi))
    m = Manoeuvre(plan=turn, H_plan=np.eye(3), progress=Progress(1, 0.0))
    assert on_next_leg(m, near, context)
    narrow = dataclasses.replace(context, workspace_px=np.array(
        [[-1.0, 0.6], [1.0, 0.6], [1.0, 1.4], [-1.0, 1.4]]))  # 0.8 m wide: no disc
    assert not on_next_leg(m, near, narrow)
    # The turn's sweep fits, the pushers' room all round (which the plan asked for) not:
    # they are beside the object already and go round it in view, so the turn starts
    # (replanning instead sent random 200 scenario 0186 back and forth between two plans
    # whose pivot the object never reached exactly).
    snug = np.array([[-0.5, 0.4], [0.56, 0.4], [0.56, 1.6], [-0.5, 1.6]])
    pose = np.array([0.03, 1.02, math.radians(5.0)])
    assert not turn_fits(pose, math.pi, box, snug, context.plan_settings)
    assert on_next_leg(m, near, dataclasses.replace(context, workspace_px=snug))


def test_a_stall_of_the_first_leg_with_no_plan_from_there_goes_on_with_the_papers_leg():
    # Random 200 scenario 0041: a box 2.5 cm from the table's edge has no plan (the pushers
    # have no room behind it), so the paper's leg, which meets (42), starts; it stalls with
    # still no plan. The robots have moved: that is not the start, where no plan halts
    # them, but a stall on the way, where the paper's leg from there is left to try.
    box = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
    tight = np.array([[-0.45, -0.25], [2.0, -0.25], [2.0, 0.25], [-0.45, 0.25]])
    context = PlannerContext(footprint=box, workspace_px=tight, radius_of=lambda y: 0.5,
                             plan_settings=PlanSettings(room=0.115),
                             follow_settings=SETTINGS)
    choices = []

    def select(H, H_goal, only):
        choices.append(only)
        return types.SimpleNamespace(feasible=True, y_O=np.array([1.0, 0.0]))

    H, H_t = np.eye(3), pose_matrix((1.0, 0.0, math.radians(30.0)))
    first = auto_step(context, select, None, H, H_t, 0.0, stall=False, current_y=None,
                      homing_ready=False, max_replans=8)
    assert first.action == "leg" and first.manoeuvre.paper_leg
    assert first.message == "no plan; one leg, as (42) allows"
    assert first.manoeuvre.legs == ()  # the paper's leg has no planned legs to record
    moved = pose_matrix((0.3, 0.0, math.radians(10.0)))
    stalled = auto_step(context, select, first.manoeuvre, moved, H_t, 42.0, stall=True,
                        current_y=np.array([1.0, 0.0]), homing_ready=False, max_replans=8)
    assert stalled.action == "leg" and stalled.manoeuvre.paper_leg
    assert stalled.manoeuvre.replans == 1 and not stalled.manoeuvre.infeasible
    assert stalled.message == "no plan from here, one leg (replan 1)"
    assert choices[-1] is None  # the selector's own choice from where the object is
    # With no selection that meets (42) either, the start halts the robots.
    refused = auto_step(context, lambda *a: types.SimpleNamespace(feasible=False), None, H,
                        H_t, 0.0, stall=False, current_y=None, homing_ready=False,
                        max_replans=8)
    assert refused.action == "infeasible"


@dataclasses.dataclass(frozen=True)
class _Choice:
    """What the adapters' selection needs for a straight leg in these tests."""

    y_O: np.ndarray
    feasible: bool = True
    turn: int = 0
    reference: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))
    sliding_radius: float = 0.0


def test_a_plan_ending_with_a_turn_on_the_target_holds_it_until_the_end_game():
    # Push 1 m along +y onto the target's position, turn there by a quarter turn. The push
    # ends at its end (no push after the turn takes out what it falls short); the turn is
    # never done: it holds the target's heading until the servo stops on the target, or
    # until it stalls with G farther off than the servo's tolerance, which the end game's
    # straight leg takes out.
    turn = Leg.turning(np.array([0.0, 1.0, 0.0]), math.pi / 2)
    plan = _plan(_straight_leg(1.0), turn)
    short = np.array([0.0, 1.0 - 0.5 * SETTINGS.leg_tolerance, 0.0])
    assert follow_step(plan, Progress(0, 0.9), short, SETTINGS).event == "follow"
    at_end = follow_step(plan, Progress(0, 0.9), np.array([0.0, 1.001, 0.0]), SETTINGS)
    assert at_end.event == "leg done" and at_end.progress == Progress(1, 0.0)
    there = np.array([0.004, 1.0, math.pi / 2])
    held = follow_step(plan, Progress(1, 0.0), there, SETTINGS)
    assert held.event == "follow" and held.progress.leg == 1
    # The stall there (plan frame = the image, a metric image for the test).
    box = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
    table = np.array([[-1.5, -1.0], [1.5, -1.0], [1.5, 2.5], [-1.5, 2.5]])
    context = PlannerContext(footprint=box, workspace_px=table, radius_of=lambda y: 0.5,
                             plan_settings=PlanSettings(room=0.115, turn_room=0.47),
                             follow_settings=SETTINGS)
    m = Manoeuvre(plan=plan, H_plan=np.eye(3), progress=Progress(1, 0.0))
    H_t = pose_matrix(turn.goal)
    step = auto_step(context, lambda H, H_goal, only: _Choice(y_O=np.asarray(only)), m,
                     pose_matrix(there), H_t, 50.0, stall=True, current_y=None,
                     homing_ready=False, max_replans=8)
    assert step.action == "leg" and step.new_face
    after = step.manoeuvre
    assert after.replans == 1 and len(after.plan.legs) == 1 and not after.leg.turn
    assert after.final  # the end game's leg homes on the target itself
    # 4 mm off along the table's x, which is -y of the object turned a quarter turn.
    np.testing.assert_allclose(after.plan.goal[:2], [0.0, 0.004], atol=1e-4)


def test_the_stall_value_of_a_turn_falls_with_the_yaw_left_until_it_settles():
    # The turn rate is proportional to the yaw left: the same fraction falls in every
    # window while degrees are left; a turn settled to a small fraction of the floor
    # (exponentially, as the kinematic mode makes it) falls by less than the stall test's
    # 5 % over a window of 4 s and stalls, so that a last turn, never done, ends.
    plan = _plan(Leg.turning(np.zeros(3), math.pi / 2), _straight_leg(0.5))

    def value(yaw_left):
        arc = TURN_ARC * (math.pi / 2 - math.radians(yaw_left))
        return stall_value(Manoeuvre(plan=plan, progress=Progress(0, arc)), False)

    assert 1.0 - value(2.0 * math.exp(-4.0)) / value(2.0) > 0.5  # degrees left: no stall
    assert 1.0 - value(0.005 * math.exp(-4.0)) / value(0.005) < 0.05  # settled: a stall


def test_the_servo_stops_a_turn_only_within_the_last_turns_tolerance():
    from pushviz_drake.core.turning import LAST_TURN_PHI, stop_phi_tolerance  # noqa: PLC0415

    tolerance = math.radians(0.7)
    assert stop_phi_tolerance(_Choice(y_O=np.zeros(2), turn=1), tolerance) == LAST_TURN_PHI
    assert stop_phi_tolerance(_Choice(y_O=np.zeros(2)), tolerance) == tolerance
