"""Tests of the Sec. 3.2-3.5 analysis: T factors, P, eigenvalues and the gain conditions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pushviz_drake.core.camera_model import PinholeCamera, plane_to_image_homography
from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.direction import select_motion_direction
from pushviz_drake.core.homography import map_direction
from pushviz_drake.core.image_state import image_state
from pushviz_drake.core.lyapunov import lyapunov_matrix, solve_lyapunov, system_matrix
from pushviz_drake.core.paper_sec35 import (
    PAPER_SEC35_GAINS,
    PAPER_SEC35_REFERENCE,
    PAPER_SEC35_START,
    PAPER_SEC35_TARGET,
    PAPER_SEC35_WORKSPACE,
    paper_sec35_camera,
)
from pushviz_drake.core.stability_analysis import analyze_run, analyze_workspace
from pushviz_drake.core.stability_bounds import (
    AnalysisSettings,
    PlanarPose,
    TBounds,
    Workspace,
    forward_motion_mask,
    sample_workspace,
    state_samples,
)
from pushviz_drake.core.stability_conditions import (
    condition_26,
    condition_30,
    condition_45,
    condition_46,
    eigenvalues_48,
    lambda_max_P_lower_bound,
    lyapunov_residual,
    report_from_bounds,
)
from pushviz_drake.core.stability_run import simulate_closed_loop
from pushviz_drake.core.unicycle import pose_matrix
from pushviz_drake.evaluation.stability_report import format_stability_report

LYAPUNOV_TOL = 1e-9  # residual of A^T P + P A + I relative to |P|
EIG_TOL = 1e-9
ANGLE_TOL = 1e-9  # rad
THRESHOLD_STEP = 1e-6  # relative step either side of a condition's threshold
CONVERGED_RHO_BAR = 0.05  # px: stop threshold of the closed-loop run
PAPER_T_RHO_REL_TOL = 0.05  # our T_rho along the Sec. 3.5 run vs the printed one


@st.composite
def gains_and_T(draw, with_T0=True):
    """Gains and T values with N of (32) > 0, i.e. condition (29) holds."""
    k_rho = draw(st.floats(0.01, 2.0))
    k_phi = draw(st.floats(0.01, 2.0))
    T = dict(
        T_rho=draw(st.floats(0.05, 5.0)),
        T_alpha=draw(st.floats(0.3, 3.0)),
        T_phi=draw(st.floats(0.3, 3.0)),
        T_0=draw(st.floats(-5.0, 5.0)) if with_T0 else 0.0,
    )
    surplus = draw(st.floats(0.01, 3.0))
    k_alpha = (T["T_phi"] * k_phi + T["T_rho"] * k_rho + surplus) / T["T_alpha"]
    return Gains(k_rho=k_rho, k_alpha=k_alpha, k_phi=k_phi), T


@settings(max_examples=200, deadline=None)
@given(gains_and_T())
def test_numeric_P_solves_the_lyapunov_equation(gT):
    g, T = gT
    A = system_matrix(**g.as_kwargs(), **T)
    P = solve_lyapunov(A)
    assert lyapunov_residual(A, P) <= LYAPUNOV_TOL * max(1.0, np.abs(P).max())
    assert np.allclose(P, P.T)
    assert np.linalg.eigvalsh(P).min() > 0.0  # (29) holds, so P > 0


@settings(max_examples=200, deadline=None)
@given(gains_and_T(with_T0=False))
def test_printed_P_of_31_is_exact_when_T0_is_zero(gT):
    g, T = gT
    A = system_matrix(**g.as_kwargs(), **T)
    P = lyapunov_matrix(**g.as_kwargs(), **T)
    assert lyapunov_residual(A, P) <= LYAPUNOV_TOL * max(1.0, np.abs(P).max())
    assert np.allclose(P, solve_lyapunov(A), rtol=1e-9, atol=1e-12)


def test_printed_P_of_31_is_wrong_in_p12_p13_when_T0_is_nonzero():
    g = PAPER_SEC35_GAINS
    T = dict(T_rho=0.247, T_alpha=0.885, T_phi=1.043, T_0=2.546)  # the paper's numbers
    A = system_matrix(**g.as_kwargs(), **T)
    printed, exact = lyapunov_matrix(**g.as_kwargs(), **T), solve_lyapunov(A)
    diff = np.abs(printed - exact) / np.abs(exact).max()
    wrong = diff > 1e-6
    assert wrong[0, 1] and wrong[0, 2] and wrong[1, 0] and wrong[2, 0]
    assert not wrong[np.ix_([1, 2], [1, 2])].any() and not wrong[0, 0]
    assert lyapunov_residual(A, printed) > 1e-3


@settings(max_examples=200, deadline=None)
@given(gains_and_T())
def test_eigenvalues_48_are_those_of_A(gT):
    g, T = gT
    A = system_matrix(**g.as_kwargs(), **T)
    ours = eigenvalues_48(T, g)
    # Same multiset of eigenvalues <=> same characteristic polynomial (robust to ordering).
    scale = 1.0 + np.abs(np.linalg.eigvals(A)).max() ** 3
    assert np.allclose(np.poly(ours), np.poly(A), atol=EIG_TOL * scale)


@settings(max_examples=300, deadline=None)
@given(gains_and_T())
def test_condition_30_can_never_hold(gT):
    """4 k_rho T_rho lambda_max(P) >= 4 k_rho T_rho p22 > 2 whenever (29) holds."""
    g, T = gT
    P = solve_lyapunov(system_matrix(**g.as_kwargs(), **T))
    lam = float(np.linalg.eigvalsh(P).max())
    p22 = lambda_max_P_lower_bound(T, g)
    assert P[1, 1] == pytest.approx(p22, rel=1e-8)
    assert lam >= p22 * (1.0 - 1e-12)
    assert 4.0 * g.k_rho * T["T_rho"] * lam > 2.0


BOUNDS = TBounds(T_rho=(0.2, 0.25), T_alpha=(0.8, 1.1), T_phi=(0.85, 1.05), T_0=(-0.01, 0.02))


def _flips(margin_of, threshold):
    below = margin_of(threshold * (1.0 - THRESHOLD_STEP))
    at = margin_of(threshold)
    above = margin_of(threshold * (1.0 + THRESHOLD_STEP))
    return below, at, above


def test_condition_26_changes_sign_at_its_k_alpha_threshold():
    k_rho, k_phi = 0.2, 0.4
    k_star = (BOUNDS.T_phi[1] * k_phi + BOUNDS.T_rho[1] * k_rho) / BOUNDS.T_alpha[0]
    below, at, above = _flips(
        lambda k: condition_26(BOUNDS, Gains(k_rho, k, k_phi)).margin, k_star
    )
    assert below < 0.0 < above
    assert abs(at) < 1e-12
    assert not condition_26(BOUNDS, Gains(k_rho, k_star * (1 - THRESHOLD_STEP), k_phi)).satisfied
    assert condition_26(BOUNDS, Gains(k_rho, k_star * (1 + THRESHOLD_STEP), k_phi)).satisfied


def test_condition_46_changes_sign_at_its_k_alpha_threshold():
    k_rho, k_phi = 0.2, 0.4
    k_star = 2.0 * (k_rho * BOUNDS.T_rho[0] + k_phi * BOUNDS.T_phi[0]) / BOUNDS.T_alpha[1]
    below, at, above = _flips(
        lambda k: condition_46(BOUNDS, Gains(k_rho, k, k_phi)).margin, k_star
    )
    assert below > 0.0 > above  # (46) bounds k_alpha from above
    assert abs(at) < 1e-12


def test_condition_30_changes_sign_at_its_lambda_threshold():
    g = PAPER_SEC35_GAINS
    lam_star = 1.0 / (4.0 * g.k_rho * BOUNDS.T_rho[1])
    below, at, above = _flips(lambda lam: condition_30(BOUNDS, g, lam).margin, lam_star)
    assert below > 0.0 > above
    assert abs(at) < 1e-12


def test_condition_45_changes_sign_at_its_epsilon_threshold():
    g = Gains(0.2, 0.7, 0.4)
    rho_bar_plus, r_bar = 400.0, 10.0
    X = BOUNDS.T_rho[0] * g.k_rho * rho_bar_plus / r_bar
    assert X > g.k_alpha
    eps_star = 0.5 * math.pi * abs(2 * g.k_phi - g.k_alpha) / (X - g.k_alpha)
    below, at, above = _flips(
        lambda e: condition_45(BOUNDS, g, rho_bar_plus=rho_bar_plus, r_bar=r_bar,
                               epsilon_alpha=e).margin,
        eps_star,
    )
    assert below < 0.0 < above
    assert abs(at) < 1e-12


def test_report_from_bounds_uses_the_worst_case_of_26():
    g = PAPER_SEC35_GAINS
    rep = report_from_bounds(BOUNDS, g, rho_bar_plus=250.0)
    assert rep.T_worst == dict(T_rho=0.25, T_alpha=0.8, T_phi=1.05, T_0=0.02)
    assert np.allclose(rep.A, system_matrix(**g.as_kwargs(), **rep.T_worst))
    assert rep.residual_numeric < LYAPUNOV_TOL * np.abs(rep.P_numeric).max()
    assert rep.lambda_max_P >= rep.lambda_max_P_worst
    assert "(30)" in rep.failed and not rep.all_satisfied
    assert rep.condition("(26)").satisfied == (rep.condition("(26)").margin > 0)


# ------------------------------------------------------------------------------------------
# T factors from geometry
# ------------------------------------------------------------------------------------------


def _oblique_H():
    return plane_to_image_homography(paper_sec35_camera())


def test_state_samples_agree_with_image_state_and_map_direction():
    H = _oblique_H()
    rng = np.random.default_rng(3)
    G = rng.uniform([-0.6, -0.1], [0.1, 1.1], size=(20, 2))
    theta = rng.uniform(-np.pi, np.pi, 20)
    theta_star = rng.uniform(-np.pi, np.pi, 20)
    s = state_samples(H, G, [0.0, 0.0], theta, theta_star)
    for i in range(20):
        Gb = (H @ [*G[i], 1.0])
        Gb = Gb[:2] / Gb[2]
        Gb_star = H[:2, 2] / H[2, 2]
        yb = map_direction(H, G[i], [math.cos(theta[i]), math.sin(theta[i])])
        yb_star = map_direction(H, [0.0, 0.0], [math.cos(theta_star[i]), math.sin(theta_star[i])])
        ref = image_state(Gb, Gb_star, yb, yb_star)
        assert s.rho_bar[i] == pytest.approx(ref.rho_bar, rel=1e-9)
        assert s.alpha_bar[i] == pytest.approx(ref.alpha_bar, abs=ANGLE_TOL)
        assert s.phi_bar[i] == pytest.approx(ref.phi_bar, abs=ANGLE_TOL)
        assert s.psi_bar[i] == pytest.approx(ref.psi_bar, abs=ANGLE_TOL)


@pytest.mark.parametrize("split", ["paper", "offset"])
def test_nadir_camera_gives_T_identity_and_constant_scale(split):
    height, f = 2.5, 800.0
    camera = PinholeCamera.from_look_at(position=[0.1, 0.2, height], look_at=[0.1, 0.2, 0.0],
                                        width=640, height=480, fx=f)
    H = plane_to_image_homography(camera)
    ws = Workspace(x_range=(-0.5, 0.5), y_range=(-0.5, 0.5), yaw_range=(-math.pi, math.pi))
    cfg = AnalysisSettings(phi_split=split, num_samples=2000, forward_only=False)
    s = sample_workspace(H, ws, cfg)
    scale = f / height * cfg.length_unit  # px per length unit
    assert np.nanmax(np.abs(s.T_rho - scale)) < 1e-9 * scale
    assert np.nanmax(np.abs(s.T_alpha - 1.0)) < 1e-9
    regular = np.abs(s.phi) > math.radians(2.0)  # away from the threshold and +-pi wrap
    regular &= np.abs(s.phi) < math.pi - 1e-6
    assert np.max(np.abs(s.T_phi[regular] - 1.0)) < 1e-9
    assert np.max(np.abs(s.T_0)) < 1e-12


def test_offset_split_reconstructs_phi_bar_and_keeps_signs():
    H = _oblique_H()
    cfg = AnalysisSettings(phi_split="offset", num_samples=5000)
    s = sample_workspace(H, PAPER_SEC35_WORKSPACE, cfg)
    recon = s.T_0 * s.rho + s.T_phi * s.phi
    err = np.angle(np.exp(1j * (recon - s.phi_bar)))  # equal modulo 2 pi
    ok = np.isfinite(err)
    assert ok.mean() > 0.99
    assert np.max(np.abs(err[ok])) < ANGLE_TOL
    assert np.nanmin(s.T_phi) > 0.0  # (11) holds with this split
    assert np.nanmin(s.T_alpha) > 0.0 and np.nanmin(s.T_rho) > 0.0  # (9), (10)
    assert np.all(forward_motion_mask(s))


def test_paper_split_follows_22_23():
    H = _oblique_H()
    cfg = AnalysisSettings(phi_split="paper", phi_0=math.radians(2.0), num_samples=5000)
    s = sample_workspace(H, PAPER_SEC35_WORKSPACE, cfg)
    regular = np.abs(s.phi) >= cfg.phi_0
    assert np.allclose(s.T_phi[regular], s.phi_bar[regular] / s.phi[regular])
    assert np.all(s.T_0[regular] == 0.0)
    singular = s.case == 1
    assert singular.any()
    assert np.allclose(s.T_0[singular] * s.rho[singular], s.phi_bar[singular])


def test_workspace_behind_the_camera_is_rejected():
    camera = PinholeCamera.from_look_at(position=[0.0, 0.0, 1.0], look_at=[1.0, 0.0, 0.0],
                                        width=100, height=100, fx=100.0)
    H = plane_to_image_homography(camera)
    ws = Workspace(x_range=(-3.0, -2.0), y_range=(0.0, 1.0), yaw_range=(0.0, 1.0),
                   target=PlanarPose(-2.5, 0.5, 0.0))
    with pytest.raises(ValueError, match="in front"):
        sample_workspace(H, ws)


def test_sampling_is_seeded():
    H = _oblique_H()
    a = sample_workspace(H, PAPER_SEC35_WORKSPACE, AnalysisSettings(num_samples=500, seed=7))
    b = sample_workspace(H, PAPER_SEC35_WORKSPACE, AnalysisSettings(num_samples=500, seed=7))
    c = sample_workspace(H, PAPER_SEC35_WORKSPACE, AnalysisSettings(num_samples=500, seed=8))
    assert np.array_equal(a.T_rho, b.T_rho, equal_nan=True)
    assert not np.array_equal(a.rho, c.rho)


# ------------------------------------------------------------------------------------------
# Closed loop and the Sec. 3.5 scenario
# ------------------------------------------------------------------------------------------


def _grid_beta(H, start, target, gains):
    """Body angle of the analysis' motion direction (the grid search of (53))."""
    return select_motion_direction(
        H @ pose_matrix((start.x, start.y, start.yaw)),
        H @ pose_matrix((target.x, target.y, target.yaw)),
        gains, search="grid",
    ).angle


