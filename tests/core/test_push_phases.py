"""The push phases one frame at a time: transitions, timers, stall and re-selection, roles."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from pushviz_drake.core.approach import ApproachTargets, Phase
from pushviz_drake.core.push_phases import (
    Frame,
    PhaseState,
    assign_role,
    next_phase_state,
    point_targets,
    reselect_request,
    sight_lost,
    targets_by_pusher,
)
from pushviz_drake.core.stall import StallWindow, StillTest
from pushviz_drake.core.turning import turn_points, turn_selection

LIMITS = dict(stall_window=4.0, stall_decrease=0.05, max_reselections=2, lost_timeout=2.0)
SEEN = Frame(
    time=10.0,
    object_seen=True,
    all_seen=True,
    selected=True,
    selection_count=1,
    arrived=False,
    converged=False,
    lyapunov=100.0,
)


def _state(phase, **changes):
    fields = dict(role=0, count=1, window=None, last_seen=9.9, stop_reason="")
    fields.update(changes)
    return PhaseState(phase, **fields)


def _step(state, frame=SEEN, *, role=1, **frame_changes):
    """One frame; the role assignment (if asked) answers ``role`` and is recorded."""
    asked = []

    def assign(current):
        asked.append(current)
        return role

    new = next_phase_state(
        state, dataclasses.replace(frame, **frame_changes), assign_role=assign, **LIMITS
    )
    return new, bool(asked)


def test_initial_state_travels_with_nothing_assigned_or_seen():
    assert PhaseState.initial() == PhaseState(Phase.TRAVEL, None, 0, None, None, "")


@pytest.mark.parametrize("phase", [Phase.DONE, Phase.STOPPED])
def test_done_and_stopped_are_final(phase):
    state = _state(phase)
    assert _step(state, converged=True, time=100.0, all_seen=False) == (state, False)


@pytest.mark.parametrize(
    ("phase", "after"),
    [
        (Phase.TRAVEL, Phase.ALIGN),
        (Phase.ALIGN, Phase.CONTACT),
        (Phase.CONTACT, Phase.PUSH),
    ],
)
def test_each_approach_phase_advances_once_every_pusher_has_arrived(phase, after):
    assert _step(_state(phase), arrived=False)[0].phase == phase
    new, _ = _step(_state(phase), arrived=True)
    assert new == _state(after, last_seen=10.0)


def test_push_does_not_advance_on_arrival_and_convergence_ends_any_phase():
    assert _step(_state(Phase.PUSH), arrived=True)[0].phase == Phase.PUSH
    for phase in (Phase.TRAVEL, Phase.CONTACT, Phase.PUSH, Phase.RETREAT):
        assert _step(_state(phase), converged=True)[0].phase == Phase.DONE


def test_seeing_everything_notes_the_time():
    assert _step(_state(Phase.TRAVEL), time=12.5)[0].last_seen == 12.5
    # The object seen but a pusher not: the last time stays.
    assert _step(_state(Phase.TRAVEL), time=10.5, all_seen=False)[0].last_seen == 9.9


def test_lost_sight_stops_only_after_the_timeout():
    # Last seen at 9.9 s, timeout 2 s: still going at 11.9 s (2.0 s, not more), halted at 12.0.
    assert _step(_state(Phase.PUSH), time=11.9, all_seen=False)[0].phase == Phase.PUSH
    stopped, asked = _step(_state(Phase.PUSH, role=None), time=12.0, all_seen=False)
    assert stopped == _state(Phase.STOPPED, role=None, stop_reason="lost sight")
    assert not asked
    # Never seen: counted from time 0.
    never = _state(Phase.TRAVEL, last_seen=None)
    assert _step(never, time=1.9, all_seen=False, object_seen=False)[0].phase == Phase.TRAVEL
    assert _step(never, time=2.1, all_seen=False, object_seen=False)[0].phase == Phase.STOPPED
    assert sight_lost(None, 2.1, 2.0) and not sight_lost(0.5, 2.5, 2.0)


def test_without_a_selection_or_the_object_nothing_but_the_time_changes():
    state = _state(Phase.TRAVEL, role=None, count=0)
    for changes in (dict(selected=False), dict(object_seen=False, all_seen=False)):
        new, asked = _step(state, arrived=True, converged=True, **changes)
        assert dataclasses.replace(new, last_seen=state.last_seen) == state
        assert not asked


def test_the_first_selection_number_is_taken_from_the_selector():
    new, _ = _step(_state(Phase.TRAVEL, count=0), selection_count=3)
    assert new.count == 3


def test_push_opens_a_stall_window_then_keeps_pushing_while_the_value_falls():
    opened, _ = _step(_state(Phase.PUSH), time=10.0, lyapunov=100.0)
    assert opened.window == StallWindow(10.0, 100.0)
    # 3.9 s later: the window is still open whatever V does.
    assert _step(opened, time=13.9, lyapunov=500.0)[0].window == StallWindow(10.0, 100.0)
    # 4 s later V fell by 10 % (more than 5 %): a new window opens, still pushing.
    kept, _ = _step(opened, time=14.0, lyapunov=90.0)
    assert kept.phase == Phase.PUSH and kept.window == StallWindow(14.0, 90.0)


def test_a_stall_retreats_for_a_new_selection():
    opened = _state(Phase.PUSH, window=StallWindow(10.0, 100.0))
    # 4 s on, V fell by only 4 %: stalled; first selection, so 0 re-selections < 2.
    new, asked = _step(opened, time=14.0, lyapunov=96.0, selection_count=1)
    assert new == _state(Phase.RETREAT, last_seen=14.0)
    assert not asked  # the role is kept while retreating
    assert reselect_request(new) == 1 and reselect_request(opened) == -1


def test_a_stall_after_max_reselections_stops():
    opened = _state(Phase.PUSH, count=3, window=StallWindow(10.0, 100.0))
    # 1 re-selection so far (< 2): retreat again; 2 re-selections: stop.
    assert _step(opened, time=14.0, lyapunov=99.0, selection_count=3,
                 reselections=1)[0].phase == Phase.RETREAT
    stopped, _ = _step(opened, time=14.0, lyapunov=99.0, selection_count=3, reselections=2)
    assert stopped == _state(Phase.STOPPED, count=3, last_seen=14.0, stop_reason="stalled")


def test_a_new_leg_on_another_face_sends_the_pushers_round():
    # The planner starts a leg on another face (a new selection number) while pushing: the
    # pushers leave the object first; while still travelling they head for it at once.
    pushing = _state(Phase.PUSH, count=1, window=StallWindow(10.0, 100.0))
    new, _ = _step(pushing, selection_count=2)
    assert new.phase == Phase.RETREAT and new.count == 1 and new.window is None
    assert reselect_request(new) == 1  # not 2: the selector does not take it as a stall
    travelling = _state(Phase.ALIGN, role=1, count=1)
    new, asked = _step(travelling, selection_count=2, role=0)
    assert (new.phase, new.count, new.role) == (Phase.TRAVEL, 2, 0) and asked


def test_an_infeasible_task_stops_before_anything_moves():
    new, _ = _step(_state(Phase.TRAVEL, role=None, count=0), selected=False, infeasible=True)
    assert new.phase == Phase.STOPPED and new.stop_reason == "infeasible"


def test_retreat_restarts_the_approach_once_clear_and_reselected():
    retreating = _state(Phase.RETREAT, role=1, count=1)
    # Clear of the object but the selector has not re-selected yet; or re-selected, not clear.
    assert _step(retreating, arrived=True, selection_count=1)[0] == dataclasses.replace(
        retreating, last_seen=10.0
    )
    assert _step(retreating, arrived=False, selection_count=2)[0].phase == Phase.RETREAT
    # Both: TRAVEL with the new selection, the roles decided again (the assignment says 0).
    new, asked = _step(retreating, arrived=True, selection_count=2, role=0)
    assert asked
    assert new == _state(Phase.TRAVEL, role=0, count=2, last_seen=10.0)


def test_the_role_is_asked_for_until_it_can_be_told_and_then_kept():
    open_role = _state(Phase.TRAVEL, role=None)
    waiting, asked = _step(open_role, role=None)  # a pusher unseen: no answer yet
    assert asked and waiting.role is None
    assigned, _ = _step(waiting, role=1)
    assert assigned.role == 1
    # While they travel the assignment is reviewed (a pairing in use changes only for a
    # clearly shorter one, assign_pushers' REPAIR_GAIN), and its answer taken; no answer (a
    # pusher unseen) keeps the role.
    reviewed, asked = _step(assigned, role=0)
    assert reviewed.role == 0 and asked
    kept, _ = _step(assigned, role=None)
    assert kept.role == 1
    # From ALIGN on, the pushers keep their points.
    aligning, asked = _step(dataclasses.replace(assigned, phase=Phase.ALIGN), role=0)
    assert aligning.role == 1 and not asked


def _targets(standoff_L, standoff_R):
    def one(standoff):
        s = np.asarray(standoff, float)
        return ApproachTargets(point=s, contact=s, standoff=s, normal=np.array([0.0, 1.0]),
                               direction=np.array([0.0, 1.0]))

    return one(standoff_L), one(standoff_R)


#: A 0.2 m square at the origin; P_L's standoff left of it, P_R's right of it.
SQUARE = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])
TARGETS = _targets((-0.3, 0.0), (0.3, 0.0))


def test_assign_role_pairs_each_pusher_with_the_point_on_its_side():
    # Pusher 0 on the left, 1 on the right: 0 takes P_L. Swapped: 1 takes P_L.
    assert assign_role([np.array([-0.5, 0.0]), np.array([0.5, 0.0])], TARGETS, SQUARE) == 0
    assert assign_role([np.array([0.5, 0.0]), np.array([-0.5, 0.0])], TARGETS, SQUARE) == 1
    # Both on the left, 0 in front: the one in front goes round to P_R (about 0.3 + 0.24 +
    # 0.22 m past the corners) and 1 takes P_L (0.6 m): the longer path is about 0.76 m,
    # against 0.5 + 0.76 m if 1 went round behind 0.
    both_left = [np.array([-0.4, 0.0]), np.array([-0.9, 0.0])]
    assert assign_role(both_left, TARGETS, SQUARE) == 1


def test_assign_role_waits_while_a_pusher_is_unseen():
    # Pusher 1 unseen (its reading, whatever it is, is not a position): no role yet, even
    # though pusher 0 alone looks decided.
    assert assign_role([np.array([-0.5, 0.0]), None], TARGETS, SQUARE) is None
    assert assign_role([None, None], TARGETS, SQUARE) is None


def test_point_and_pusher_targets():
    """P_L on the bottom face pushed along +y by a 0.05 m disc, 0.1 m standoff: contact
    0.05 m below the point, standoff 0.1 m below that; P_R likewise."""
    selection = SimpleNamespace(
        push=SimpleNamespace(P_L=np.array([-0.1, -0.2]), P_R=np.array([0.1, -0.2])),
        normal_L=np.array([0.0, 1.0]),
        normal_R=np.array([0.0, 1.0]),
        push_directions=(np.array([0.0, 2.0]), np.array([0.0, 2.0])),  # not unit: normalised
    )
    left, right = point_targets(selection, radius=0.05, standoff=0.1)
    np.testing.assert_allclose(left.contact, [-0.1, -0.25])
    np.testing.assert_allclose(left.standoff, [-0.1, -0.35])
    np.testing.assert_allclose(right.standoff, [0.1, -0.35])
    assert targets_by_pusher((left, right), 0) == (left, right)
    assert targets_by_pusher((left, right), 1) == (right, left)


def test_turn_targets_stand_off_along_each_face_normal():
    """A turn: P_L on the bottom face pushed up, P_R on the top face pushed down; each
    standoff lies behind its own contact along its own push direction."""
    box = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
    selection = turn_selection(np.eye(3), np.eye(3), box, 1, pusher_radius=0.05)
    assert selection.turn == 1
    points = turn_points(box, 1, pusher_radius=0.05)
    left, right = point_targets(selection, radius=0.05, standoff=0.1)
    np.testing.assert_allclose(left.contact, points.P1 - [0.0, 0.05])
    np.testing.assert_allclose(left.standoff, points.P1 - [0.0, 0.15])
    np.testing.assert_allclose(right.standoff, points.P2 + [0.0, 0.15])
    np.testing.assert_allclose(right.direction, [0.0, -1.0])


def test_a_stop_reason_outside_the_known_ones_is_refused():
    with pytest.raises(ValueError):
        _state(Phase.STOPPED, stop_reason="bored")


def test_pushing_an_object_that_does_not_move_stops_with_cannot_move():
    H = np.diag([1000.0, 1000.0, 1.0])
    test = StillTest(duration=1.0, distance=0.005, arm=0.4, period=0.1)
    state = _state(Phase.PUSH)
    frame = dataclasses.replace(SEEN, object_homography=H, pushing=True)
    for k in range(12):
        state = next_phase_state(state, dataclasses.replace(frame, time=10.0 + 0.1 * k),
                                 assign_role=lambda role: 0, still_test=test, **LIMITS)
        if state.phase == Phase.STOPPED:
            break
    assert state.phase == Phase.STOPPED and state.stop_reason == "cannot move"
    assert k == pytest.approx(10, abs=1)
    # Not pushing (travelling round, or the law's speed faded): never.
    state = _state(Phase.TRAVEL)
    for k in range(30):
        state = next_phase_state(state, dataclasses.replace(frame, time=10.0 + 0.1 * k),
                                 assign_role=lambda role: 0, still_test=test, **LIMITS)
    assert state.phase != Phase.STOPPED
