"""The image-based control law (24)-(25) and the forward-motion limits (43)-(44).

Units: rho_bar is in pixels, so v = k_rho rho_bar cos(alpha_bar) is in px/s (k_rho in 1/s);
omega is in rad/s (k_alpha, k_phi in 1/s). Lever arms passed here must be in the units of v
per rad/s (px in the image) so that v + r omega is a speed. The paper's gains are unitless
numbers applied to pixels and radians; we keep them as they are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pushviz_drake.core.image_state import ImageState


@dataclass(frozen=True)
class Gains:
    """Positive gains of (24)-(25). Paper: Khepera (0.2, 1, 0.4); Kuka (0.03, 0.15, 0.05)."""

    k_rho: float
    k_alpha: float
    k_phi: float

    def __post_init__(self):
        for name in ("k_rho", "k_alpha", "k_phi"):
            value = getattr(self, name)
            try:
                ok = not isinstance(value, bool) and math.isfinite(value) and value > 0.0
            except TypeError:
                ok = False
            if not ok:
                raise ValueError(f"gain {name} must be a positive finite number, got {value!r}")

    def as_kwargs(self) -> dict[str, float]:
        """{"k_rho": ..., "k_alpha": ..., "k_phi": ...} for the keyword-only helpers."""
        return {"k_rho": self.k_rho, "k_alpha": self.k_alpha, "k_phi": self.k_phi}


@dataclass(frozen=True)
class ObjectCommand:
    """Object velocity command: (v, omega) after limits, the raw law output, and what changed.

    ``limited`` is True when the forward-motion limits (v >= 0, (43)) changed the raw command;
    ``scale`` in (0, 1] is the factor the pusher-speed saturation applied to both v and omega.
    """

    v: float
    omega: float
    v_raw: float
    omega_raw: float
    limited: bool
    scale: float


def control_law(
    state: ImageState, gains: Gains, *, terminal_radius: float = 0.0
) -> tuple[float, float]:
    """(v, omega) of eqs. (24)-(25): v = k_rho rho cos(alpha), omega = k_phi phi - k_alpha alpha.

    ``terminal_radius`` (px, 0: off) is an addition to the paper for the last pixels: inside
    it omega = -k_phi phi. As rho_bar goes to zero, alpha_bar (the bearing of a goal a few
    pixels away) swings with sub-pixel sideways offsets, and (25) turns the object after it,
    by as much as the remaining travel allows under (43), leaving a heading error of degrees
    that nothing can remove once rho_bar is zero: (25) reaches phi = 0 only through alpha.
    Inside the radius the heading is steered to zero directly (phi_bar grows with omega, so
    -k_phi phi damps it) and the object runs on along y, which leaves it beside the goal by at
    most rho_t sin(alpha_t), rho_t and alpha_t their values on entering. (Blending (25) into
    this over the radius was tried: on the Fig. 12 run it left 3.3 deg.)
    """
    v = gains.k_rho * state.rho_bar * math.cos(state.alpha_bar)  # (24)
    if state.rho_bar < terminal_radius:
        return v, -gains.k_phi * state.phi_bar
    omega = gains.k_phi * state.phi_bar - gains.k_alpha * state.alpha_bar  # (25)
    return v, omega


def forward_motion_limits(
    v: float, omega: float, *, r_left: float, r_right: float
) -> tuple[float, float]:
    """Forward motion only (v >= 0, Remark 1) and |omega| <= v / r of (43) with r of (44).

    If v <= 0 the object cannot be pushed and (0, 0) is returned. Otherwise omega > 0 is clipped
    to v / r_left, omega < 0 to -v / r_right (r_left = |r_L|, r_right = |r_R|); v is kept.
    A lever arm of 0 means no limit on that side.
    """
    if r_left < 0.0 or r_right < 0.0:
        raise ValueError("lever-arm lengths must be non-negative")
    if not v > 0.0:
        return 0.0, 0.0
    if omega > 0.0 and r_left > 0.0:
        omega = min(omega, v / r_left)
    elif omega < 0.0 and r_right > 0.0:
        omega = max(omega, -v / r_right)
    return v, omega


def saturate_speeds(
    v: float, omega: float, *, r_left_x: float, r_right_x: float, max_speed: float
) -> tuple[float, float, float]:
    """Scale (v, omega) so that no pusher exceeds ``max_speed``; returns (v, omega, scale).

    The pusher speeds are v_L = v + r_Lx omega and v_R = v + r_Rx omega of (62)-(63). If the
    larger of |v_L|, |v_R| exceeds max_speed, v and omega are multiplied by the same factor
    scale = max_speed / max(|v_L|, |v_R|), so the fastest pusher runs at max_speed and the ratio
    omega / v (the curvature of the object's path, and the limit (43)) is unchanged.
    Otherwise scale = 1.
    """
    if not max_speed > 0.0:
        raise ValueError("max_speed must be positive")
    fastest = max(abs(v + r_left_x * omega), abs(v + r_right_x * omega))
    if fastest <= max_speed:
        return v, omega, 1.0
    scale = max_speed / fastest
    return v * scale, omega * scale, scale


def servo_command(
    state: ImageState,
    gains: Gains,
    *,
    r_left: float,
    r_right: float,
    r_left_x: float,
    r_right_x: float,
    max_speed: float,
    terminal_radius: float = 0.0,
) -> ObjectCommand:
    """Control law (24)-(25), then forward-motion limits (43)-(44), then pusher saturation."""
    v_raw, omega_raw = control_law(state, gains, terminal_radius=terminal_radius)
    v, omega = forward_motion_limits(v_raw, omega_raw, r_left=r_left, r_right=r_right)
    limited = (v != v_raw) or (omega != omega_raw)
    v, omega, scale = saturate_speeds(
        v, omega, r_left_x=r_left_x, r_right_x=r_right_x, max_speed=max_speed
    )
    return ObjectCommand(
        v=v, omega=omega, v_raw=v_raw, omega_raw=omega_raw, limited=limited, scale=scale
    )


def servo_values(
    rho_bar: float,
    alpha_bar: float,
    phi_bar: float,
    gains: Gains,
    *,
    r_left: float,
    r_right: float,
    r_left_x: float,
    r_right_x: float,
    max_speed: float,
    terminal_radius: float = 0.0,
) -> tuple[float, float, float, float, bool, float]:
    """:func:`servo_command` on floats, for loops that keep the image state as floats: the
    fields of its ObjectCommand as a tuple (v, omega, v_raw, omega_raw, limited, scale).

    The arithmetic of :func:`control_law`, :func:`forward_motion_limits` and
    :func:`saturate_speeds` in one body (a closed loop calls it every step; the tests hold it
    to servo_command bit for bit), with their errors.
    """
    if r_left < 0.0 or r_right < 0.0:
        raise ValueError("lever-arm lengths must be non-negative")
    if not max_speed > 0.0:
        raise ValueError("max_speed must be positive")
    v_raw = gains.k_rho * rho_bar * math.cos(alpha_bar)  # (24)
    if rho_bar < terminal_radius:
        omega_raw = -gains.k_phi * phi_bar
    else:
        omega_raw = gains.k_phi * phi_bar - gains.k_alpha * alpha_bar  # (25)
    v, omega = v_raw, omega_raw
    if not v > 0.0:  # (43)-(44)
        v = omega = 0.0
    elif omega > 0.0 and r_left > 0.0:
        omega = min(omega, v / r_left)
    elif omega < 0.0 and r_right > 0.0:
        omega = max(omega, -v / r_right)
    limited = (v != v_raw) or (omega != omega_raw)
    fastest = max(abs(v + r_left_x * omega), abs(v + r_right_x * omega))  # (62)-(63)
    if fastest <= max_speed:
        return v, omega, v_raw, omega_raw, limited, 1.0
    scale = max_speed / fastest
    return v * scale, omega * scale, v_raw, omega_raw, limited, scale