def test_motion_direction_meets_forward_condition_42():
    H = _oblique_H()
    beta = _grid_beta(H, PAPER_SEC35_START, PAPER_SEC35_TARGET, PAPER_SEC35_GAINS)
    s = state_samples(H, [PAPER_SEC35_START.x, PAPER_SEC35_START.y], [0.0, 0.0],
                      PAPER_SEC35_START.yaw + beta, beta)
    assert forward_motion_mask(s)[0]
    assert np.sign(s.alpha_bar[0]) == np.sign(s.phi_bar[0])  # (57): alpha between 0 and phi
    assert abs(s.alpha_bar[0]) < abs(s.phi_bar[0])


def test_closed_loop_from_the_sec35_start_parks_the_object():
    H = _oblique_H()
    run = simulate_closed_loop(H, PAPER_SEC35_GAINS, PAPER_SEC35_START, PAPER_SEC35_TARGET)
    assert run.converged
    final = run.pose[-1]
    assert math.hypot(final[0], final[1]) < 1e-3  # m
    assert abs(math.remainder(final[2], 2 * math.pi)) < math.radians(0.5)
    assert run.v.min() > 0.0  # forward motion only


def test_sec35_run_report_matches_the_paper_where_it_can():
    H = _oblique_H()
    cfg = AnalysisSettings(phi_split="offset")
    rep, run = analyze_run(H, PAPER_SEC35_START, PAPER_SEC35_TARGET, PAPER_SEC35_GAINS, cfg,
                           reference=PAPER_SEC35_REFERENCE)
    paper = PAPER_SEC35_REFERENCE.bounds
    assert rep.bounds.T_rho[1] == pytest.approx(paper.T_rho[1], rel=PAPER_T_RHO_REL_TOL)
    assert rep.bounds.T_rho[0] == pytest.approx(paper.T_rho[0], rel=PAPER_T_RHO_REL_TOL)
    for c in ("(9)-(11)", "(26)", "(29)", "(46)"):
        assert rep.condition(c).satisfied, c
    assert not rep.condition("(30)").satisfied  # never satisfiable, see above
    assert rep.lambda_max_P > 100.0 * PAPER_SEC35_REFERENCE.lambda_max_P
    text = format_stability_report(rep)
    for label in ("(26)", "(29)", "(30)", "(45)", "(46)", "paper min"):
        assert label in text


