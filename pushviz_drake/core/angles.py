"""Planar angle and vector helpers in the right-handed image frame.

The image frame has x to the right and y **up** (pixel ``v`` negated), so a counter-clockwise
rotation on screen is a positive angle, as on the world plane seen from above. All angles are
wrapped to the half-open interval (-pi, pi]: +pi is kept, -pi is mapped to +pi.
"""

from __future__ import annotations

import numpy as np

_PI = np.pi
_TWO_PI = 2.0 * np.pi


def _fix_minus_pi(r: np.ndarray) -> np.ndarray:
    """Map values at (or, after rounding, below) -pi to the equivalent angle near +pi."""
    return np.where(r <= -_PI, r + _TWO_PI, r)


def _like_input(a, r: np.ndarray):
    return float(r) if np.ndim(a) == 0 else r


def wrap_angle(a):
    """Wrap angle(s) to (-pi, pi]; pi maps to pi and -pi maps to pi.

    Values already in (-pi, pi] are returned unchanged (bit for bit). Floats in, float out;
    arrays in, array out.
    """
    if isinstance(a, float | int):  # the scalar path of the same arithmetic, without NumPy
        if -_PI < a <= _PI:
            return float(a)
        r = float(_PI - (_PI - a) % _TWO_PI)
        return r + _TWO_PI if r <= -_PI else r
    arr = np.asarray(a, dtype=float)
    inside = (arr > -_PI) & (arr <= _PI)
    wrapped = _fix_minus_pi(_PI - np.mod(_PI - arr, _TWO_PI))
    return _like_input(a, np.where(inside, arr, wrapped))


def signed_angle(a, b):
    """Angle from 2-vector ``a`` to 2-vector ``b``: atan2((a x b)_z, a . b), in (-pi, pi].

    This is the form used throughout eq. (6) and (58). ``a`` and ``b`` are (2,) or (N, 2)
    (broadcast against each other); they need not be unit vectors. A zero vector gives 0.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    dot = a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]
    r = _fix_minus_pi(np.arctan2(cross, dot))
    return float(r) if r.ndim == 0 else r


def rotate(v, angle):
    """Rotate 2-vector(s) ``v`` ((2,) or (N, 2)) counter-clockwise by ``angle`` (scalar or (N,))."""
    v = np.asarray(v, dtype=float)
    c = np.cos(angle)
    s = np.sin(angle)
    x = c * v[..., 0] - s * v[..., 1]
    y = s * v[..., 0] + c * v[..., 1]
    return np.stack([x, y], axis=-1)


def unit(v) -> np.ndarray:
    """``v / |v|`` for (2,) or (N, 2) vectors; ValueError on a zero or non-finite vector."""
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if not np.all(np.isfinite(n)) or np.any(n <= 0.0):
        raise ValueError("cannot normalise a zero or non-finite vector")
    return v / n


def motion_frame_axes(y) -> tuple[np.ndarray, np.ndarray]:
    """(x_axis, y_axis) of the motion frame: y_axis = y / |y|, x_axis = y_axis rotated by -90 deg.

    This is the object frame of Fig. 4/5 (x to the right of the motion direction), so a point
    to the left of the motion direction has a negative x component.
    """
    y_axis = unit(y)
    x_axis = np.stack([y_axis[..., 1], -y_axis[..., 0]], axis=-1)
    return x_axis, y_axis


def pixel_to_image(uv) -> np.ndarray:
    """Pixel coordinates (u right, v down) to the image frame (x, y) = (u, -v); (2,) or (N, 2)."""
    uv = np.asarray(uv, dtype=float)
    return np.stack([uv[..., 0], -uv[..., 1]], axis=-1)


def image_to_pixel(xy) -> np.ndarray:
    """Inverse of :func:`pixel_to_image`: (x, y) -> (u, v) = (x, -y); (2,) or (N, 2)."""
    return pixel_to_image(xy)
