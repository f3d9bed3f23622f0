"""Batched homography fits: the same fits as one at a time, exact on exact corners."""

from __future__ import annotations

import numpy as np
import pytest

from pushviz_drake.core.homography import apply_homography
from pushviz_drake.perception.homography_fit import (
    fit_homographies,
    fit_homography,
    keeps_orientation,
    squared_distances,
)

#: A marker's corners (m) and two plausible body -> image homographies (px per m, perspective).
SQUARE = np.array([[-0.02, 0.02], [0.02, 0.02], [0.02, -0.02], [-0.02, -0.02]])
H_A = np.array([[900.0, 40.0, 610.0], [-30.0, 850.0, -420.0], [0.05, -0.3, 1.0]])
H_B = np.array([[700.0, -120.0, 300.0], [110.0, 720.0, -600.0], [-0.2, 0.1, 1.0]])
#: Recovered entries of an exact fit, relative to the entry scale (px).
EXACT_TOLERANCE = 1e-9


def test_batched_fits_recover_each_homography_exactly():
    images = np.array([apply_homography(H, SQUARE) for H in (H_A, H_B)])
    fits = fit_homographies(np.array([SQUARE, SQUARE]), images)
    for H, fit in zip((H_A, H_B), fits, strict=True):
        np.testing.assert_allclose(fit, H, rtol=0, atol=EXACT_TOLERANCE * np.abs(H).max())


def test_batched_fits_equal_single_fits():
    rng = np.random.default_rng(3)
    images = np.array([apply_homography(H, SQUARE) for H in (H_A, H_B)])
    images += rng.normal(0.0, 0.3, images.shape)  # corner noise (px)
    batched = fit_homographies(np.array([SQUARE, SQUARE]), images)
    for k in range(2):
        np.testing.assert_array_equal(batched[k], fit_homography(SQUARE, images[k]))


def test_many_points_refine_to_the_least_squares_fit():
    rng = np.random.default_rng(5)
    body = np.vstack([SQUARE + offset for offset in ([0.1, 0.05], [-0.1, 0.05], [0.0, -0.1])])
    image = apply_homography(H_A, body) + rng.normal(0.0, 0.5, (len(body), 2))
    H = fit_homography(body, image)
    # The refined fit reprojects no worse than the true map with the same noise.
    assert squared_distances(H, body, image).sum() <= squared_distances(H_A, body, image).sum()


def test_collinear_points_give_no_fit():
    line = np.c_[np.linspace(0.0, 0.1, 4), np.zeros(4)]
    fits = fit_homographies(np.array([line, SQUARE]),
                            np.array([apply_homography(H_A, line), apply_homography(H_A, SQUARE)]))
    assert fits[0] is None
    assert fits[1] is not None


@pytest.mark.parametrize(("mirror", "expected"), [(1.0, True), (-1.0, False)])
def test_keeps_orientation_rejects_a_mirrored_map(mirror, expected):
    H = np.diag([mirror, 1.0, 1.0]) @ H_A
    assert keeps_orientation(H[None], SQUARE[None])[0] == expected


def test_keeps_orientation_rejects_points_across_the_horizon():
    # w = 1 - 10 x changes sign between x = 0 and x = 0.2.
    H = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-10.0, 0.0, 1.0]])
    assert not keeps_orientation(H[None], np.array([[[0.0, 0.0], [0.2, 0.0], [0.0, 0.1]]]))[0]
