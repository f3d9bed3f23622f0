"""The direction to push (Sec. 4): eq. (57) and the constrained problem (53)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pushviz_drake.core.angles import signed_angle, wrap_angle
from pushviz_drake.core.camera_model import PinholeCamera, plane_to_image_homography
from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.direction import (
    DirectionChoice,
    direction_from_alpha,
    optimal_alpha,
    select_alpha,
    select_motion_direction,
)
from pushviz_drake.core.homography import apply_homography, map_direction
from pushviz_drake.core.image_state import image_state, lyapunov_value
from pushviz_drake.core.lyapunov import lyapunov_matrix
from pushviz_drake.core.unicycle import pose_matrix

ANGLE_TOL = 1e-12
CONSTRAINT_TOL = 1e-12
GRID_TOL = 2e-5  # rad: spacing of the brute-force grids below

GAIN_SETS = [
    (0.2, 1.0, 0.4),  # Khepera
    (0.03, 0.15, 0.05),  # Kuka
    (0.2, 0.7, 0.4),  # Sec. 3.5
    (0.01, 5.0, 0.1),
    (0.45, 1.0, 0.5),
    (1.0, 10.0, 8.0),
]


def v_of_alpha(alpha, phi, gains, rho=37.0):
    """V(x̄) = x̄ᵀ P x̄ of (54) with P of (31) at T = I, vectorised over alpha."""
    k_rho, k_alpha, k_phi = gains
    P = lyapunov_matrix(k_rho=k_rho, k_alpha=k_alpha, k_phi=k_phi)
    alpha = np.asarray(alpha, dtype=float)
    x = np.stack([np.full_like(alpha, rho), alpha, np.full_like(alpha, phi)], axis=-1)
    return np.einsum("...i,ij,...j->...", x, P, x)


def kw(gains):
    return dict(zip(("k_rho", "k_alpha", "k_phi"), gains, strict=True))


@pytest.mark.parametrize("gains", GAIN_SETS)
@pytest.mark.parametrize("phi", [-3.0, -1.2, -0.1, 0.0, 0.5, 2.0, math.pi])
def test_57_is_argmin_of_55_on_a_dense_grid(gains, phi):
    grid = np.linspace(-2 * math.pi, 2 * math.pi, 628_319)
    best = grid[np.argmin(v_of_alpha(grid, phi, gains))]
    assert abs(optimal_alpha(phi, **kw(gains)) - best) < GRID_TOL


@pytest.mark.parametrize("gains", GAIN_SETS)
def test_57_matches_p22_p23_of_31(gains):
    P = lyapunov_matrix(**kw(gains))
    assert P[1, 1] > 0.0 and P[1, 2] < 0.0  # convex in alpha, optimum between 0 and phi
    assert abs(optimal_alpha(1.0, **kw(gains)) - (-P[1, 2] / P[1, 1])) < 1e-12


gain_triples = st.tuples(st.floats(1e-3, 10.0), st.floats(1e-3, 10.0), st.floats(1e-3, 10.0)).map(
    lambda t: (t[0], t[0] + t[2] + t[1], t[2])
)  # k_alpha > k_rho + k_phi: (29) holds


@given(gain_triples)
def test_optimum_ratio_in_open_unit_interval(gains):
    c = optimal_alpha(1.0, **kw(gains))
    assert 0.0 < c < 1.0


@given(
    st.floats(-math.pi, math.pi),
    gain_triples,
    st.floats(0.0, math.radians(45.0)),
)
def test_constrained_choice_never_violates_42_when_feasible(phi, gains, margin):
    choice = select_alpha(phi, margin=margin, **kw(gains))
    a = math.pi / 2 - margin
    phi_w = wrap_angle(phi)
    assert choice.feasible == (abs(phi_w) <= 2 * a)
    if choice.feasible:
        assert abs(choice.alpha_bar) <= a + CONSTRAINT_TOL
        assert abs(wrap_angle(phi_w - choice.alpha_bar)) <= a + CONSTRAINT_TOL
        assert choice.lower - CONSTRAINT_TOL <= choice.alpha_bar <= choice.upper + CONSTRAINT_TOL
    else:
        assert abs(choice.alpha_bar - phi_w / 2) < ANGLE_TOL
        assert choice.lower > choice.upper


@pytest.mark.parametrize("gains", GAIN_SETS[:3])
@pytest.mark.parametrize("margin", [0.0, math.radians(5.0), math.radians(30.0)])
@pytest.mark.parametrize("phi", [-math.pi, -2.9, -2.0, -0.7, 0.0, 1.0, 2.5, 3.0, math.pi])
def test_constrained_choice_is_the_brute_force_optimum(gains, margin, phi):
    """Brute force over alpha in (-pi, pi] with the wrapped constraint (42) checked directly."""
    a = math.pi / 2 - margin
    choice = select_alpha(phi, margin=margin, **kw(gains))
    grid = np.linspace(-math.pi, math.pi, 400_001)
    phi_w = wrap_angle(phi)
    ok = (np.abs(grid) <= a + 1e-9) & (np.abs(wrap_angle(phi_w - grid)) <= a + 1e-9)
    if not ok.any():
        assert not choice.feasible
        return
    assert choice.feasible
    values = v_of_alpha(grid[ok], phi_w, gains)
    best = grid[ok][np.argmin(values)]
    assert abs(choice.alpha_bar - best) < GRID_TOL
    assert v_of_alpha(choice.alpha_bar, phi_w, gains) <= values.min() + 1e-9


def test_goal_behind_exact_pi():
    k = kw(GAIN_SETS[0])
    for phi in (math.pi, -math.pi):  # the same angle
        choice = select_alpha(phi, **k)
        assert choice.feasible
        assert abs(choice.alpha_bar - math.pi / 2) < ANGLE_TOL
        assert abs(choice.lower - math.pi / 2) < ANGLE_TOL
        assert abs(choice.upper - math.pi / 2) < ANGLE_TOL


def test_goal_behind_with_margin_is_infeasible_but_returns():
    k = kw(GAIN_SETS[0])
    m = math.radians(5.0)
    choice = select_alpha(math.radians(-179.0), margin=m, **k)
    assert isinstance(choice, DirectionChoice)
    assert not choice.feasible
    assert abs(choice.alpha_bar - math.radians(-89.5)) < ANGLE_TOL
    # Just inside the feasible band: |phi| = pi - 2 margin.
    edge = select_alpha(math.pi - 2 * m, margin=m, **k)
    assert edge.feasible
    assert abs(edge.alpha_bar - (math.pi / 2 - m)) < 1e-12


def test_unconstrained_optimum_kept_when_inside():
    k = kw(GAIN_SETS[0])
    choice = select_alpha(0.8, **k)
    assert choice.alpha_bar == choice.alpha_unconstrained == optimal_alpha(0.8, **k)
    # Khepera, phi = 170 deg: (57) gives 131.6 deg, clipped to 90 deg.
    big = select_alpha(math.radians(170.0), **k)
    assert abs(big.alpha_unconstrained - math.radians(170.0) * 0.96 / 1.24) < 1e-12
    assert abs(big.alpha_bar - math.pi / 2) < ANGLE_TOL


def test_select_alpha_wraps_phi():
    k = kw(GAIN_SETS[0])
    a = select_alpha(0.5 + 2 * math.pi, **k)
    b = select_alpha(0.5, **k)
    assert abs(a.alpha_bar - b.alpha_bar) < 1e-12


def test_select_alpha_rejects_bad_inputs():
    with pytest.raises(ValueError):
        select_alpha(0.1, k_rho=0.5, k_alpha=0.8, k_phi=0.4)  # (29) fails
    with pytest.raises(ValueError):
        select_alpha(0.1, margin=-0.1, **kw(GAIN_SETS[0]))
    with pytest.raises(ValueError):
        select_alpha(0.1, margin=math.pi / 2, **kw(GAIN_SETS[0]))


@given(
    st.tuples(st.floats(-500, 500), st.floats(-500, 500)),
    st.tuples(st.floats(-500, 500), st.floats(-500, 500)),
    st.floats(-math.pi, math.pi),
)
def test_direction_from_alpha_realises_alpha(G, G_star, alpha):
    G, G_star = np.array(G), np.array(G_star)
    if np.linalg.norm(G_star - G) < 1e-3:
        return
    y = direction_from_alpha(G, G_star, alpha)
    assert abs(np.linalg.norm(y) - 1.0) < 1e-12
    assert abs(wrap_angle(signed_angle(G_star - G, y) - alpha)) < 1e-9


def test_direction_from_alpha_goal_behind_and_coincident():
    y = direction_from_alpha([0.0, 0.0], [10.0, 0.0], math.pi)
    assert np.allclose(y, [-1.0, 0.0], atol=1e-12)
    with pytest.raises(ValueError, match="coincide"):
        direction_from_alpha([1.0, 1.0], [1.0, 1.0], 0.3)


# ------------------------------------------------------------------------------------------
# select_motion_direction: (53) solved in the image, two searches
# ------------------------------------------------------------------------------------------


def _perspective_H():
    camera = PinholeCamera.from_look_at(position=(-2.0, 1.0, 2.0), look_at=(-0.25, 0.5, 0.0),
                                        roll=0.0, width=640, height=640, fx=750.0, fy=750.0)
    return plane_to_image_homography(camera)


def test_fixed_point_and_grid_searches_agree_to_the_grid_resolution():
    H = _perspective_H()
    H0, H1 = H @ pose_matrix((-0.5, 1.0, math.radians(45.0))), H @ pose_matrix((0.0, 0.0, 0.0))
    gains = Gains(k_rho=0.2, k_alpha=0.7, k_phi=0.4)
    fixed = select_motion_direction(H0, H1, gains, iterations=50, tolerance=1e-14)
    grid = select_motion_direction(H0, H1, gains, search="grid", grid=3600)
    assert fixed.choice is not None and grid.choice is None
    assert abs(np.linalg.norm(fixed.y_O) - 1.0) < 1e-12
    assert grid.y_O == pytest.approx([math.cos(grid.angle), math.sin(grid.angle)])
    # Both solve (53); the fixed point minimises V of (54) over alpha_bar with phi_bar frozen,
    # the grid minimises V itself, phi_bar's dependence on the direction included. Under this
    # perspective they differ by about 2 deg, and the grid's V is the smaller.
    assert abs(wrap_angle(fixed.angle - grid.angle)) < math.radians(3.0)
    assert _V(H0, H1, grid.y_O, gains) < _V(H0, H1, fixed.y_O, gains)


def _V(H0, H1, y_O, gains):
    origin = np.zeros(2)
    state = image_state(
        apply_homography(H0, origin), apply_homography(H1, origin),
        map_direction(H0, origin, y_O), map_direction(H1, origin, y_O),
    )
    return lyapunov_value(state, **gains.as_kwargs())


def test_fixed_point_search_stops_early_only_with_a_tolerance():
    H = _perspective_H()
    H0, H1 = H @ pose_matrix((-0.5, 1.0, math.radians(45.0))), H @ pose_matrix((0.0, 0.0, 0.0))
    gains = Gains(k_rho=0.2, k_alpha=0.7, k_phi=0.4)
    one = select_motion_direction(H0, H1, gains, iterations=1)
    many = select_motion_direction(H0, H1, gains, iterations=40, tolerance=1e-12)
    more = select_motion_direction(H0, H1, gains, iterations=80, tolerance=1e-12)
    assert abs(wrap_angle(one.angle - many.angle)) > 1e-6  # one iteration is not the fixed point
    assert np.array_equal(many.y_O, more.y_O)  # stopped at the same iterate
    with pytest.raises(ValueError):
        select_motion_direction(H0, H1, gains, search="newton")
