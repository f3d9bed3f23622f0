"""Stall detection on the Lyapunov value (54)."""

from __future__ import annotations

import math

import pytest

from pushviz_drake.core.stall import StallWindow, stall_step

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
