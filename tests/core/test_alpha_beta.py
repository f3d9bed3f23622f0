"""The alpha-beta tracker against hand-worked steps and its known noise and lag behaviour."""

import math

import numpy as np
import pytest

from pushviz_drake.core.alpha_beta import (
    AlphaBetaGains,
    Track,
    correct,
    noise_ratio,
    predict,
    start_track,
)

GAINS = AlphaBetaGains(alpha=0.5, beta=0.25)


def test_one_step_by_hand():
    # x- = 0 + 1 * 2 = 2, r = 3 - 2 = 1, x+ = 2 + 0.5 * 1, v+ = 1 + (0.25 / 2) * 1.
    track = Track(x=np.array([0.0]), v=np.array([1.0]), t=0.0)
    out = correct(track, [3.0], 2.0, GAINS)
    assert out.x == pytest.approx([2.5]) and out.v == pytest.approx([1.125]) and out.t == 2.0


def test_angle_residual_is_wrapped():
    # x- = 3.1, z = -3.0: the residual is -6.1 + 2 pi = 0.18319 (not -6.1), and
    # x+ = 3.1 + 0.5 * 0.18319 = 3.19159, wrapped to 3.19159 - 2 pi = -3.09159.
    track = Track(x=np.array([3.0]), v=np.array([0.1]), t=0.0, angles=np.array([True]))
    out = correct(track, [-3.0], 1.0, GAINS)
    assert out.x == pytest.approx([3.1 + 0.5 * (2 * math.pi - 6.1) - 2 * math.pi], abs=1e-12)
    assert out.v == pytest.approx([0.1 + 0.25 * (2 * math.pi - 6.1)], abs=1e-12)


def test_unit_gains_take_the_measurement_and_the_finite_difference():
    track = Track(x=np.array([1.0, 2.0]), v=np.array([5.0, -5.0]), t=1.0)
    out = correct(track, [2.0, 0.0], 1.5, AlphaBetaGains(alpha=1.0, beta=1.0))
    assert out.x == pytest.approx([2.0, 0.0]) and out.v == pytest.approx([2.0, -4.0])


def test_a_frame_already_fused_changes_nothing():
    track = correct(start_track([0.0], 0.0), [1.0], 0.1, GAINS)
    assert correct(track, [7.0], 0.1, GAINS) is track
    assert correct(track, [7.0], 0.05, GAINS) is track


def test_a_residual_beyond_the_gate_restarts_the_track():
    gains = AlphaBetaGains(alpha=0.5, beta=0.25, gate=10.0)
    track = Track(x=np.array([0.0, 0.0]), v=np.array([1.0, 0.0]), t=0.0)
    out = correct(track, [50.0, 0.0], 1.0, gains)
    assert out.x == pytest.approx([50.0, 0.0]) and out.v == pytest.approx([0.0, 0.0])
    assert correct(track, [5.0, 0.0], 1.0, gains).x == pytest.approx([3.0, 0.0])


def test_prediction_is_constant_velocity():
    track = Track(x=np.array([1.0, 3.0]), v=np.array([2.0, 0.0]), t=1.0,
                  angles=np.array([False, True]))
    assert predict(track, 1.5) == pytest.approx([2.0, 3.0])


def test_a_constant_velocity_target_is_tracked_without_lag():
    # 30 px/s seen at 10 Hz from rest: after 3 s the estimate is on the target and the rate
    # is the target's (zero steady-state lag of the alpha-beta tracker on a ramp).
    gains = AlphaBetaGains(alpha=0.5, beta=0.15)
    track = start_track([0.0], 0.0)
    for k in range(1, 31):
        track = correct(track, [30.0 * 0.1 * k], 0.1 * k, gains)
    assert track.x == pytest.approx([90.0], abs=0.05)
    assert track.v == pytest.approx([30.0], abs=0.2)
    assert predict(track, 3.3) == pytest.approx([99.0], abs=0.1)


def test_white_noise_is_reduced_by_the_documented_ratio():
    gains = AlphaBetaGains(alpha=0.5, beta=0.15)
    rng = np.random.default_rng(3)
    track = start_track([0.0], 0.0)
    errors = []
    for k in range(1, 20001):
        track = correct(track, [rng.normal(0.0, 1.0)], 0.1 * k, gains)
        if k > 100:
            errors.append(track.x[0])
    assert noise_ratio(gains) == pytest.approx(0.6352, abs=1e-3)
    assert float(np.std(errors)) == pytest.approx(noise_ratio(gains), rel=0.05)


def test_gains_outside_the_unit_interval_are_refused():
    with pytest.raises(ValueError):
        AlphaBetaGains(alpha=1.5, beta=0.1)
    with pytest.raises(ValueError):
        AlphaBetaGains(alpha=0.5, beta=0.0)
