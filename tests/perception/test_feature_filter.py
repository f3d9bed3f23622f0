"""The feature filter's maths: the object's four-point homography, the measured delay and its
compensation, prediction through dropped frames with a timeout, and corner-noise smoothing."""

import math
from dataclasses import replace

import numpy as np
import pytest

from pushviz_drake.core.alpha_beta import AlphaBetaGains
from pushviz_drake.core.homography import apply_homography
from pushviz_drake.perception.feature_filter import (
    COMMAND_HISTORY,
    FeatureFilterParams,
    FilterState,
    estimate,
    estimate_time,
    fuse,
    homography_from_four,
    integrate_unicycle,
    record_commands,
    reference_points,
)
from pushviz_drake.perception.features import ImageFeatures, PusherFeatures

FOOTPRINT = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2], [-0.5, 0.0]])
REFERENCE = reference_points(FOOTPRINT)
PERIOD = 0.1
#: Image speed of the moving object and pusher (px/s) and the pusher's turn rate (rad/s).
SPEED = 40.0
TURN = 0.5


def _homography(x: float, y: float, yaw: float = 0.0, scale: float = 1000.0) -> np.ndarray:
    """Object frame (m) -> image (px): a similarity with a little perspective."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[scale * c, -scale * s, x], [scale * s, scale * c, y], [0.05, -0.02, 1.0]])


def _features(t: float, capture_time: float | None = None, noise=None) -> ImageFeatures:
    """The scene at time t: the object moving at SPEED along x, pusher 0 moving along y and
    turning at TURN, pusher 1 not seen; stamped ``capture_time`` (default t)."""
    H = _homography(600.0 + SPEED * t, -400.0, 0.1)
    if noise is not None:
        points = apply_homography(H, REFERENCE) + noise
        H = homography_from_four(REFERENCE, points)
    pusher = PusherFeatures(valid=True, position=np.array([300.0, -500.0 + SPEED * t]),
                            heading=np.array([math.cos(TURN * t), math.sin(TURN * t)]))
    return ImageFeatures(valid=True, object_homography=H, centre=apply_homography(H, [0, 0]),
                         pushers=(pusher, PusherFeatures()),
                         capture_time=t if capture_time is None else capture_time)


def _run(params, frames: int, delay: float = 0.0, dropped=()):
    """The filter state after ``frames`` frames, frame k arriving at clock k * PERIOD showing
    the scene captured ``delay`` earlier (frames in ``dropped`` lost)."""
    state = FilterState()
    for k in range(frames):
        clock = k * PERIOD
        state = replace(state, clock=clock)
        seen = ImageFeatures() if k in dropped else _features(clock - delay)
        state = fuse(state, seen, params, REFERENCE)
    return state


def test_reference_points_are_the_footprint_box_counter_clockwise():
    assert REFERENCE == pytest.approx(np.array([[-0.5, -0.2], [0.4, -0.2], [0.4, 0.2],
                                                [-0.5, 0.2]]))


def test_four_points_give_back_the_homography():
    H = _homography(10.0, 20.0, 0.3)
    fitted = homography_from_four(REFERENCE, apply_homography(H, REFERENCE))
    assert fitted == pytest.approx(H, rel=1e-9, abs=1e-9)
    collinear = np.column_stack([np.arange(4.0), np.zeros(4)])
    assert homography_from_four(collinear, apply_homography(H, REFERENCE)) is None


def test_the_delay_is_measured_from_the_time_stamps():
    state = _run(FeatureFilterParams(), frames=10, delay=0.3)
    assert state.delay == pytest.approx(0.3, abs=1e-12)
    assert state.latest.capture_time == pytest.approx(0.6)


def test_compensation_predicts_the_scene_at_the_clock():
    # 0.3 s behind at 40 px/s is 12 px; 3 s after the tracks started, with compensation the
    # estimate is where the object and pusher are now (to 0.1 px, 0.01 rad), without it
    # where the frame showed them.
    for compensate, at in ((True, 2.9), (False, 2.6)):
        params = FeatureFilterParams(compensate=compensate)
        state = _run(params, frames=30, delay=0.3)
        out = estimate(state, params, REFERENCE, FOOTPRINT)
        truth = _features(at)
        assert estimate_time(state, params) == pytest.approx(at)
        assert out.valid and out.capture_time == pytest.approx(at)
        assert out.centre == pytest.approx(truth.centre, abs=0.1)
        assert out.object_homography == pytest.approx(truth.object_homography, rel=1e-3)
        p = out.pushers[0]
        assert p.valid and p.position == pytest.approx(truth.pushers[0].position, abs=0.1)
        assert math.atan2(p.heading[1], p.heading[0]) == pytest.approx(TURN * at, abs=0.01)
        assert not out.pushers[1].valid


def test_dropped_frames_are_predicted_through_until_the_timeout():
    params = FeatureFilterParams(timeout=0.35)
    state = _run(params, frames=20, dropped=range(17, 20))  # frames 17-19 lost
    out = estimate(state, params, REFERENCE, FOOTPRINT)
    assert out.valid and out.centre == pytest.approx(_features(1.9).centre, abs=0.2)
    for k in (20, 21):  # 0.4 s and 0.5 s after the last frame: beyond the timeout
        state = replace(state, clock=k * PERIOD)
        out = estimate(fuse(state, ImageFeatures(), params, REFERENCE), params, REFERENCE,
                       FOOTPRINT)
        assert not out.valid and not out.pushers[0].valid


def test_without_a_timeout_a_dropped_frame_is_invalid_as_without_the_filter():
    params = FeatureFilterParams(gains=AlphaBetaGains(alpha=1.0, beta=1.0), timeout=0.0)
    state = _run(params, frames=10, dropped=(9,))
    assert not estimate(state, params, REFERENCE, FOOTPRINT).valid
    state = _run(params, frames=10)
    out = estimate(state, params, REFERENCE, FOOTPRINT)
    assert out.centre == pytest.approx(_features(0.9).centre, abs=1e-6)


def test_fusing_a_frame_twice_is_fusing_it_once():
    params = FeatureFilterParams()
    state = _run(params, frames=5)
    assert fuse(state, _features(0.4), params, REFERENCE) is state


def test_corner_noise_is_reduced_without_lag():
    # 1 px noise on the four reference points; the object moving at SPEED. The filtered
    # centre's error is well under the raw one's and has no bias along the motion.
    params = FeatureFilterParams(gains=AlphaBetaGains(alpha=0.5, beta=0.15))
    rng = np.random.default_rng(5)
    state, raw, filtered = FilterState(), [], []
    for k in range(400):
        t = k * PERIOD
        seen = _features(t, noise=rng.normal(0.0, 1.0, (4, 2)))
        state = fuse(replace(state, clock=t), seen, params, REFERENCE)
        if k > 20:
            truth = _features(t).centre
            raw.append(seen.centre - truth)
            filtered.append(estimate(state, params, REFERENCE, FOOTPRINT).centre - truth)
    raw, filtered = np.array(raw), np.array(filtered)
    assert np.sqrt(np.mean(filtered**2)) < 0.75 * np.sqrt(np.mean(raw**2))
    assert abs(filtered[:, 0].mean()) < 0.1


def test_compensation_alone_uses_the_last_finite_difference():
    # Unit gains and no timeout (latency_compensation without feature_filter): the track is
    # refreshed, not restarted, by each frame, so its rate is the frames' difference and the
    # estimate is the latest frame carried forward over the measured 0.3 s.
    params = FeatureFilterParams(gains=AlphaBetaGains(alpha=1.0, beta=1.0), timeout=0.0,
                                 compensate=True)
    state = _run(params, frames=6, delay=0.3)
    out = estimate(state, params, REFERENCE, FOOTPRINT)
    assert out.pushers[0].position == pytest.approx([300.0, -500.0 + SPEED * 0.5], abs=1e-9)
    assert out.centre == pytest.approx(_features(0.5).centre, abs=0.05)


def test_unicycle_segments_by_hand():
    # Straight at 1 m/s for 2 s.
    p, a = integrate_unicycle([0.0, 0.0], 0.0, [(0.0, 1.0, 0.0)], 0.0, 2.0)
    assert p == pytest.approx([2.0, 0.0]) and a == 0.0
    # A quarter circle: 1 m/s at pi/2 rad/s for 1 s, radius 2/pi, ends at (r, r) facing +y.
    p, a = integrate_unicycle([0.0, 0.0], 0.0, [(0.0, 1.0, math.pi / 2)], 0.0, 1.0)
    assert p == pytest.approx([2 / math.pi, 2 / math.pi]) and a == pytest.approx(math.pi / 2)
    # Still before the first segment, 1 m along x in [1, 2], then 1 rad on the spot; the
    # window starting half-way through the first segment sees half of it.
    segments = [(1.0, 1.0, 0.0), (2.0, 0.0, 1.0)]
    p, a = integrate_unicycle([0.0, 0.0], 0.0, segments, 0.0, 3.0)
    assert p == pytest.approx([1.0, 0.0]) and a == pytest.approx(1.0)
    p, a = integrate_unicycle([0.0, 0.0], 0.0, segments, 1.5, 2.5)
    assert p == pytest.approx([0.5, 0.0]) and a == pytest.approx(0.5)


def test_the_command_history_reaches_back_two_seconds():
    state = FilterState()
    for k in range(40):
        state = record_commands(state, 0.1 * k, ((0.01 * k, 0.0), (0.0, 0.0)))
    starts = [start for start, _ in state.commands]
    assert starts[-1] == pytest.approx(3.9)
    # The entry in force COMMAND_HISTORY before the latest is kept, older ones are not.
    assert 3.9 - COMMAND_HISTORY - 0.1 - 1e-9 <= starts[0] <= 3.9 - COMMAND_HISTORY + 1e-9
    assert starts[1] > 3.9 - COMMAND_HISTORY - 1e-9


def test_compensation_carries_a_pusher_by_its_commands():
    # The object still; pusher 0 at rest in the frames, which are 0.3 s old, while it was
    # commanded 0.05 m/s straight on for the last 0.3 s: the estimate puts it 15 mm on along
    # its heading, i.e. 15 px at the homography's 1000 px/m, heading unchanged.
    params = FeatureFilterParams(compensate=True)
    H = _homography(600.0, -400.0, 0.0)
    H[2] = [0.0, 0.0, 1.0]  # no perspective: 1000 px/m everywhere
    heading = np.array([math.cos(0.4), math.sin(0.4)])
    pusher = PusherFeatures(valid=True, position=np.array([300.0, -500.0]), heading=heading)
    state = FilterState()
    for k in range(20):
        clock = 0.1 * k
        frame = ImageFeatures(valid=True, object_homography=H, pushers=(pusher, pusher),
                              capture_time=clock - 0.3)
        state = fuse(replace(state, clock=clock), frame, params, REFERENCE)
        state = record_commands(state, clock, ((0.05 if clock >= 1.6 else 0.0, 0.0),
                                               (0.0, 0.0)))
    state = replace(state, clock=2.0)
    state = fuse(state, replace(frame, capture_time=1.7), params, REFERENCE)
    out = estimate(state, params, REFERENCE, FOOTPRINT)
    assert out.pushers[0].position == pytest.approx([300.0, -500.0] + 15.0 * heading, abs=1e-6)
    assert out.pushers[0].heading == pytest.approx(heading, abs=1e-9)
    assert out.pushers[1].position == pytest.approx([300.0, -500.0], abs=1e-6)
