"""The kinematic closed loop: unicycle (7) driven by (24)-(25) with direction selection (Sec. 4)."""

import math

import numpy as np
import pytest

from pushviz_drake.core.angles import signed_angle, wrap_angle
from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.direction import select_motion_direction
from pushviz_drake.core.homography import apply_homography, map_direction
from pushviz_drake.core.image_state import image_state
from pushviz_drake.core.kinematic_loop import (
    KinematicResult,
    image_features,
    measure_image_state,
    simulate_kinematic,
)
from pushviz_drake.core.unicycle import pose_matrix

KHEPERA = Gains(k_rho=0.2, k_alpha=1.0, k_phi=0.4)
BOX = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])  # 0.8 m x 0.4 m footprint
SPEED_SCALE = 0.001  # m/s per px/s
MAX_SPEED_PX = 0.1 / SPEED_SCALE  # 0.1 m/s pusher limit, in px/s
POSITION_TOL = 0.02  # m, success criterion
YAW_TOL = math.radians(2.0)  # success criterion
ANGLE_TOL = 1e-9
SPEED_TOL = 1e-12

# Sweep of 200 seeded starts (see test_sweep_success_rate). Measured on the first run of this
# configuration: 119 / 200 succeed. The failures are the starts the forward-only law cannot
# finish under the angular-speed limit (43): see the test's docstring.
MEASURED_RATE = 0.595
SWEEP_SEED = 20240601
SWEEP_N = 200


def _camera_homography(*, eye, look_at, fx, fy, cx, cy):
    """World plane z = 0 (m) -> image frame (px, y up) of a pinhole camera at ``eye``.

    Camera x is horizontal (normal to the viewing direction and world z), camera y points down
    in the image. H = diag(1, -1, 1) K [r1 r2 t], so the image frame keeps the plane's
    orientation for a camera above it.
    """
    eye = np.asarray(eye, dtype=float)
    z = np.asarray(look_at, dtype=float) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R_CW = np.stack([x, y, z])
    t = -R_CW @ eye
    K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    return np.diag([1.0, -1.0, 1.0]) @ K @ np.column_stack([R_CW[:, 0], R_CW[:, 1], t])


# Camera 1.5 m from the target, 30 deg from the vertical, 1280 x 960, fx != fy and an
# off-centre principal point: about 700 px per metre at the target.
H_PERSPECTIVE = _camera_homography(
    eye=(0.2, -0.75, 1.3), look_at=(0.0, 0.0, 0.0), fx=1050.0, fy=1040.0, cx=650.0, cy=470.0
)
H_AFFINE = np.diag([700.0, 700.0, 1.0])  # top-down, 700 px/m


def test_camera_helper_is_a_tilted_orientation_preserving_view():
    p = apply_homography(H_PERSPECTIVE, np.array([[0.0, 0.0], [0.01, 0.0], [0.0, 0.01]]))
    assert np.allclose(p[0], [650.0, -470.0])  # target at the principal point
    ex, ey = (p[1] - p[0]) / 0.01, (p[2] - p[0]) / 0.01
    assert 600.0 < np.linalg.norm(ex) < 800.0 and 400.0 < np.linalg.norm(ey) < 800.0
    assert ex[0] * ey[1] - ex[1] * ey[0] > 0.0  # orientation kept: signs of angles agree
    assert abs(H_PERSPECTIVE[2, 0]) + abs(H_PERSPECTIVE[2, 1]) > 1e-3  # really perspective


def test_pose_matrix():
    X = pose_matrix((1.0, 2.0, math.pi / 2))
    assert np.allclose(X @ [1.0, 0.0, 1.0], [1.0, 3.0, 1.0])


def _run(start, target=(0.0, 0.0, 0.0), H=H_PERSPECTIVE, **kwargs):
    args = dict(
        start=start,
        target=target,
        H=H,
        gains=KHEPERA,
        max_speed=MAX_SPEED_PX,
        speed_scale=SPEED_SCALE,
        dt=0.1,
        duration=120.0,
    )
    if "footprint_O" not in kwargs and "r_left" not in kwargs:
        kwargs.update(r_left=230.0, r_right=230.0, r_left_x=-190.0, r_right_x=190.0)
    args.update(kwargs)
    return simulate_kinematic(**args)


