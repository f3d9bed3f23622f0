"""From the object command (v, omega) to pusher commands: eqs. (5) and (62)-(67).

Motion-frame components (x, y) use the object frame of Fig. 4: y along the motion direction,
x = y rotated by -90 deg (to the right). Angles and directions are in the image frame (y up).
"""

from __future__ import annotations

import numpy as np

from pushviz_drake.core.angles import motion_frame_axes, signed_angle


def pushing_point_velocities(v: float, omega: float, *, r_L, r_R) -> tuple[np.ndarray, np.ndarray]:
    """Velocities of the pushing points, eq. (5), as motion-frame (x, y) components.

    v_i = G_dot + omega z x r_i = [-r_iy omega, v + r_ix omega] with r_i = (r_ix, r_iy) the
    motion-frame components of the lever arm from G to P_i.
    """
    r_L = np.asarray(r_L, dtype=float)
    r_R = np.asarray(r_R, dtype=float)
    v_L = np.array([-r_L[1] * omega, v + r_L[0] * omega])
    v_R = np.array([-r_R[1] * omega, v + r_R[0] * omega])
    return v_L, v_R


def heading_error(position, heading, target) -> float:
    """Angle from the direction (target - position) to the robot heading, in (-pi, pi].

    ``heading`` is either an angle (rad, CCW from the image x axis) or a heading 2-vector. The
    error is positive when the robot points to the left of the target, so the proportional law
    omega = -k_omega * error of (64) turns the robot towards it.
    """
    h = np.asarray(heading, dtype=float)
    if h.ndim == 0:
        h = np.array([np.cos(h), np.sin(h)])
    to_target = np.asarray(target, dtype=float) - np.asarray(position, dtype=float)
    return float(signed_angle(to_target, h))


def unicycle_commands(
    v: float,
    omega: float,
    *,
    r_left_x: float,
    r_right_x: float,
    alpha_left: float,
    alpha_right: float,
    k_omega: float,
) -> tuple[float, float, float, float]:
    """(v_L, omega_L, v_R, omega_R) of two differential-drive pushers, eqs. (62)-(64).

    v_L = v + r_Lx omega (62), v_R = v + r_Rx omega (63): the forward component of (5); the
    lateral components -r_iy omega cancel when r_Ly = r_Ry (Sec. 6.1). omega_i = -k_omega alpha_i
    (64) with alpha_i the heading error of robot i w.r.t. its pushing point (:func:`heading_error`).
    """
    if not k_omega > 0.0:
        raise ValueError("k_omega must be positive")
    v_L = v + r_left_x * omega  # (62)
    v_R = v + r_right_x * omega  # (63)
    return v_L, -k_omega * alpha_left, v_R, -k_omega * alpha_right  # (64)


def tip_tracking_velocity(e, x_axis, x_F, y_F, *, k_e: float) -> np.ndarray:
    """Tip velocity that keeps a tool tip on its pushing point, eq. (65), in the tip frame.

    ``e`` is the vector from the tool tip to the pushing point (as in the paper's text), ``x_axis``
    the object-frame x axis (across the motion direction), ``x_F``, ``y_F`` the tip-frame axes, all
    expressed in one common frame (e.g. the image frame). Only the component of e along x is
    corrected: the motion along y comes from (5).

    Sign: with e pointing from the tip to the point, the printed (65),
    -k_e [((eᵀx)x)ᵀx_F, ((eᵀx)x)ᵀy_F], moves the tip away from its point. We return
    +k_e [((eᵀx)x)ᵀx_F, ((eᵀx)x)ᵀy_F], the form that makes the lateral error decay (equal to the
    printed formula with e taken from the point to the tip).
    """
    if not k_e > 0.0:
        raise ValueError("k_e must be positive")
    e = np.asarray(e, dtype=float)
    x = np.asarray(x_axis, dtype=float)
    x = x / np.linalg.norm(x)
    lateral = (e @ x) * x
    return k_e * np.array([lateral @ np.asarray(x_F, float), lateral @ np.asarray(y_F, float)])


def tip_velocity(v_point, v_T, x_F, y_F) -> np.ndarray:
    """Final tool-tip velocity of (66)/(67): [v_pointᵀ x_F, v_pointᵀ y_F] + v_T.

    ``v_point`` is the pushing-point velocity of (5) expressed in the same frame as the tip axes
    x_F, y_F (convert motion-frame components c with c[0] x_axis + c[1] y_axis first); ``v_T`` is
    the tracking term of (65), already in tip-frame components.
    """
    v_point = np.asarray(v_point, dtype=float)
    return np.array(
        [v_point @ np.asarray(x_F, float), v_point @ np.asarray(y_F, float)]
    ) + np.asarray(v_T, dtype=float)


def finger_tip_velocities(
    v: float,
    omega: float,
    *,
    y_O,
    r_L,
    r_R,
    tips,
    contacts,
    tip_axes,
    k_e: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Final tool-tip velocities (v_FL, v_FR) of two finger tips, eqs. (5), (65)-(67).

    All vectors in one planar frame (e.g. the object frame O). ``y_O``: the motion direction;
    ``r_L``, ``r_R``: motion-frame (x, y) lever arms of the pushing points for (5), in the
    units of v per omega; ``tips`` / ``contacts``: (2, 2) current tip positions and the tip
    positions that touch the pushing points (left, right), for e of (65); ``tip_axes``: per
    tip the pair (x_F, y_F) of its tool-frame axes. Returns each tip's velocity as tool-frame
    components [along x_F, along y_F]: (66)/(67) with the pushing-point velocity of (5) turned
    from motion-frame components into the common frame first.
    """
    x_axis, y_axis = motion_frame_axes(y_O)
    v_points = pushing_point_velocities(v, omega, r_L=r_L, r_R=r_R)  # (5)
    out = []
    for k in (0, 1):
        x_F, y_F = (np.asarray(a, dtype=float) for a in tip_axes[k])
        v_point = v_points[k][0] * x_axis + v_points[k][1] * y_axis
        e = np.asarray(contacts[k], dtype=float) - np.asarray(tips[k], dtype=float)
        v_T = tip_tracking_velocity(e, x_axis, x_F, y_F, k_e=k_e)  # (65)
        out.append(tip_velocity(v_point, v_T, x_F, y_F))  # (66) / (67)
    return out[0], out[1]
