"""Selection of the two pushing points on a convex contour (Sec. 5, eqs. (58)-(61)).

The contour is a convex polygon; a smooth convex outline is given as a dense closed sampling of
it (e.g. 200 points of an ellipse) and is treated as the polygon through those samples.
Everything is exact for that polygon: the inward normal is constant on each edge, so beta (58)
is piecewise constant, the pushing region (59) is a run of whole edges whose extremities are
polygon vertices, and B(gamma) is the exact intersection of the ray from the centre with the
polygon. For a sampled smooth curve the region extremities are therefore accurate to the sample
spacing (about 2 pi / n in gamma for n samples around a round shape). Units are those of the
input (image px or object-frame metres); nothing here depends on them.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.angles import motion_frame_axes, signed_angle
from pushviz_drake.core.polygon import CONTOUR_TOL, ContourError, convex_polygon


class NoPushingRegionError(ContourError):
    """No part of the boundary satisfies (59), or the region is too narrow for (60)-(61)."""


@dataclass(frozen=True)
class PushPoints:
    """The pushing points of (60)-(61) and their lever arms.

    P_L, P_R: the points B(gamma_L), B(gamma_R). gamma_*: angles CCW from y around the centre,
    in [0, 2 pi). r_L, r_R: vectors from the centre (input frame). r_*_x, r_*_y: their components
    in the motion frame (y-axis = y, x-axis = y rotated by -90 deg; the left point has a
    negative x component). beta_max = atan(mu) (Fig. 2).
    """

    P_L: np.ndarray
    P_R: np.ndarray
    gamma_L: float
    gamma_R: float
    gamma_min: float
    gamma_max: float
    r_L: np.ndarray
    r_R: np.ndarray
    r_L_x: float
    r_L_y: float
    r_R_x: float
    r_R_y: float
    beta_max: float

    @property
    def r_left(self) -> float:
        """|r_L|, the lever arm used by (44) when omega > 0."""
        return float(np.hypot(self.r_L_x, self.r_L_y))

    @property
    def r_right(self) -> float:
        """|r_R|, the lever arm used by (44) when omega < 0."""
        return float(np.hypot(self.r_R_x, self.r_R_y))


def _edges(poly: np.ndarray, centre: np.ndarray):
    """Outward unit normals and support distances h_i = n_i . (p_i - centre) of a CCW polygon."""
    e = np.roll(poly, -1, axis=0) - poly
    length = np.linalg.norm(e, axis=1)
    n_out = np.stack([e[:, 1], -e[:, 0]], axis=1) / length[:, None]
    h = np.sum(n_out * (poly - centre), axis=1)
    return n_out, h


def _check_centre(poly: np.ndarray, centre: np.ndarray, h: np.ndarray) -> None:
    scale = float(np.max(np.ptp(poly, axis=0)))
    if not np.all(h > CONTOUR_TOL * scale):
        raise ContourError(f"centre {centre.tolist()} is not strictly inside the contour")


def _gamma(y_axis: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Angle CCW from y to d, in [0, 2 pi)."""
    return np.mod(signed_angle(y_axis, d), 2.0 * math.pi)


def _boundary_point(n_out, h, centre, direction) -> tuple[np.ndarray, int]:
    """B along the ray centre + t direction: t = min over edges facing the ray of h / (n . d)."""
    facing = n_out @ direction
    with np.errstate(divide="ignore"):
        t = np.where(facing > 0.0, h / np.where(facing > 0.0, facing, 1.0), np.inf)
    i = int(np.argmin(t))
    return centre + t[i] * direction, i


def beta_profile(contour, centre, y, samples: int = 720) -> tuple[np.ndarray, np.ndarray]:
    """(gamma, beta) of eq. (58) at ``samples`` angles gamma in [0, 2 pi), for plots (Fig. 8).

    beta(gamma) = atan2((y x n)_z, y . n) with n the inward normal of the edge hit by the ray at
    angle gamma (CCW from y) from the centre. Resolution is 2 pi / samples in gamma.
    """
    poly = convex_polygon(contour)
    c = np.asarray(centre, dtype=float)
    x_axis, y_axis = motion_frame_axes(y)
    n_out, h = _edges(poly, c)
    _check_centre(poly, c, h)
    gamma = np.linspace(0.0, 2.0 * math.pi, int(samples), endpoint=False)
    d = np.cos(gamma)[:, None] * y_axis - np.sin(gamma)[:, None] * x_axis
    facing = d @ n_out.T
    with np.errstate(divide="ignore"):
        t = np.where(facing > 0.0, h / np.where(facing > 0.0, facing, 1.0), np.inf)
    hit = np.argmin(t, axis=1)
    beta = signed_angle(y_axis, -n_out[hit])
    return gamma, np.asarray(beta)