def test_affine_camera_measures_the_scaled_world_state():
    """With H = diag(s, s, 1) the image state is T x with T = diag(s, 1, 1) (Prop. 1, T_0 = 0)."""
    start = (-0.3, 0.4, 0.7)
    y_O = np.array([0.6, 0.8])
    res = _run(start, H=H_AFFINE, y_O=y_O, duration=0.1)
    rho, alpha, phi, psi = res.image_states[0]
    y_world = pose_matrix(start)[:2, :2] @ y_O
    u = -np.array(start[:2])
    assert abs(rho - 700.0 * 0.5) < 1e-9
    assert abs(alpha - signed_angle(u, y_world)) < ANGLE_TOL
    assert abs(phi - 0.7) < ANGLE_TOL  # the target yaw is 0
    assert abs(wrap_angle(psi - (phi - alpha))) < ANGLE_TOL


def test_straight_approach_converges_and_uses_speed_scale():
    res = _run((-0.5, 0.0, 0.0), H=H_AFFINE, y_O=(1.0, 0.0))
    assert isinstance(res, KinematicResult)
    assert res.converged and res.termination == "converged"
    assert res.position_error < 1.0 / 700.0 and abs(res.yaw_error) < ANGLE_TOL  # rho_tol 1 px
    assert np.all(np.abs(res.poses[:, 1]) < 1e-12) and np.all(np.abs(res.poses[:, 2]) < 1e-12)
    assert np.all(np.diff(res.image_states[:, 0]) < 0.0)  # rho_bar decreases monotonically
    dx = res.poses[1, 0] - res.poses[0, 0]
    assert abs(dx - res.v[0] * SPEED_SCALE * 0.1) < 1e-15
    # rho_bar = 350 px -> v = 70 px/s, below the 100 px/s limit: no saturation at the start.
    assert abs(res.v[0] - 0.2 * 350.0) < 1e-9 and res.scale[0] == 1.0


def test_selected_direction_realises_the_chosen_alpha():
    start = (0.6, -0.3, 2.0)
    margin = math.radians(5.0)
    found = select_motion_direction(
        H_PERSPECTIVE @ pose_matrix(start), H_PERSPECTIVE @ pose_matrix((0.0, 0.0, 0.0)),
        KHEPERA, margin=margin, iterations=5, tolerance=1e-12,
    )
    y_O, choice = found.y_O, found.choice
    assert abs(np.linalg.norm(y_O) - 1.0) < 1e-12
    res = _run(start, margin=margin, duration=0.1)
    rho, alpha, phi, psi = res.image_states[0]
    assert np.allclose(res.y_O, y_O, atol=1e-12)
    assert abs(alpha - choice.alpha_bar) < ANGLE_TOL
    assert choice.feasible
    assert abs(alpha) <= math.pi / 2 - margin + ANGLE_TOL
    assert abs(psi) <= math.pi / 2 - margin + 1e-6  # phi re-measured with the final y_O


def test_every_step_moves_forward_within_the_angular_limit():
    res = _run((0.7, 0.5, -2.5), duration=60.0)
    assert np.all(res.v >= 0.0)
    r = np.where(res.omega > 0.0, 230.0, 230.0)
    assert np.all(np.abs(res.omega) <= res.v / r * (1 + 1e-12) + SPEED_TOL)  # (43)
    fastest = np.maximum(np.abs(res.v - 190.0 * res.omega), np.abs(res.v + 190.0 * res.omega))
    assert np.all(fastest <= MAX_SPEED_PX * (1 + 1e-12))
    assert np.all((res.scale > 0.0) & (res.scale <= 1.0))


GOAL_BEHIND = (0.5, 0.0, math.radians(178.0))  # phi = 178 deg, the goal 0.5 m away


def test_goal_behind_infeasible_direction_still_converges_without_lever_arm_limit():
    """|phi| > 180 - 2 x 5 deg: (42) has no feasible direction; alpha = phi / 2 is used."""
    no_limit = dict(r_left=0.0, r_right=0.0, r_left_x=0.0, r_right_x=0.0)
    res = _run(GOAL_BEHIND, H=H_AFFINE, margin=math.radians(5.0), **no_limit)
    assert not res.feasible
    assert abs(res.alpha_selected - math.radians(89.0)) < ANGLE_TOL
    assert np.all(np.abs(res.image_states[:, 1]) < math.pi / 2)  # never turns its back on G*
    assert res.converged
    assert res.position_error < POSITION_TOL and abs(res.yaw_error) < YAW_TOL


