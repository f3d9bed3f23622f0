"""The kinematic closed loop: the unicycle (7) on the world plane driven by (24)-(25) from images.

The object is a rigid body on the world plane with pose (x, y, yaw) of its centre G; it moves as
a forward-only unicycle along a body-fixed direction y_O (eq. (7) in world coordinates). The
controller sees only image measurements obtained through a plane-to-image homography ``H``
(world plane metres -> image frame px, y up): the image centres G, G* and the image directions
of y_O at the current and target poses. ``H`` is used to *produce* those measurements (it plays
the camera); the controller never uses it, and the conversion of the image speed v (px/s) to a
world speed is a fixed gain ``speed_scale`` (m/s per px/s), as on the real robots.

Direction selection (Sec. 4) happens once at the start: select_alpha on the measured phi_bar
gives alpha_bar, hence an image direction y, which is carried back to a body-fixed direction
through the (start-pose) homography. Under perspective phi_bar itself depends on y_O,
so this is iterated a few times (a fixed point of phi_bar -> alpha_bar -> y_O; the fixed-point
search of :func:`~pushviz_drake.core.direction.select_motion_direction`). The motion itself is
:func:`~pushviz_drake.core.unicycle.simulate_unicycle` (exact arcs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.angles import wrap_angle
from pushviz_drake.core.control_law import Gains, servo_values
from pushviz_drake.core.direction import DirectionChoice, select_motion_direction
from pushviz_drake.core.homography import apply_homography, invert_homography, map_direction
from pushviz_drake.core.image_state import RHO_EPS
from pushviz_drake.core.push_points import PushPoints, pushing_points
from pushviz_drake.core.unicycle import pose_matrix, unicycle_arc

_TWO_PI = 2.0 * math.pi
_STALL_STEP = 1e-9  # m and rad per step below which the object is considered stopped


@dataclass(frozen=True)
class KinematicResult:
    """Trajectory of :func:`simulate_kinematic`, one row per control step.

    times (N,) s; poses (N, 3) world (x, y, yaw) of G (m, rad); image_states (N, 4) columns
    (rho_bar px, alpha_bar, phi_bar, psi_bar rad); v (N,) px/s and omega (N,) rad/s the command
    computed at each row (the last row's command is not applied); scale (N,) the saturation
    factor. termination is "converged", "stalled" (the object no longer moves: v = 0 because
    |alpha_bar| >= pi/2, or v and omega have decayed to nothing away from the goal) or "timeout".
    push_points: the pushing points chosen in the start image when a footprint was given.
    """

    times: np.ndarray
    poses: np.ndarray
    image_states: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    scale: np.ndarray
    converged: bool
    termination: str
    position_error: float
    yaw_error: float
    alpha_selected: float
    feasible: bool
    direction: DirectionChoice
    y_O: np.ndarray
    push_points: PushPoints | None = None


def _features(H: np.ndarray, pose, y_O: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Image centre and unit image direction of body direction y_O, object at ``pose``."""
    H_O = H @ pose_matrix(pose)
    origin = np.zeros(2)
    return apply_homography(H_O, origin), map_direction(H_O, origin, y_O)


def image_features(
    h, x: float, y: float, yaw: float, y_O
) -> tuple[tuple[float, float], tuple[float, float]]:
    """:func:`_features` on plain floats: the image G of the body origin and the unit image
    direction of body direction ``y_O`` there, the object at (x, y, yaw).

    ``h``: the world-plane homography's rows (``H.tolist()``). G is the homography applied to
    the world point (x, y); the direction is its Jacobian there (``homography_jacobian``)
    times the world direction of y_O, without the Jacobian's positive factor 1 / w**2 (w the
    homogeneous coordinate), which a unit direction does not see.
    """
    (h00, h01, h02), (h10, h11, h12), (h20, h21, h22) = h
    gx = h00 * x + h01 * y + h02
    gy = h10 * x + h11 * y + h12
    gw = h20 * x + h21 * y + h22
    c, s = math.cos(yaw), math.sin(yaw)
    wx = c * y_O[0] - s * y_O[1]  # y_O in the world
    wy = s * y_O[0] + c * y_O[1]
    tilt = h20 * wx + h21 * wy
    d0 = (h00 * wx + h01 * wy) * gw - gx * tilt
    d1 = (h10 * wx + h11 * wy) * gw - gy * tilt
    norm = math.hypot(d0, d1)
    return (gx / gw, gy / gw), (d0 / norm, d1 / norm)


def measure_image_state(
    h, x: float, y: float, yaw: float, y_O, G_star, y_star
) -> tuple[tuple[float, float, float, float], tuple[float, float], tuple[float, float]]:
    """The step's measurement on plain floats: ((rho_bar, alpha_bar, phi_bar, psi_bar), G, y)
    for the object at pose (x, y, yaw), G and y of :func:`image_features`.

    The arithmetic of :func:`~pushviz_drake.core.image_state.image_state` (eq. (6)), angles in
    (-pi, pi], alpha_bar = 0 below ``RHO_EPS``. It agrees with the NumPy path (``H @
    pose_matrix(pose)``, ``apply_homography``, ``map_direction``, ``image_state``) to the
    last bits only: NumPy's small matrix products run in the BLAS library's kernels (fused
    multiply-adds on this kind of CPU, so their last bits depend on the machine), these are
    plain IEEE products and sums, the same on every machine.
    """
    (gx, gy), (yx, yy) = image_features(h, x, y, yaw, y_O)
    ux, uy = G_star[0] - gx, G_star[1] - gy
    rho = math.hypot(ux, uy)
    if not math.isfinite(rho):
        raise ValueError("image points must be finite")
    sx, sy = y_star
    alpha = math.atan2(ux * yy - uy * yx, ux * yx + uy * yy) if rho >= RHO_EPS else 0.0
    phi = math.atan2(sx * yy - sy * yx, sx * yx + sy * yy)
    if alpha <= -math.pi:
        alpha += _TWO_PI
    if phi <= -math.pi:
        phi += _TWO_PI
    psi = phi - alpha
    if not -math.pi < psi <= math.pi:  # wrap_angle's own test: inside, it returns psi
        psi = wrap_angle(psi)
    return (rho, alpha, phi, psi), (gx, gy), (yx, yy)


def _image_point(h, x: float, y: float) -> tuple[float, float]:
    """The homography ``h`` (rows) applied to the world point (x, y)."""
    (h00, h01, h02), (h10, h11, h12), (h20, h21, h22) = h
    w = h20 * x + h21 * y + h22
    return (h00 * x + h01 * y + h02) / w, (h10 * x + h11 * y + h12) / w


def simulate_kinematic(
    *,
    start,
    target,
    H,
    gains: Gains,
    max_speed: float,
    speed_scale: float,
    dt: float,
    duration: float,
    r_left: float | None = None,
    r_right: float | None = None,
    r_left_x: float | None = None,
    r_right_x: float | None = None,
    footprint_O=None,
    mu: float | None = None,
    delta_gamma: float = math.radians(10.0),
    margin: float = math.radians(5.0),
    rho_tol_px: float = 1.0,
    phi_tol: float = math.radians(0.5),
    y_O=None,
    terminal_radius: float = 0.0,
) -> KinematicResult:
    """Simulate the forward-only unicycle (7) under the image-based law (24)-(25).

    start, target: world poses (x, y, yaw) of G (m, rad). H: world plane -> image frame (px,
    y up). max_speed (the pusher limit) is in image units of v (px/s). speed_scale (m/s per
    px/s) converts the commanded v to the world speed of G; omega is applied unscaled (rad/s).

    Lever arms, in image px, either
    - given: r_left, r_right (lengths, for (44)) and r_left_x, r_right_x (lateral components,
      for (62)-(63)), held constant; or
    - measured: ``footprint_O`` (the object's convex footprint in its own frame, metres; known
      geometry, not calibration) and ``mu``: after direction selection the pushing points of
      (58)-(61) are chosen on the footprint's image at the start pose, attached to the body, and
      their image lever arms are re-measured at every step. NoPushingRegionError propagates.

    Each step of length dt: measure x̄ in the image, compute servo_command, integrate the world
    unicycle exactly for constant (v, omega). Stops when rho_bar < rho_tol_px and
    |phi_bar| < phi_tol ("converged"); when the object no longer moves, i.e. v = 0 after the
    limits or it would move less than 1e-9 m and 1e-9 rad in a step ("stalled"); or at
    ``duration`` ("timeout"). ``y_O`` fixes the body direction and skips the selection (Sec. 4).
    ``terminal_radius`` (px) is passed to :func:`servo_command`.
    """
    if not (dt > 0.0 and duration > 0.0 and speed_scale > 0.0):
        raise ValueError("dt, duration and speed_scale must be positive")
    given = [r_left, r_right, r_left_x, r_right_x]
    if footprint_O is None:
        if any(r is None for r in given):
            raise ValueError("give r_left, r_right, r_left_x, r_right_x, or footprint_O and mu")
    elif any(r is not None for r in given) or mu is None:
        raise ValueError("footprint_O needs mu and excludes explicit lever arms")
    H = np.asarray(H, dtype=float)
    start = np.asarray(start, dtype=float)
    target = np.asarray(target, dtype=float)
    h = H.tolist()
    if y_O is None:
        found = select_motion_direction(
            H @ pose_matrix(start), H @ pose_matrix(target), gains, margin=margin,
            iterations=5, tolerance=1e-12,
        )
        y_O, choice = found.y_O, found.choice
    else:
        y_O = np.asarray(y_O, dtype=float) / np.linalg.norm(y_O)
        choice = None
    theta_O = math.atan2(y_O[1], y_O[0])  # body angle of the motion direction
    y_O_f = tuple(y_O.tolist())
    x, y, yaw = (float(q) for q in start)
    G_star, y_star = image_features(h, *(float(q) for q in target), y_O_f)  # measured once
    if choice is None:
        alpha = measure_image_state(h, x, y, yaw, y_O_f, G_star, y_star)[0][1]
        choice = DirectionChoice(alpha, alpha, True, alpha, alpha)

    push = None
    points_O = None
    if footprint_O is not None:
        H_start = H @ pose_matrix(start)
        G0, y0 = _features(H, start, y_O)
        contour = apply_homography(H_start, np.asarray(footprint_O, dtype=float))
        push = pushing_points(contour, G0, y0, mu=mu, delta_gamma=delta_gamma)
        points_O = apply_homography(
            invert_homography(H_start), np.array([push.P_L, push.P_R])
        ).tolist()

    n_steps = int(math.ceil(duration / dt - 1e-9))
    poses, states, vs, omegas, scales = [], [], [], [], []
    termination = "timeout"
    r_l, r_r, r_lx, r_rx = r_left, r_right, r_left_x, r_right_x  # lever arms (px)
    # The loop of simulate_unicycle (exact arcs), on floats: a command at k = 0 .. n_steps,
    # the last one not applied.
    for k in range(n_steps + 1):
        state, (gx, gy), (yx, yy) = measure_image_state(h, x, y, yaw, y_O_f, G_star, y_star)
        if points_O is not None:
            c, s = math.cos(yaw), math.sin(yaw)
            arms = []
            for px, py in points_O:  # the pushing points' lever arms in the image
                ix, iy = _image_point(h, x + c * px - s * py, y + s * px + c * py)
                arms.append((ix - gx, iy - gy))
            (lx, ly), (rx, ry) = arms
            r_l, r_r = math.hypot(lx, ly), math.hypot(rx, ry)
            # components along the motion frame's image x axis: y turned by -90 deg
            r_lx, r_rx = lx * yy - ly * yx, rx * yy - ry * yx
        rho, _, phi, _ = state
        v, omega, _, _, _, scale = servo_values(
            rho, state[1], phi, gains, r_left=r_l, r_right=r_r, r_left_x=r_lx, r_right_x=r_rx,
            max_speed=max_speed, terminal_radius=terminal_radius,
        )
        poses.append((x, y, yaw))
        states.append(state)
        vs.append(v)
        omegas.append(omega)
        scales.append(scale)
        if rho < rho_tol_px and abs(phi) < phi_tol:
            termination = "converged"
            break
        V = v * speed_scale
        if V * dt < _STALL_STEP and abs(omega * dt) < _STALL_STEP:
            termination = "stalled"
            break
        if k == n_steps:
            break
        x, y, yaw = unicycle_arc(x, y, yaw, V, omega, dt=dt, heading=theta_O)

    poses_arr = np.array(poses)
    final = poses_arr[-1]
    return KinematicResult(
        times=dt * np.arange(len(poses_arr)),
        poses=poses_arr,
        image_states=np.array(states),
        v=np.array(vs),
        omega=np.array(omegas),
        scale=np.array(scales),
        converged=termination == "converged",
        termination=termination,
        position_error=float(np.hypot(*(final[:2] - target[:2]))),
        yaw_error=float(wrap_angle(final[2] - target[2])),
        alpha_selected=float(choice.alpha_bar),
        feasible=bool(choice.feasible),
        direction=choice,
        y_O=y_O,
        push_points=push,
    )