def pushing_points(contour, centre, y, *, mu: float, delta_gamma: float) -> PushPoints:
    """Pushing points P_L, P_R of (60)-(61) for motion direction ``y`` and friction ``mu``.

    beta (58) is the angle from y to the inward normal n; the pushing region (59) is where
    |beta| < beta_max = atan(mu) (the friction cone contains y). On a convex contour with the
    centre inside, the inward normal turns monotonically with gamma, so the region is one run of
    consecutive edges; it never contains gamma = 0 (there n . y < 0), so gamma_min < gamma_max in
    (0, 2 pi). Then gamma_L = gamma_min + delta_gamma, gamma_R = gamma_max - delta_gamma.

    Raises NoPushingRegionError when no edge satisfies (59) or when the region's angular extent
    gamma_max - gamma_min is <= 2 delta_gamma; ContourError for a bad contour or a centre not
    strictly inside it; ValueError for mu <= 0 or delta_gamma out of [0, pi).
    """
    if not (math.isfinite(mu) and mu > 0.0):
        raise ValueError(f"mu must be positive and finite, got {mu!r}")
    if not 0.0 <= delta_gamma < math.pi:
        raise ValueError(f"delta_gamma must be in [0, pi), got {delta_gamma!r}")
    args = [np.ascontiguousarray(a, dtype=float) for a in (contour, centre, y)]
    key = tuple(x for a in args for x in (a.tobytes(), a.shape))
    return _pushing_points(*key, float(mu), float(delta_gamma))


@functools.lru_cache(maxsize=256)
def _pushing_points(
    contour: bytes, contour_shape: tuple, centre: bytes, centre_shape: tuple, y: bytes,
    y_shape: tuple, mu: float, delta_gamma: float,
) -> PushPoints:
    """:func:`pushing_points` of the arrays with these bytes, computed once: the selection
    asks for the same footprint and face normals in every run of an object (a failure is
    raised again on every call: it is not cached). The arrays are read-only, as shared."""
    contour, centre, y = (
        np.frombuffer(data, dtype=float).reshape(shape)
        for data, shape in ((contour, contour_shape), (centre, centre_shape), (y, y_shape))
    )
    poly = convex_polygon(contour)
    c = np.asarray(centre, dtype=float)
    x_axis, y_axis = motion_frame_axes(y)
    n_out, h = _edges(poly, c)
    _check_centre(poly, c, h)
    beta_max = math.atan(mu)
    beta = np.asarray(signed_angle(y_axis, -n_out))  # (58), one value per edge
    inside = np.abs(beta) < beta_max  # (59)
    if not np.any(inside):
        raise NoPushingRegionError(
            f"no boundary point has |beta| < beta_max = {math.degrees(beta_max):.3g} deg "
            f"(mu = {mu:g}): the smallest |beta| is {math.degrees(np.min(np.abs(beta))):.3g} deg"
        )
    starts = np.flatnonzero(inside & ~np.roll(inside, 1))
    if len(starts) != 1:  # cannot happen for a convex polygon; guard against rounding
        raise ContourError("pushing region is not a single run of edges")
    first = int(starts[0])
    count = int(np.sum(inside))
    last_vertex = (first + count) % len(poly)  # end vertex of the last edge in the region
    gamma_min = float(_gamma(y_axis, poly[first] - c))
    gamma_max = float(_gamma(y_axis, poly[last_vertex] - c))
    extent = gamma_max - gamma_min
    if not extent > 2.0 * delta_gamma:
        raise NoPushingRegionError(
            f"pushing region spans {math.degrees(extent):.3g} deg of gamma, not more than "
            f"2 delta_gamma = {math.degrees(2 * delta_gamma):.3g} deg"
        )
    gamma_L = gamma_min + delta_gamma  # (60)
    gamma_R = gamma_max - delta_gamma  # (61)

    def point(gamma: float) -> np.ndarray:
        d = math.cos(gamma) * y_axis - math.sin(gamma) * x_axis  # y rotated CCW by gamma
        return _boundary_point(n_out, h, c, d)[0]

    P_L, P_R = point(gamma_L), point(gamma_R)
    r_L, r_R = P_L - c, P_R - c
    for a in (P_L, P_R, r_L, r_R):
        a.flags.writeable = False
    return PushPoints(
        P_L=P_L,
        P_R=P_R,
        gamma_L=gamma_L,
        gamma_R=gamma_R,
        gamma_min=gamma_min,
        gamma_max=gamma_max,
        r_L=r_L,
        r_R=r_R,
        r_L_x=float(r_L @ x_axis),
        r_L_y=float(r_L @ y_axis),
        r_R_x=float(r_R @ x_axis),
        r_R_y=float(r_R @ y_axis),
        beta_max=beta_max,
    )
