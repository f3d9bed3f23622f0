"""Sensor-fault functions: each fault does what it says, and repeats exactly."""

import numpy as np
import pytest

from pushviz_drake.perception.faults import (
    OCCLUDER_GREY,
    Occluder,
    degrade_image,
    frame_dropped,
    frame_rng,
    occlude_corners,
    perturb_corners,
)

IMAGE = np.full((96, 128, 4), 120, dtype=np.uint8)
IMAGE[..., 3] = 255
IMAGE[40:60, 50:80, :3] = 230  # a bright patch with sharp edges


def test_brightness_scales_and_saturates():
    dark = degrade_image(IMAGE, brightness=0.5)
    assert dark[0, 0, 0] == 60 and dark[45, 60, 0] == 115
    assert degrade_image(IMAGE, brightness=2.0)[45, 60, 0] == 255
    assert (dark[..., 3] == 255).all()  # alpha untouched


def test_blur_softens_an_edge_but_keeps_flat_regions():
    blurred = degrade_image(IMAGE, blur_px=2.0)
    assert blurred[0, 0, 0] == 120 and blurred[50, 65, 0] == 230
    assert 120 < blurred[50, 50, 0] < 230  # the edge column is now in between


def test_noise_has_the_requested_spread_and_repeats_per_frame():
    a = degrade_image(IMAGE, noise=5.0, rng=frame_rng(3, 10))
    b = degrade_image(IMAGE, noise=5.0, rng=frame_rng(3, 10))
    c = degrade_image(IMAGE, noise=5.0, rng=frame_rng(3, 11))
    assert (a == b).all() and (a != c).mean() > 0.5
    spread = (a[..., :3].astype(int) - IMAGE[..., :3]).std()
    assert spread == pytest.approx(5.0, rel=0.1)
    with pytest.raises(ValueError, match="random generator"):
        degrade_image(IMAGE, noise=5.0)


def test_occluder_moves_and_is_painted():
    bar = Occluder(width_px=20, start_px=10, speed_px_s=5, start_time=2.0)
    assert bar.columns(1.0) is None
    assert bar.columns(4.0) == (20.0, 40.0)
    painted = degrade_image(IMAGE, occluder=bar.columns(4.0))
    assert (painted[:, 20:40, :3] == OCCLUDER_GREY).all()
    assert (painted[:, 40:, :3] == IMAGE[:, 40:, :3]).all()


def test_occluded_markers_are_not_detected():
    corners = {1: np.array([[5, 5], [15, 5], [15, 15], [5, 15]]),
               2: np.array([[18, 5], [28, 5], [28, 15], [18, 15]]),  # one corner column in
               3: np.array([[50, 5], [60, 5], [60, 15], [50, 15]])}
    assert sorted(occlude_corners(corners, (25.0, 45.0))) == [1, 3]
    assert sorted(occlude_corners(corners, None)) == [1, 2, 3]


def test_corner_noise_spread_and_order_independence():
    corners = {i: np.zeros((4, 2)) for i in range(200)}
    noisy = perturb_corners(corners, sigma_px=0.7, rng=frame_rng(1, 2))
    values = np.concatenate([q.ravel() for q in noisy.values()])
    assert values.std() == pytest.approx(0.7, rel=0.1)
    reordered = perturb_corners(dict(reversed(list(corners.items()))), sigma_px=0.7,
                                rng=frame_rng(1, 2))
    assert all((reordered[i] == noisy[i]).all() for i in corners)


def test_dropped_frames_follow_the_rate_and_repeat():
    drops = [frame_dropped(4, k, 0.25) for k in range(4000)]
    assert np.mean(drops) == pytest.approx(0.25, abs=0.03)
    assert drops == [frame_dropped(4, k, 0.25) for k in range(4000)]
    assert not frame_dropped(4, 0, 0.0) and frame_dropped(4, 0, 1.0)
