"""Stall detection on the Lyapunov value (54), and the test for an object that cannot be moved."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushviz_drake.core.stall import StallWindow, StillTest, object_motion, stall_step, still_step

WINDOW = 4.0
DECREASE = 0.05


def _run(values, dt=0.1):
    window, flags = None, []
    for k, v in enumerate(values):
        window, stalled = stall_step(window, k * dt, v, duration=WINDOW, min_decrease=DECREASE)
        flags.append(stalled)
    return flags


def test_a_converging_servo_never_counts_as_stalled():
    # V of a converging servo: rho_bar decays at 0.07 /s, V ~ rho^2 at 0.14 /s.
    flags = _run([1e5 * math.exp(-0.14 * 0.1 * k) for k in range(600)])
    assert not any(flags)


def test_a_flat_lyapunov_value_is_a_stall_after_one_window():
    flags = _run([500.0] * 100)
    first = flags.index(True)
    assert first * 0.1 == pytest.approx(WINDOW)


def test_a_growing_lyapunov_value_is_a_stall():
    assert any(_run([500.0 + k for k in range(50)]))


def test_a_decrease_just_below_the_threshold_is_a_stall_and_just_above_is_not():
    start = StallWindow(0.0, 100.0)
    _, stalled = stall_step(start, WINDOW, 95.5, duration=WINDOW, min_decrease=DECREASE)
    assert stalled
    _, stalled = stall_step(start, WINDOW, 94.5, duration=WINDOW, min_decrease=DECREASE)
    assert not stalled


def test_each_window_restarts_at_its_end():
    window, _ = stall_step(StallWindow(0.0, 100.0), 4.2, 50.0, duration=4.0, min_decrease=0.05)
    assert window == StallWindow(4.2, 50.0)
    kept, _ = stall_step(window, 5.0, 60.0, duration=4.0, min_decrease=0.05)
    assert kept is window


def test_a_change_of_the_watched_value_restarts_the_window():
    # Along a leg the planner's path left (exp(0.3 / 0.4) = 2.1), then V (thousands of px^2)
    # once the last leg homes: no stall is read from comparing the two.
    window, _ = stall_step(None, 0.0, 2.1, duration=WINDOW, min_decrease=DECREASE, kind=1)
    window, stalled = stall_step(window, WINDOW + 0.1, 5000.0, duration=WINDOW,
                                 min_decrease=DECREASE, kind=0)
    assert not stalled
    assert window == StallWindow(WINDOW + 0.1, 5000.0, 0)
    # The same kind keeps its window, and a flat value then stalls.
    _, stalled = stall_step(window, 2 * WINDOW + 0.2, 5000.0, duration=WINDOW,
                            min_decrease=DECREASE, kind=0)
    assert stalled


@pytest.mark.parametrize("duration, decrease", [(0.0, 0.05), (4.0, 0.0), (4.0, 1.0)])
def test_bad_parameters_are_rejected(duration, decrease):
    with pytest.raises(ValueError):
        stall_step(None, 0.0, 1.0, duration=duration, min_decrease=decrease)


# -- the cannot-move test -------------------------------------------------------------------

#: A metric "image" (1 px per mm, y up) of an object at (x, y, yaw): the homography its
#: own frame (m) -> pixels.
def _H(x=0.0, y=0.0, yaw=0.0):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[1000 * c, -1000 * s, 1000 * x + 320], [1000 * s, 1000 * c, 1000 * y + 240],
                     [0.0, 0.0, 1.0]])


DT = 0.1
TEST = StillTest(duration=10.0, distance=0.005, arm=0.45, period=DT)


def test_motion_is_measured_in_the_object_frame_for_a_shift_and_for_a_turn():
    window, _ = still_step(None, _H(), pushing=True, test=TEST)
    assert object_motion(_H(0.003, -0.004), window, TEST.arm) == pytest.approx(0.005)
    # A turn about G moves the corner arm out by arm * angle.
    assert object_motion(_H(yaw=0.01), window, TEST.arm) == pytest.approx(
        2 * TEST.arm * math.sin(0.005), rel=1e-9)


def test_an_object_pushed_without_moving_cannot_be_moved_after_the_pushing_time():
    window, flags = None, []
    for k in range(250):
        # Half the frames the pushers do not push (they go round between attempts): only the
        # pushed time counts. The object creeps 1 mm in all, under still_distance.
        window, cannot = still_step(window, _H(k * 1e-3 / 250), pushing=k % 2 == 0, test=TEST)
        flags.append(cannot)
    first = flags.index(True)
    assert first == pytest.approx(2 * TEST.duration / DT, abs=2)


def test_an_object_that_moves_restarts_the_test_and_an_unseen_one_changes_nothing():
    window, cannot = None, False
    for k in range(200):
        # 1 mm/s: 5 mm every 5 s of pushing, less than the 10 s the test needs.
        window, cannot = still_step(window, _H(k * DT * 1e-3), pushing=True, test=TEST)
        assert not cannot
    kept, cannot = still_step(window, None, pushing=True, test=TEST)
    assert kept == window and not cannot


def test_the_test_refuses_settings_that_cannot_work():
    with pytest.raises(ValueError):
        StillTest(duration=0.0, distance=0.005, arm=0.4, period=0.1)