def test_goal_behind_with_lever_arm_limit_stalls_beside_the_goal():
    """Same start with the (43) limit: the goal falls inside the minimum turning circle."""
    res = _run(GOAL_BEHIND, H=H_AFFINE, margin=math.radians(5.0), footprint_O=BOX, mu=1.5)
    assert not res.converged
    assert res.image_states[-1, 0] > 1.0  # rho_bar stays above the 1 px tolerance
    assert abs(res.image_states[-1, 1]) > math.radians(89.0)  # goal abeam, v -> 0


def test_zero_margin_clips_to_ninety_degrees_and_cannot_start():
    """(53) with the bound pi/2 itself: for |phi| > 116 deg (Khepera) (57) is clipped to
    alpha = 90 deg, so v = k_rho rho cos(alpha) = 0 and (43) forces omega = 0: no motion at all.
    A positive margin is needed; 5 deg converges from the same start."""
    start = (0.5, 0.0, math.radians(150.0))
    stuck = _run(start, H=H_AFFINE, margin=0.0, footprint_O=BOX, mu=1.5)
    assert abs(stuck.alpha_selected - math.pi / 2) < ANGLE_TOL
    assert stuck.termination == "stalled" and len(stuck.times) == 1
    moving = _run(start, H=H_AFFINE, margin=math.radians(5.0), footprint_O=BOX, mu=1.5)
    assert moving.converged and _success(moving)


def test_footprint_mode_chooses_points_in_the_image():
    res = _run((0.4, 0.3, 1.0), footprint_O=BOX, mu=1.5, duration=0.1)
    pp = res.push_points
    assert pp is not None
    assert pp.r_L_x < pp.r_R_x  # here both points lie on one face, left of G
    assert 150.0 < pp.r_left < 400.0 and 150.0 < pp.r_right < 400.0  # px at ~700 px/m
    assert pp.gamma_L < pp.gamma_R


def test_argument_validation():
    with pytest.raises(ValueError):
        simulate_kinematic(
            start=(0.5, 0, 0),
            target=(0, 0, 0),
            H=H_AFFINE,
            gains=KHEPERA,
            max_speed=100.0,
            speed_scale=SPEED_SCALE,
            dt=0.1,
            duration=1.0,
        )
    with pytest.raises(ValueError):
        _run((0.5, 0.0, 0.0), footprint_O=BOX, mu=1.0, r_left=1.0)
    with pytest.raises(ValueError):
        _run((0.5, 0.0, 0.0), dt=0.0)


def _sweep_starts(n, seed):
    rng = np.random.default_rng(seed)
    rho = rng.uniform(0.05, 1.0, n)
    bearing = rng.uniform(-math.pi, math.pi, n)
    yaw = rng.uniform(-math.pi, math.pi, n)
    return np.column_stack([rho * np.cos(bearing), rho * np.sin(bearing), yaw])


def _success(res):
    return res.position_error < POSITION_TOL and abs(res.yaw_error) < YAW_TOL


@pytest.mark.slow
def test_sweep_success_rate():
    """200 random starts (rho <= 1 m, any yaw) to the origin through the perspective camera.

    Khepera gains, 0.8 x 0.4 m box whose pushing points are chosen in the start image
    (mu = 1.5 so that every selected direction has a pushing region; Delta gamma = 10 deg),
    lever arms re-measured in the image at every step, speed_scale 0.001, pushers limited to
    0.1 m/s. Success: final position error < 2 cm and yaw error < 2 deg.

    The failures all end with the goal abeam (|alpha_bar| > 60 deg at the end, median 90 deg,
    v -> 0): once the limit (43) binds, omega = v / r turns the object on a circle of fixed
    radius, and when the goal lies inside that circle the forward-only law cannot reach it
    without a manoeuvre it never makes. They are starts close to the goal or with a large
    heading error. Measured: success 20 / 39 / 76 / 92 % for rho in [0.05, 0.25) / [0.25, 0.5)
    / [0.5, 0.75) / [0.75, 1] m, and 88 / 57 / 53 / 33 % for |phi_bar| in 45-deg bins from 0
    to 180 deg; 6 of the 17 starts with no feasible direction for (42) succeed.
    """
    starts = _sweep_starts(SWEEP_N, SWEEP_SEED)
    results = [_run(tuple(s), footprint_O=BOX, mu=1.5, margin=math.radians(5.0)) for s in starts]
    ok = np.array([_success(r) for r in results])
    rate = float(ok.mean())
    assert rate >= MEASURED_RATE
    # What the failures have in common: they end with the goal beside them.
    for r in (r for r, s in zip(results, ok, strict=True) if not s):
        assert abs(r.image_states[-1, 1]) > math.radians(60.0)


