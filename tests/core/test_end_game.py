"""The end game (core.end_game): a stall close to the target is finished by a turn in place to
the target's heading and a straight leg onto it along the face that points at it, not by a
plan that takes the object away and back."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pushviz_drake.core.end_game import (
    END_GAME_DISTANCE,
    END_GAME_TURN,
    END_GAME_YAW,
    end_game_legs,
)
from pushviz_drake.core.planning import PlanSettings, push_axes
from pushviz_drake.core.turning import turn_body, turn_room_radius

BOX = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
TABLE = np.array([[-0.9, -0.7], [0.9, -0.7], [0.9, 0.7], [-0.9, 0.7]])
ROOM = 0.115
TURN_ROOM = turn_room_radius(BOX, pusher_radius=0.065)
AXES = push_axes(BOX, lambda y: 0.68 if abs(y[1]) > 0.5 else 1.2)
#: How near (m, rad) the last leg must end on the goal.
GOAL_TOL = 1e-9


def _settings(turns: bool = True) -> PlanSettings:
    return PlanSettings(room=ROOM, turn_room=TURN_ROOM if turns else 0.0)


def _pushed_direction(leg) -> np.ndarray:
    """The leg's motion direction in P (its face's normal at the leg's heading)."""
    y = AXES[leg.axis].y * (1.0 if leg.forward else -1.0)
    c, s = math.cos(leg.poses[0, 2]), math.sin(leg.poses[0, 2])
    return np.array([c * y[0] - s * y[1], s * y[0] + c * y[1]])


def test_a_residual_abeam_with_yaw_left_turns_then_pushes_sideways_onto_the_goal():
    # 1.7 cm to the side of the face pushed so far (+y of the body), 2 degrees of yaw left:
    # the stall the paper's law ends in.
    goal = np.array([0.017, -0.004, math.radians(-2.1)])
    legs = end_game_legs(goal, BOX, TABLE, AXES, _settings())
    assert legs is not None and len(legs) == 2
    turn, final = legs
    assert turn.turn == -1  # clockwise, the short way
    assert np.allclose(turn.poses[:, :2], 0.0)  # G stays put
    assert turn.goal[2] == pytest.approx(goal[2])
    assert final.turn == 0 and np.allclose(final.goal, goal, atol=GOAL_TOL)
    # Straight at constant heading from the turned pose, pushed along the body's x axis.
    assert np.allclose(final.poses[:, 2], goal[2])
    direction = _pushed_direction(final)
    offset = goal[:2] / np.hypot(*goal[:2])
    assert direction @ offset > 0.95
    assert final.length == pytest.approx(np.hypot(*goal[:2]), rel=1e-6)


def test_a_small_yaw_is_left_to_the_final_leg_and_without_turns_there_is_no_turn():
    small = np.array([0.0, 0.03, 0.5 * END_GAME_TURN])
    legs = end_game_legs(small, BOX, TABLE, AXES, _settings())
    assert len(legs) == 1 and legs[0].turn == 0
    assert _pushed_direction(legs[0]) @ np.array([0.0, 1.0]) > 0.99
    assert np.allclose(legs[0].goal, small, atol=GOAL_TOL)
    # Without turns a yaw under END_GAME_YAW is left to the final leg; more is the
    # planner's (a short push does not take it out).
    under = np.array([0.0, 0.03, 0.9 * END_GAME_YAW])
    legs = end_game_legs(under, BOX, TABLE, AXES, _settings(turns=False))
    assert len(legs) == 1 and legs[0].turn == 0
    larger = np.array([0.0, 0.03, math.radians(3.0)])
    assert end_game_legs(larger, BOX, TABLE, AXES, _settings(turns=False)) is None


def test_a_target_farther_than_the_end_game_reaches_is_left_to_the_planner():
    assert end_game_legs(np.array([END_GAME_DISTANCE + 0.01, 0.0, 0.0]), BOX, TABLE, AXES,
                         _settings()) is None


def test_no_turn_where_its_disc_leaves_the_table_and_no_push_from_outside_it():
    # The box's +y face 0.125 m from the table's edge: room for a pusher behind it, not for
    # the turn's disc (0.47 m about G).
    table = TABLE + np.array([0.0, (0.2 + ROOM + 0.01) - 0.7])
    goal = np.array([0.0, -0.02, math.radians(0.8)])
    legs = end_game_legs(goal, BOX, table, AXES, _settings())
    assert legs is not None and [leg.turn for leg in legs] == [0]
    # There, 3 degrees left are the planner's.
    assert end_game_legs(np.array([0.0, -0.02, math.radians(3.0)]), BOX, table, AXES,
                         _settings()) is None
    assert _pushed_direction(legs[0]) @ np.array([0.0, -1.0]) > 0.99
    # With the edge 1 cm from that face no pusher fits behind it, and no other face points
    # at the goal: no end game.
    tight = TABLE + np.array([0.0, 0.21 - 0.7])
    assert end_game_legs(goal, BOX, tight, AXES, _settings()) is None


def test_beside_the_edge_the_turn_needs_its_sweep_not_the_pushers_room_all_round():
    # The box's +y face 0.1 m from the table's edge: the footprint grown by the pushers' room
    # crosses it (the pushers are beside the box already, and go round it in view), but what
    # a 3 deg turn sweeps, the box and the robots at their turning contacts, stays inside.
    table = TABLE + np.array([0.0, 0.3 - 0.7])
    settings = dataclasses.replace(_settings(), turn_body=tuple(
        map(tuple, turn_body(BOX, pusher_radius=0.065))))
    goal = np.array([0.0, 0.02, math.radians(3.0)])
    legs = end_game_legs(goal, BOX, table, AXES, settings)
    assert legs is not None and [leg.turn for leg in legs] == [1, 0]
    assert legs[-1].goal == pytest.approx(goal, abs=GOAL_TOL)
    # A turn far enough to swing a robot over the edge is not made.
    assert end_game_legs(np.array([0.0, 0.02, math.radians(25.0)]), BOX, table, AXES,
                         settings) is None
