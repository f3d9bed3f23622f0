"""Image state of eq. (6) and the Lyapunov value of eq. (54)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pushviz_drake.core.angles import rotate, wrap_angle
from pushviz_drake.core.image_state import (
    RHO_EPS,
    ImageState,
    image_state,
    lyapunov_value,
    lyapunov_values,
)
from pushviz_drake.core.lyapunov import lyapunov_matrix

ANGLE_TOL = 1e-12
RHO_TOL = 1e-9
V_TOL = 1e-9

KHEPERA = {"k_rho": 0.2, "k_alpha": 1.0, "k_phi": 0.4}


def test_state_by_hand():
    # Goal 10 px to the right, object moving up, target direction pointing right.
    s = image_state([0.0, 0.0], [10.0, 0.0], [0.0, 1.0], [1.0, 0.0])
    assert abs(s.rho_bar - 10.0) < RHO_TOL
    assert abs(s.alpha_bar - math.pi / 2) < ANGLE_TOL  # from u = +x to y = +y
    assert abs(s.phi_bar - math.pi / 2) < ANGLE_TOL  # from y* = +x to y = +y
    assert abs(s.psi_bar) < ANGLE_TOL


def test_directions_need_not_be_unit():
    a = image_state([1.0, 2.0], [4.0, 6.0], [0.3, 0.1], [-2.0, 5.0])
    b = image_state([1.0, 2.0], [4.0, 6.0], [30.0, 10.0], [-0.2, 0.5])
    assert abs(a.rho_bar - 5.0) < RHO_TOL
    assert abs(a.alpha_bar - b.alpha_bar) < ANGLE_TOL
    assert abs(a.phi_bar - b.phi_bar) < ANGLE_TOL


def test_goal_behind_alpha_is_plus_pi():
    # Moving along +x with the goal straight behind: alpha = pi exactly (never -pi).
    s = image_state([0.0, 0.0], [-10.0, 0.0], [1.0, 0.0], [1.0, 0.0])
    assert abs(s.alpha_bar - math.pi) < ANGLE_TOL
    assert abs(s.phi_bar) < ANGLE_TOL
    assert abs(s.psi_bar - math.pi) < ANGLE_TOL  # wrap(0 - pi) = pi


def test_phi_wraps_at_plus_minus_pi():
    above = image_state([0.0, 0.0], [5.0, 0.0], rotate([1.0, 0.0], 1e-6), [-1.0, 0.0])
    below = image_state([0.0, 0.0], [5.0, 0.0], rotate([1.0, 0.0], -1e-6), [-1.0, 0.0])
    exact = image_state([0.0, 0.0], [5.0, 0.0], [1.0, 0.0], [-1.0, 0.0])
    assert abs(above.phi_bar - (-math.pi + 1e-6)) < 1e-9
    assert abs(below.phi_bar - (math.pi - 1e-6)) < 1e-9
    assert abs(exact.phi_bar - math.pi) < ANGLE_TOL


def test_psi_is_wrapped():
    # alpha = -170 deg, phi = +170 deg: phi - alpha = 340 deg -> psi = -20 deg.
    u = np.array([1.0, 0.0])
    y = rotate(u, math.radians(-170.0))
    y_star = rotate(y, math.radians(-170.0))
    s = image_state([0.0, 0.0], u * 7.0, y, y_star)
    assert abs(s.alpha_bar - math.radians(-170.0)) < 1e-12
    assert abs(s.phi_bar - math.radians(170.0)) < 1e-12
    assert abs(s.psi_bar - math.radians(-20.0)) < 1e-12


def test_on_goal_alpha_is_zero():
    s = image_state([3.0, 4.0], [3.0, 4.0 + 0.5 * RHO_EPS], [0.0, 1.0], [1.0, 0.0])
    assert s.rho_bar < RHO_EPS
    assert s.alpha_bar == 0.0
    assert abs(s.psi_bar - s.phi_bar) < ANGLE_TOL


def test_non_finite_points_rejected():
    with pytest.raises(ValueError):
        image_state([0.0, np.nan], [1.0, 0.0], [0.0, 1.0], [0.0, 1.0])


points = st.tuples(st.floats(-500, 500), st.floats(-500, 500))
angles = st.floats(-math.pi, math.pi)


@given(points, points, angles, angles, angles, points)
def test_invariant_under_rigid_image_motion(G, G_star, ty, ty_star, rot, shift):
    G, G_star, shift = np.array(G), np.array(G_star), np.array(shift)
    if np.linalg.norm(G_star - G) < 1e-3:
        return
    y, y_star = rotate([1.0, 0.0], ty), rotate([1.0, 0.0], ty_star)
    a = image_state(G, G_star, y, y_star)
    b = image_state(
        rotate(G, rot) + shift, rotate(G_star, rot) + shift, rotate(y, rot), rotate(y_star, rot)
    )
    assert abs(a.rho_bar - b.rho_bar) < 1e-9 * max(1.0, a.rho_bar)
    assert abs(wrap_angle(a.alpha_bar - b.alpha_bar)) < 1e-9
    assert abs(wrap_angle(a.phi_bar - b.phi_bar)) < 1e-9
    assert -math.pi < a.psi_bar <= math.pi
    assert abs(wrap_angle(a.psi_bar - (a.phi_bar - a.alpha_bar))) < 1e-12


def test_lyapunov_value_matches_quadratic_form():
    s = ImageState(rho_bar=120.0, alpha_bar=0.4, phi_bar=-1.1, psi_bar=wrap_angle(-1.5))
    P = lyapunov_matrix(**KHEPERA)
    x = np.array([120.0, 0.4, -1.1])
    assert abs(lyapunov_value(s, **KHEPERA) - x @ P @ x) < V_TOL * (x @ P @ x)
    # Eq. (55): with T = I, p12 = p13 = 0.
    p = P
    v55 = p[0, 0] * 120.0**2 + p[2, 2] * 1.1**2 + p[1, 1] * 0.4**2 + 2 * p[1, 2] * 0.4 * -1.1
    assert abs(lyapunov_value(s, **KHEPERA) - v55) < V_TOL * v55


def test_lyapunov_value_zero_only_at_goal():
    assert lyapunov_value(ImageState(0.0, 0.0, 0.0, 0.0), **KHEPERA) == 0.0
    assert lyapunov_value(ImageState(0.0, 0.0, math.pi, math.pi), **KHEPERA) > 0.0


def test_lyapunov_value_rejects_gains_violating_29():
    with pytest.raises(ValueError):
        lyapunov_value(ImageState(1.0, 0.0, 0.0, 0.0), k_rho=0.5, k_alpha=0.6, k_phi=0.4)


def test_lyapunov_values_of_a_run_equal_the_per_row_value_bit_for_bit():
    rng = np.random.default_rng(7)
    states = np.column_stack(
        [rng.uniform(0.0, 400.0, 500), rng.uniform(-np.pi, np.pi, (500, 3))]
    )
    gains = dict(k_rho=0.2, k_alpha=1.0, k_phi=0.4)
    expected = [lyapunov_value(ImageState(*row), **gains) for row in states.tolist()]
    assert np.array_equal(lyapunov_values(states, **gains), expected)
