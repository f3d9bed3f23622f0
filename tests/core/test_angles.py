"""Angle wrapping, signed angles, rotations and pixel/image frame conversion."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pushviz_drake.core.angles import (
    image_to_pixel,
    motion_frame_axes,
    pixel_to_image,
    rotate,
    signed_angle,
    unit,
    wrap_angle,
)

ANGLE_TOL = 1e-12
VEC_TOL = 1e-12

finite_angles = st.floats(-1e3, 1e3, allow_nan=False)
coords = st.floats(-1e3, 1e3, allow_nan=False)
nonzero_vec = st.tuples(coords, coords).filter(lambda v: math.hypot(*v) > 1e-3)


@pytest.mark.parametrize(
    ("a", "expected"),
    [
        (0.0, 0.0),
        (math.pi, math.pi),
        (-math.pi, math.pi),
        (3 * math.pi, math.pi),
        (-3 * math.pi, math.pi),
        (2 * math.pi, 0.0),
        (math.pi + 0.25, -math.pi + 0.25),
        (-math.pi - 0.25, math.pi - 0.25),
        (7.0, 7.0 - 2 * math.pi),
    ],
)
def test_wrap_angle_values(a, expected):
    result = wrap_angle(a)
    assert isinstance(result, float)
    assert abs(result - expected) < ANGLE_TOL


def test_wrap_angle_keeps_in_range_values_bit_for_bit():
    values = np.array([-math.pi + 1e-15, -1.0, 0.0, 1.0, math.pi])
    assert np.array_equal(wrap_angle(values), values)


def test_wrap_angle_arrays():
    a = np.array([[math.pi, -math.pi], [4.0, -4.0]])
    r = wrap_angle(a)
    assert r.shape == (2, 2)
    assert np.all(np.abs(r - [[math.pi, math.pi], [4.0 - 2 * math.pi, 2 * math.pi - 4.0]]) < 1e-12)


def test_wrap_angle_never_returns_minus_pi_after_rounding():
    just_above_pi = np.nextafter(math.pi, 4.0)
    r = wrap_angle(just_above_pi)
    assert -math.pi < r <= math.pi
    assert abs(math.cos(r) - math.cos(just_above_pi)) < ANGLE_TOL


@given(finite_angles)
def test_wrap_angle_range_and_equivalence(a):
    r = wrap_angle(a)
    assert -math.pi < r <= math.pi
    assert abs(math.cos(r) - math.cos(a)) < 1e-9
    assert abs(math.sin(r) - math.sin(a)) < 1e-9


@pytest.mark.parametrize(
    ("a", "b", "expected"),
    [
        ((1, 0), (0, 1), math.pi / 2),
        ((0, 1), (1, 0), -math.pi / 2),
        ((1, 0), (1, 1), math.pi / 4),
        ((1, 0), (-1, 0), math.pi),
        ((1, 0), (-1, -0.0), math.pi),  # the -0.0 case: atan2 would give -pi
        ((-1, 0), (1, 0), math.pi),
        ((2, 0), (0, -5), -math.pi / 2),
        ((0, 0), (1, 0), 0.0),
    ],
)
def test_signed_angle_values(a, b, expected):
    result = signed_angle(np.array(a, float), np.array(b, float))
    assert isinstance(result, float)
    assert abs(result - expected) < ANGLE_TOL


def test_signed_angle_arrays_broadcast():
    a = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    b = np.array([[0.0, 1.0], [0.0, -1.0], [-1.0, 0.0]])
    r = signed_angle(a, b)
    assert r.shape == (3,)
    assert np.all(np.abs(r - [math.pi / 2, math.pi, math.pi]) < ANGLE_TOL)
    r1 = signed_angle(np.array([1.0, 0.0]), b)
    assert np.all(np.abs(r1 - [math.pi / 2, -math.pi / 2, math.pi]) < ANGLE_TOL)


@given(nonzero_vec, st.floats(-math.pi, math.pi), st.floats(1e-3, 1e3))
def test_signed_angle_recovers_rotation(v, t, s):
    v = np.array(v)
    result = signed_angle(v, s * rotate(v, t))
    assert abs(math.sin(result - t)) < 1e-9 and math.cos(result - t) > 0.0
    assert -math.pi < result <= math.pi


@given(nonzero_vec, nonzero_vec)
def test_signed_angle_antisymmetric(a, b):
    ab = signed_angle(np.array(a), np.array(b))
    ba = signed_angle(np.array(b), np.array(a))
    assert abs(wrap_angle(ab + ba)) < 1e-9


def test_rotate_values_and_arrays():
    assert np.allclose(rotate(np.array([1.0, 0.0]), math.pi / 2), [0.0, 1.0], atol=VEC_TOL)
    vs = np.array([[1.0, 0.0], [0.0, 2.0]])
    r = rotate(vs, np.array([math.pi, -math.pi / 2]))
    assert np.allclose(r, [[-1.0, 0.0], [2.0, 0.0]], atol=VEC_TOL)


@given(nonzero_vec, finite_angles)
def test_rotate_preserves_norm(v, t):
    v = np.array(v)
    assert abs(np.linalg.norm(rotate(v, t)) - np.linalg.norm(v)) < 1e-9 * np.linalg.norm(v)


def test_pixel_image_round_trip_and_orientation():
    uv = np.array([[10.0, 20.0], [640.0, 480.0]])
    xy = pixel_to_image(uv)
    assert np.array_equal(xy, [[10.0, -20.0], [640.0, -480.0]])
    assert np.array_equal(image_to_pixel(xy), uv)
    assert np.array_equal(pixel_to_image(np.array([3.0, 4.0])), [3.0, -4.0])
    # Moving right then up on screen (v decreases) is a counter-clockwise (positive) turn.
    right = pixel_to_image(np.array([1.0, 0.0]))
    up_on_screen = pixel_to_image(np.array([0.0, -1.0]))
    assert abs(signed_angle(right, up_on_screen) - math.pi / 2) < ANGLE_TOL


def test_motion_frame_axes():
    x, y = motion_frame_axes(np.array([0.0, 2.0]))
    assert np.allclose(x, [1.0, 0.0], atol=VEC_TOL) and np.allclose(y, [0.0, 1.0], atol=VEC_TOL)
    x, y = motion_frame_axes(np.array([1.0, 1.0]))
    assert abs(signed_angle(x, y) - math.pi / 2) < ANGLE_TOL


def test_unit_rejects_zero():
    assert np.allclose(unit(np.array([3.0, 4.0])), [0.6, 0.8], atol=VEC_TOL)
    with pytest.raises(ValueError):
        unit(np.zeros(2))
