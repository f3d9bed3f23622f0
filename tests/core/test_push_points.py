"""Convex contour validation and pushing-point selection (Sec. 5, eqs. (58)-(61))."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from pushviz_drake.core.angles import rotate, signed_angle
from pushviz_drake.core.polygon import ContourError, convex_polygon
from pushviz_drake.core.push_points import (
    NoPushingRegionError,
    PushPoints,
    beta_profile,
    pushing_points,
)

POS_TOL = 1e-12
ANGLE_TOL = 1e-12
BOX = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])  # 0.8 m x 0.4 m, CCW
DG = math.radians(10.0)


def signed_area(p):
    return 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])


def ellipse(a, b, n, cw=False):
    t = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    pts = np.stack([a * np.cos(t), b * np.sin(t)], axis=1)
    return pts[::-1] if cw else pts


def edge_betas_at(poly, point, y):
    """beta (58) of every edge of ``poly`` that contains ``point``."""
    out = []
    for p, q in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        e = q - p
        t = np.dot(point - p, e) / np.dot(e, e)
        dist = abs(e[0] * (point - p)[1] - e[1] * (point - p)[0]) / np.linalg.norm(e)
        if -1e-9 <= t <= 1 + 1e-9 and dist < 1e-9:
            n_in = np.array([-e[1], e[0]]) / np.linalg.norm(e)
            out.append(signed_angle(y, n_in))
    return out


# ---- convex_polygon ----------------------------------------------------------------------


def test_convex_polygon_orients_ccw_and_drops_closing_point():
    cw_closed = np.vstack([BOX[::-1], BOX[-1:]])  # clockwise with a repeated closing point
    poly = convex_polygon(cw_closed)
    assert poly.shape == (4, 2)
    assert signed_area(poly) > 0.0
    assert abs(signed_area(poly) - 0.32) < POS_TOL


def test_convex_polygon_removes_collinear_points():
    dense = np.array([[-0.4, -0.2], [0.0, -0.2], [0.4, -0.2], [0.4, 0.0], [0.4, 0.2], [-0.4, 0.2]])
    poly = convex_polygon(dense)
    assert len(poly) == 4
    assert {tuple(p) for p in poly} == {tuple(p) for p in BOX}


@pytest.mark.parametrize("cw", [False, True])
def test_convex_polygon_accepts_sampled_ellipse(cw):
    poly = convex_polygon(ellipse(0.4, 0.2, 200, cw=cw))
    assert poly.shape == (200, 2)
    assert signed_area(poly) > 0.0


@pytest.mark.parametrize(
    ("points", "message"),
    [
        ([[0, 0], [1, 0]], "at least 3"),
        ([[0, 0], [1, 1], [2, 2], [3, 3]], "degenerate"),
        ([[0, 0], [0, 0], [0, 0]], "coincide"),
        ([[0, 0], [2, 0], [2, 2], [1, 0.5], [0, 2]], "not convex"),  # arrow notch
        ([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], "not convex"),  # L shape
        ([[0, 0], [1, 0], [np.nan, 1]], "non-finite"),
        ([[0, 0], [2, 0], [2, 1], [2, 3], [2, 2], [0, 2]], "doubles back"),
    ],
)
def test_convex_polygon_errors(points, message):
    with pytest.raises(ContourError, match=message):
        convex_polygon(np.array(points, dtype=float))


def test_convex_polygon_rejects_pentagram():
    k = np.arange(5)
    star = np.stack([np.cos(4 * math.pi * k / 5), np.sin(4 * math.pi * k / 5)], axis=1)
    with pytest.raises(ContourError, match="self-intersecting"):
        convex_polygon(star)


def test_contour_error_is_value_error():
    assert issubclass(ContourError, ValueError)
    assert issubclass(NoPushingRegionError, ContourError)


# ---- pushing_points ----------------------------------------------------------------------


def test_box_pushed_along_y_hand_computed():
    pp = pushing_points(BOX, [0.0, 0.0], [0.0, 1.0], mu=0.6, delta_gamma=DG)
    assert isinstance(pp, PushPoints)
    # Region = back edge y = -0.2; its ends are the back corners.
    corner = math.pi / 2 + math.atan2(0.2, 0.4)  # gamma of (-0.4, -0.2)
    assert abs(pp.gamma_min - corner) < ANGLE_TOL
    assert abs(pp.gamma_max - (2 * math.pi - corner)) < ANGLE_TOL
    assert abs(pp.gamma_L - (corner + DG)) < ANGLE_TOL
    # The ray at gamma_L leaves the -y axis by (pi - gamma_L) towards the left.
    x_L = -0.2 * math.tan(math.pi - pp.gamma_L)
    assert np.allclose(pp.P_L, [x_L, -0.2], atol=POS_TOL)
    assert np.allclose(pp.P_R, [-x_L, -0.2], atol=POS_TOL)  # symmetric
    assert abs(pp.r_L_x - x_L) < POS_TOL and abs(pp.r_L_y + 0.2) < POS_TOL
    assert abs(pp.r_R_x + x_L) < POS_TOL and abs(pp.r_R_y + 0.2) < POS_TOL
    assert pp.r_L_x < 0.0 < pp.r_R_x  # left point has a negative x component
    assert abs(pp.r_left - math.hypot(x_L, 0.2)) < POS_TOL
    assert abs(pp.r_right - pp.r_left) < POS_TOL
    assert abs(pp.beta_max - math.atan(0.6)) < ANGLE_TOL
    assert abs(x_L - (-0.26964368882359)) < 1e-12  # the number, for the record


def test_box_pushed_at_30_degrees():
    y = rotate(np.array([0.0, 1.0]), math.radians(30.0))  # 30 deg to the left of +y
    pp = pushing_points(BOX, [0.0, 0.0], y, mu=0.6, delta_gamma=DG)
    # Only the back edge has |beta| < 31 deg (beta = -30 deg); the side edge has 60 deg.
    assert abs(pp.gamma_min - (math.pi / 2 + math.atan2(0.2, 0.4) - math.radians(30))) < 1e-12
    for P in (pp.P_L, pp.P_R):
        assert abs(P[1] + 0.2) < POS_TOL and -0.4 < P[0] < 0.4
    # Absolute ray directions are the y = +Y case rotated by 30 deg minus 30 deg: same points.
    x_L = -0.2 * math.tan(math.pi - (math.pi / 2 + math.atan2(0.2, 0.4) + DG))
    assert np.allclose(pp.P_L, [x_L, -0.2], atol=POS_TOL)
    assert np.allclose(pp.P_R, [-x_L, -0.2], atol=POS_TOL)
    x_axis = np.array([y[1], -y[0]])
    assert abs(pp.r_L_x - pp.P_L @ x_axis) < POS_TOL
    assert abs(pp.r_L_y - pp.P_L @ y) < POS_TOL
    assert abs(pp.r_L_x - (x_L * math.cos(math.radians(30)) - 0.2 * 0.5)) < POS_TOL


def test_box_pushed_at_45_degrees_region_spans_a_corner():
    y = rotate(np.array([0.0, 1.0]), math.radians(45.0))
    pp = pushing_points(BOX, [0.0, 0.0], y, mu=1.5, delta_gamma=DG)  # beta_max = 56.3 deg
    # Region = back edge (beta -45) + right edge (beta +45): from (-0.4,-0.2) to (0.4, 0.2).
    assert abs(pp.gamma_min - (math.pi / 2 + math.atan2(0.2, 0.4) - math.pi / 4)) < 1e-12
    g_top_right = (math.atan2(0.2, 0.4) - (math.pi / 2 + math.pi / 4)) % (2 * math.pi)
    assert abs(pp.gamma_max - g_top_right) < 1e-12
    assert abs(pp.P_R[0] - 0.4) < POS_TOL  # on the right edge
    assert abs(pp.P_L[1] + 0.2) < POS_TOL  # on the back edge


def test_triangle_hand_computed():
    tri = np.array([[-1.0, -0.5], [1.5, -0.5], [0.0, 1.0]])
    c = tri.mean(axis=0)
    pp = pushing_points(tri, c, [0.0, 1.0], mu=0.5, delta_gamma=DG)
    # Back edge y = -0.5 is the only one whose inward normal is +y.
    g_min = (signed_angle(np.array([0.0, 1.0]), tri[0] - c)) % (2 * math.pi)
    g_max = (signed_angle(np.array([0.0, 1.0]), tri[1] - c)) % (2 * math.pi)
    assert abs(pp.gamma_min - g_min) < ANGLE_TOL and abs(pp.gamma_max - g_max) < ANGLE_TOL
    for gamma, P in ((g_min + DG, pp.P_L), (g_max - DG, pp.P_R)):
        d = rotate(np.array([0.0, 1.0]), gamma)
        t = (-0.5 - c[1]) / d[1]
        assert np.allclose(P, c + t * d, atol=POS_TOL)
    assert pp.r_L_x < 0.0 < pp.r_R_x


def test_ellipse_region_matches_the_smooth_curve():
    a, b, mu = 0.4, 0.2, 0.3
    n = 2000
    pp = pushing_points(ellipse(a, b, n), [0.0, 0.0], [0.0, 1.0], mu=mu, delta_gamma=DG)
    # Smooth ellipse: outward normal at t is (cos t / a, sin t / b); near t = -pi/2 its angle
    # from -y is atan(b cos t / (-a sin t)). |beta| = beta_max at tan = mu.
    beta_max = math.atan(mu)
    t_edge = -math.pi / 2 - math.atan(mu * a / b)  # left end (x < 0), solves b cos/(-a sin) = -mu
    p_edge = np.array([a * math.cos(t_edge), b * math.sin(t_edge)])
    g_edge = signed_angle(np.array([0.0, 1.0]), p_edge) % (2 * math.pi)
    resolution = 2 * math.pi / n * 2  # two samples' worth of gamma
    assert abs(pp.gamma_min - g_edge) < resolution
    assert abs(pp.gamma_max - (2 * math.pi - g_edge)) < resolution
    assert abs(pp.r_L_x + pp.r_R_x) < 1e-3 and abs(pp.r_L_y - pp.r_R_y) < 1e-3
    assert abs(pp.beta_max - beta_max) < ANGLE_TOL
    # The chosen points lie on the ellipse (to the chord error).
    for P in (pp.P_L, pp.P_R):
        assert abs((P[0] / a) ** 2 + (P[1] / b) ** 2 - 1.0) < 1e-5


def test_tiny_mu_with_tilted_back_face_has_no_region():
    y = rotate(np.array([0.0, 1.0]), math.radians(30.0))
    with pytest.raises(NoPushingRegionError, match="beta_max"):
        pushing_points(BOX, [0.0, 0.0], y, mu=0.1, delta_gamma=DG)


def test_region_too_narrow_for_delta_gamma():
    # The back edge spans 126.9 deg of gamma; 2 x 70 deg does not fit.
    with pytest.raises(NoPushingRegionError, match="2 delta_gamma"):
        pushing_points(BOX, [0.0, 0.0], [0.0, 1.0], mu=0.6, delta_gamma=math.radians(70.0))


def test_centre_outside_and_bad_parameters():
    with pytest.raises(ContourError, match="inside"):
        pushing_points(BOX, [1.0, 0.0], [0.0, 1.0], mu=0.6, delta_gamma=DG)
    with pytest.raises(ValueError):
        pushing_points(BOX, [0.0, 0.0], [0.0, 1.0], mu=0.0, delta_gamma=DG)
    with pytest.raises(ValueError):
        pushing_points(BOX, [0.0, 0.0], [0.0, 1.0], mu=0.6, delta_gamma=-0.1)
    with pytest.raises(ContourError, match="not convex"):
        pushing_points(
            np.array([[0, 0], [2, 0], [2, 2], [1, 0.5], [0, 2]], float),
            [1.0, 0.2],
            [0.0, 1.0],
            mu=0.6,
            delta_gamma=DG,
        )


def test_beta_profile_of_box():
    gamma, beta = beta_profile(BOX, [0.0, 0.0], [0.0, 1.0], samples=3600)
    corner = math.pi / 2 + math.atan2(0.2, 0.4)
    back = (gamma > corner + 1e-3) & (gamma < 2 * math.pi - corner - 1e-3)
    assert np.all(np.abs(beta[back]) < ANGLE_TOL)
    front_corner = math.atan2(0.4, 0.2)  # gamma of (-0.4, 0.2)
    front = (gamma < front_corner - 1e-3) | (gamma > 2 * math.pi - front_corner + 1e-3)
    assert np.all(np.abs(np.abs(beta[front]) - math.pi) < ANGLE_TOL)
    left = (gamma > front_corner + 1e-3) & (gamma < corner - 1e-3)
    assert np.all(np.abs(beta[left] + math.pi / 2) < ANGLE_TOL)  # inward normal +x: -90 deg


convex_shapes = st.lists(
    st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)), min_size=3, max_size=12
)


@settings(max_examples=200)
@given(convex_shapes, st.floats(-math.pi, math.pi), st.floats(0.1, 3.0), st.floats(0.0, 0.3))
def test_random_convex_shapes_points_in_region(points, y_angle, mu, dg):
    pts = np.array(points)
    try:
        hull = ConvexHull(pts)
    except Exception:
        return
    poly = pts[hull.vertices]
    if hull.volume < 1e-3 or min(np.linalg.norm(poly - np.roll(poly, 1, axis=0), axis=1)) < 1e-3:
        return
    c = poly.mean(axis=0)
    y = rotate(np.array([0.0, 1.0]), y_angle)
    try:
        pp = pushing_points(poly, c, y, mu=mu, delta_gamma=dg)
    except NoPushingRegionError:
        return
    except ContourError:  # hull vertices within the collinearity tolerance
        return
    assert 0.0 < pp.gamma_min <= pp.gamma_L < pp.gamma_R <= pp.gamma_max < 2 * math.pi
    assert abs(pp.gamma_L - pp.gamma_min - dg) < 1e-12
    for P, gamma in ((pp.P_L, pp.gamma_L), (pp.P_R, pp.gamma_R)):
        betas = edge_betas_at(poly, P, y)
        assert betas, "pushing point is not on the boundary"
        assert any(abs(b) < pp.beta_max + 1e-12 for b in betas)  # (59)
        assert abs(((signed_angle(y, P - c)) % (2 * math.pi)) - gamma) < 1e-9


def test_repeated_calls_give_fresh_polygons_and_shared_read_only_points():
    """convex_polygon and pushing_points compute once per input: a repeated call returns the
    same floats, convex_polygon a fresh writable array each time, pushing_points read-only
    arrays (shared between the calls), and a bad input fails on every call."""
    clockwise = BOX[::-1].copy()
    first, second = convex_polygon(clockwise), convex_polygon(clockwise)
    assert np.array_equal(first, second) and first is not second
    first[0, 0] = 99.0  # the caller's own copy
    assert np.array_equal(convex_polygon(clockwise), second)
    a = pushing_points(BOX, np.zeros(2), np.array([0.0, 1.0]), mu=0.5, delta_gamma=0.1)
    b = pushing_points(BOX.copy(), np.zeros(2), np.array([0.0, 1.0]), mu=0.5, delta_gamma=0.1)
    assert np.array_equal(a.P_L, b.P_L) and a.gamma_R == b.gamma_R
    with pytest.raises(ValueError):
        a.P_L[0] = 0.0
    reflex = np.array([[0.0, 0.0], [1.0, 0.0], [0.2, 0.2], [0.0, 1.0]])
    for _ in range(2):
        with pytest.raises(ContourError):
            convex_polygon(reflex)
        with pytest.raises(ContourError):
            pushing_points(reflex, np.array([0.1, 0.1]), np.array([0.0, 1.0]), mu=0.5,
                           delta_gamma=0.1)