@pytest.mark.slow
def test_sweep_without_the_angular_limit_always_succeeds():
    """The same law without (43) (zero lever arms) reaches every start of a 60-start subset."""
    starts = _sweep_starts(SWEEP_N, SWEEP_SEED)[:60]
    no_limit = dict(r_left=0.0, r_right=0.0, r_left_x=0.0, r_right_x=0.0)
    ok = [_success(_run(tuple(s), margin=math.radians(5.0), **no_limit)) for s in starts]
    assert all(ok)


# The loop's float measurement against the NumPy path: NumPy's small matrix products run in
# BLAS kernels (fused multiply-adds), the loop's in plain IEEE arithmetic, so they agree to
# rounding: a few ulps of 1000 px coordinates and of angles.
PIXEL_ROUNDING_TOL = 1e-9  # px
ANGLE_ROUNDING_TOL = 1e-12  # rad


def test_step_measurement_is_the_general_path_to_rounding():
    """measure_image_state, the loop's float version, equals apply_homography, map_direction
    and image_state on H @ pose_matrix(pose) to rounding, for both cameras and random poses
    (on the goal too, where alpha_bar is exactly 0)."""
    rng = np.random.default_rng(18)
    origin = np.zeros(2)
    for H in (H_PERSPECTIVE, H_AFFINE):
        target = np.array([0.1, -0.05, 0.7])
        y_O = np.array([0.3, 1.0]) / np.linalg.norm([0.3, 1.0])
        H_T = H @ pose_matrix(target)
        G_star = apply_homography(H_T, origin)
        y_star = map_direction(H_T, origin, y_O)
        poses = np.column_stack(
            [rng.uniform(-0.6, 0.6, 300), rng.uniform(-0.4, 0.4, 300),
             rng.uniform(-np.pi, np.pi, 300)]
        )
        h, y_O_f = H.tolist(), tuple(y_O.tolist())
        G_star_f, y_star_f = image_features(h, *target.tolist(), y_O_f)
        assert np.allclose(G_star_f, G_star, rtol=0.0, atol=PIXEL_ROUNDING_TOL)
        assert np.allclose(y_star_f, y_star, rtol=0.0, atol=ANGLE_ROUNDING_TOL)
        for pose in [*poses, target]:
            H_O = H @ pose_matrix(pose)
            G = apply_homography(H_O, origin)
            y = map_direction(H_O, origin, y_O)
            expected = image_state(G, G_star, y, y_star)
            state, G_fast, y_fast = measure_image_state(
                h, *pose.tolist(), y_O_f, G_star_f, y_star_f
            )
            rho, alpha, phi, psi = state
            assert abs(rho - expected.rho_bar) < PIXEL_ROUNDING_TOL
            for got, want in ((alpha, expected.alpha_bar), (phi, expected.phi_bar),
                              (psi, expected.psi_bar)):
                assert abs(wrap_angle(got - want)) < ANGLE_ROUNDING_TOL
                assert -math.pi < got <= math.pi
            assert np.allclose(G_fast, G, rtol=0.0, atol=PIXEL_ROUNDING_TOL)
            assert np.allclose(y_fast, y, rtol=0.0, atol=ANGLE_ROUNDING_TOL)
        on_goal, _, _ = measure_image_state(h, *target.tolist(), y_O_f, G_star_f, y_star_f)
        assert on_goal[0] == 0.0 and on_goal[1] == 0.0