def test_sec35_workspace_report_is_reproducible_and_complete():
    H = _oblique_H()
    cfg = AnalysisSettings(num_samples=3000)
    a = analyze_workspace(H, PAPER_SEC35_WORKSPACE, PAPER_SEC35_GAINS, cfg)
    b = analyze_workspace(H, PAPER_SEC35_WORKSPACE, PAPER_SEC35_GAINS, cfg)
    assert a.bounds == b.bounds
    labels = [c.label for c in a.conditions]
    assert labels == ["(9)-(11)", "(26)", "(29)", "(30)", "(45)", "(46)"]
    assert a.all_satisfied == (not a.failed)
    rb_plus = state_samples(H, [PAPER_SEC35_START.x, PAPER_SEC35_START.y], [0.0, 0.0],
                            PAPER_SEC35_START.yaw, 0.0).rho_bar[0]
    assert a.rho_bar_plus == pytest.approx(rb_plus)


def _nadir_H(px_per_mm=1.0):
    height = 3.0
    camera = PinholeCamera.from_look_at(position=[-0.25, 0.5, height], look_at=[-0.25, 0.5, 0.0],
                                        width=640, height=640, fx=px_per_mm * 1e3 * height)
    return plane_to_image_homography(camera)


@pytest.mark.parametrize("k_alpha, converges", [(0.45, False), (0.7, True)])
def test_closed_loop_convergence_follows_condition_29_for_an_undistorted_camera(
    k_alpha, converges
):
    """T = I (nadir camera, 1 px/mm): (29) reads k_alpha > k_phi + k_rho = 0.6."""
    H = _nadir_H()
    g = Gains(0.2, k_alpha, 0.4)
    run = simulate_closed_loop(H, g, PAPER_SEC35_START, PAPER_SEC35_TARGET, t_final=300.0)
    assert run.converged is converges
    s = state_samples(H, run.pose[-1, :2], [0.0, 0.0], run.theta[-1], run.beta)
    if converges:
        assert abs(s.phi[0]) < 1e-2  # rad: parked in orientation too
    else:
        assert abs(s.phi[0]) > 0.1  # the (alpha, phi) spiral grows


def test_motion_direction_is_defined_when_29_fails_at_T_identity():
    H = _oblique_H()
    g = Gains(0.2, 0.45, 0.4)  # k_alpha < k_phi + k_rho
    beta = _grid_beta(H, PAPER_SEC35_START, PAPER_SEC35_TARGET, g)
    s = state_samples(H, [PAPER_SEC35_START.x, PAPER_SEC35_START.y], [0.0, 0.0],
                      PAPER_SEC35_START.yaw + beta, beta)
    assert forward_motion_mask(s)[0]
