"""The closed loop (7) with (24)-(25) measured through H, for the "along the run" bounds.

The paper's Sec. 3.5 numbers are "simulated results using the proposed control law": the
bounds (9)-(12) taken along one run from the start pose. The run is the unicycle (7) of
:func:`~pushviz_drake.core.unicycle.simulate_unicycle` (forward Euler, the bare law, no
saturation), its motion direction the grid search of
:func:`~pushviz_drake.core.direction.select_motion_direction`. An analysis tool: it uses the
ground-truth ``H``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.angles import signed_angle
from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.direction import select_motion_direction
from pushviz_drake.core.stability_bounds import (
    AnalysisSettings,
    PlanarPose,
    StateSamples,
    check_in_front,
    map_plane_directions,
    map_plane_points,
    state_samples,
    unit_headings,
)
from pushviz_drake.core.unicycle import pose_matrix, simulate_unicycle


@dataclass(frozen=True, eq=False)
class ClosedLoopRun:
    """A run of :func:`simulate_closed_loop`.

    t (n,) s; pose (n, 3) world (x m, y m, yaw rad); theta (n,) world heading of y;
    beta: body angle of the chosen motion direction; v (n,) px/s and omega (n,) rad/s of
    (24)-(25); converged: rho_bar, |alpha_bar|, |phi_bar| fell below the stop thresholds.
    """

    t: np.ndarray
    pose: np.ndarray
    theta: np.ndarray
    beta: float
    v: np.ndarray
    omega: np.ndarray
    converged: bool
    target: PlanarPose


def _image_state_scalar(H, G, Gb_star, yb_star, theta):
    """(rho_bar, alpha_bar, phi_bar) of one pose; Gb_star, yb_star: precomputed target image."""
    p = np.asarray(G, dtype=float)[None, :]
    Gb = map_plane_points(H, p)[0]
    yb = map_plane_directions(H, p, unit_headings(np.array([theta])))[0]
    db = Gb_star - Gb
    rho_bar = math.hypot(db[0], db[1])
    alpha_bar = signed_angle(db, yb) if rho_bar > 0.0 else 0.0
    return rho_bar, alpha_bar, signed_angle(yb_star, yb)


def simulate_closed_loop(
    H: np.ndarray,
    gains: Gains,
    start: PlanarPose,
    target: PlanarPose,
    *,
    length_unit: float = 1e-3,
    beta: float | None = None,
    dt: float = 0.02,
    t_final: float = 600.0,
    rho_bar_stop: float = 0.05,
    angle_stop: float = 1e-3,
) -> ClosedLoopRun:
    """Forward-Euler run of the unicycle (7) under (24)-(25) measured through H.

    The object centre moves with v [px/s] applied as v * length_unit [m/s] along its motion
    direction y (world heading yaw + beta) and turns at omega [rad/s]. No saturation (43) is
    applied (the paper's Sec. 3.5 uses the bare law). beta defaults to the grid search of
    :func:`~pushviz_drake.core.direction.select_motion_direction`. Stops (converged) when
    rho_bar < rho_bar_stop (px) and both |alpha_bar|, |phi_bar| < angle_stop (rad): rho
    converges whatever the angles do (rho' = -v cos alpha with v ~ rho cos alpha_bar), and a
    growing spiral in (alpha, phi) still crosses phi = 0 now and then, so both angles are
    checked. Otherwise runs to t_final, or
    until the object leaves the half-plane in front of the camera.
    """
    H = np.asarray(H, dtype=float)
    check_in_front(H, np.array([[start.x, start.y], [target.x, target.y]]))
    if beta is None:
        beta = select_motion_direction(
            H @ pose_matrix((start.x, start.y, start.yaw)),
            H @ pose_matrix((target.x, target.y, target.yaw)),
            gains, search="grid",
        ).angle
    p_star = np.array([[target.x, target.y]])
    Gb_star = map_plane_points(H, p_star)[0]
    yb_star = map_plane_directions(H, p_star, unit_headings(np.array([target.yaw + beta])))[0]
    n_max = int(math.ceil(t_final / dt)) + 1
    log = np.empty((n_max, 6))  # t, x, y, yaw, v, omega
    converged = False
    n = 0

    def command(i: int, pose: np.ndarray):
        nonlocal converged, n
        x, y, yaw = pose
        if H[2, 0] * x + H[2, 1] * y + H[2, 2] <= 0.0:
            return None  # left the half-plane in front of the camera
        rho_bar, alpha_bar, phi_bar = _image_state_scalar(H, (x, y), Gb_star, yb_star, yaw + beta)
        v = gains.k_rho * rho_bar * math.cos(alpha_bar)  # (24)
        omega = gains.k_phi * phi_bar - gains.k_alpha * alpha_bar  # (25)
        log[i] = (i * dt, x, y, yaw, v, omega)
        n = i + 1
        if rho_bar < rho_bar_stop and max(abs(alpha_bar), abs(phi_bar)) < angle_stop:
            converged = True
            return None
        return v * length_unit, omega  # px/s applied as length_unit/s

    simulate_unicycle(
        (start.x, start.y, start.yaw), command, dt=dt, steps=n_max, heading=beta,
        integration="euler",
    )
    log = log[:n]
    pose = log[:, 1:4].copy()
    return ClosedLoopRun(
        t=log[:, 0].copy(), pose=pose, theta=pose[:, 2] + beta, beta=float(beta),
        v=log[:, 4].copy(), omega=log[:, 5].copy(), converged=converged, target=target,
    )


def run_samples(
    H: np.ndarray, run: ClosedLoopRun, settings: AnalysisSettings = AnalysisSettings()
) -> StateSamples:
    """World and image states and T along a :func:`simulate_closed_loop` run."""
    t = run.target
    return state_samples(
        H, run.pose[:, :2], np.array([t.x, t.y]), run.theta, t.yaw + run.beta, settings=settings
    )
