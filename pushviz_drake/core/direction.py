"""The direction to push (Sec. 4): minimise V of (54) over alpha_bar subject to (42).

With T = I, P of (31) has T_0 = 0, so V(x̄) of (55) is
    V(alpha) = p11 rho² + p33 phi² + p22 alpha² + 2 p23 alpha phi,
a quadratic in alpha with p22 = k_alpha² + k_phi² + k_phi k_rho > 0 (times the positive factor
1 / (2 k_phi k_rho N), N of (32) > 0 by (29)). Its minimiser is (57): alpha = c phi with
c = -p23 / p22 = (k_phi² - k_alpha k_rho + k_alpha²) / (k_phi² + k_phi k_rho + k_alpha²).
When (29) holds, 0 < c < 1 (k_rho < k_alpha makes the numerator positive; -k_alpha k_rho <
k_phi k_rho gives c < 1), i.e. p23 < 0: the optimum lies strictly between 0 and phi.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.angles import rotate, signed_angle, wrap_angle
from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.homography import (
    apply_homography,
    homography_jacobian,
    map_direction,
    unmap_direction,
)
from pushviz_drake.core.image_state import image_state
from pushviz_drake.core.lyapunov import lyapunov_matrix

_ORIGIN = np.zeros(2)
_G_EPS = 1e-9  # px: below this |G* - G| the direction towards the goal is undefined


@dataclass(frozen=True)
class DirectionChoice:
    """Result of :func:`select_alpha`.

    alpha_bar: the chosen alpha (rad). alpha_unconstrained: (57). feasible: whether (42) can be
    met; lower, upper: the feasible interval of alpha (empty, lower > upper, when infeasible).
    """

    alpha_bar: float
    alpha_unconstrained: float
    feasible: bool
    lower: float
    upper: float


def optimal_alpha(phi_bar: float, *, k_rho: float, k_alpha: float, k_phi: float) -> float:
    """The unconstrained minimiser of (55) over alpha_bar, eq. (57).

    It is a minimiser when P of (31) is positive definite, i.e. when condition (29) holds
    (``select_alpha`` checks that); otherwise it is only the stationary point.
    """
    num = k_phi**2 - k_alpha * k_rho + k_alpha**2
    den = k_phi**2 + k_phi * k_rho + k_alpha**2
    return float(phi_bar) * num / den  # (57)


def select_alpha(
    phi_bar: float, *, k_rho: float, k_alpha: float, k_phi: float, margin: float = 0.0
) -> DirectionChoice:
    """Solve (53) exactly with T = I: the best alpha_bar with |alpha|, |psi| <= pi/2 - margin.

    phi_bar is wrapped to (-pi, pi] first. Let a = pi/2 - margin (0 <= margin < pi/2).

    Feasible set. For |alpha| <= a, phi - alpha lies in (-pi - a, pi + a], and
    |wrap(phi - alpha)| <= a means phi - alpha is in [2 pi k - a, 2 pi k + a] for some integer k.
    k = 0 gives |phi - alpha| <= a. k = -1 needs phi - alpha <= a - 2 pi < -pi - a: impossible.
    k = 1 needs phi - alpha >= 2 pi - a >= pi + a, possible only for margin = 0 and then only at
    the single point phi = pi, alpha = -pi/2; there V is larger than at alpha = +pi/2 (which is in
    the k = 0 set) because V(-pi/2) - V(pi/2) = -2 pi p23 pi > 0 (p23 < 0, see module docstring).
    So the minimiser over the feasible set is the minimiser over the interval
        [lower, upper] = [max(-a, phi - a), min(a, phi + a)],
    which is non-empty iff |phi| <= 2a. V is a convex quadratic in alpha (p22 > 0), hence the
    constrained minimiser is (57) clipped to that interval.

    In practice use margin > 0: at alpha = +-pi/2 (the bound of (53) itself, reached whenever
    |(57)| > pi/2) the law (24) gives v = 0 and the limit (43) then forces omega = 0, so the
    object never starts.

    Infeasible case (|phi| > 2a, e.g. phi near +-pi with a margin): returns feasible=False and
    alpha_bar = phi / 2, which minimises the worst violation max(|alpha|, |phi - alpha|) - a.
    Never raises for that; raises ValueError when (29) fails or margin is out of range.
    """
    if not 0.0 <= margin < math.pi / 2:
        raise ValueError(f"margin must be in [0, pi/2), got {margin!r}")
    N = k_alpha - k_phi - k_rho  # (32) with T = I
    if not (k_rho > 0.0 and k_alpha > 0.0 and k_phi > 0.0 and N > 0.0):
        raise ValueError(
            "gains must be positive and satisfy (29): k_alpha - k_phi - k_rho > 0 "
            f"(got {k_rho}, {k_alpha}, {k_phi})"
        )
    phi = wrap_angle(float(phi_bar))
    a = math.pi / 2 - margin
    alpha_free = optimal_alpha(phi, k_rho=k_rho, k_alpha=k_alpha, k_phi=k_phi)
    lower = max(-a, phi - a)
    upper = min(a, phi + a)
    if lower <= upper:
        alpha = min(max(alpha_free, lower), upper)
        return DirectionChoice(alpha, alpha_free, True, lower, upper)
    return DirectionChoice(0.5 * phi, alpha_free, False, lower, upper)


def direction_from_alpha(G, G_star, alpha_bar: float) -> np.ndarray:
    """Unit image direction y with signed_angle(u, y) = alpha_bar, u = (G* - G) / |G* - G|.

    Raises ValueError when G and G* coincide (|G* - G| < 1e-9 px): the direction towards the
    goal, hence alpha, is undefined there and no motion direction can be derived from it.
    """
    d = np.asarray(G_star, dtype=float) - np.asarray(G, dtype=float)
    rho = float(np.hypot(d[0], d[1]))
    if not rho >= _G_EPS:
        raise ValueError("G and G* coincide: the direction towards the goal is undefined")
    return rotate(d / rho, wrap_angle(float(alpha_bar)))


#: The ways :func:`select_motion_direction` solves (53) in the image.
DIRECTION_SEARCHES = ("fixed_point", "grid")


@dataclass(frozen=True)
class MotionDirection:
    """Result of :func:`select_motion_direction`.

    y_O: unit motion direction in the body frame; angle: its body angle (rad, the grid value
    itself for ``search="grid"``); choice: the last :func:`select_alpha` result of the
    fixed-point search (None for the grid search).
    """

    y_O: np.ndarray
    angle: float
    choice: DirectionChoice | None


def select_motion_direction(
    H_start: np.ndarray,
    H_target: np.ndarray,
    gains: Gains,
    *,
    margin: float = 0.0,
    search: str = "fixed_point",
    iterations: int = 4,
    tolerance: float | None = None,
    grid: int = 3600,
) -> MotionDirection:
    """The body-fixed motion direction y_O of Sec. 4: (53) solved in the image.

    H_start, H_target: body frame (origin G) -> image frame homographies of the object at its
    start and at its target (measured from the images, or a camera model composed with the
    poses). (53) minimises V of (54) with T = I over the motion direction subject to (42).
    Under perspective phi_bar itself depends on the direction, so the closed form (57) of
    :func:`select_alpha` is not the whole answer; two searches:

    ``search="fixed_point"``: start from the body y axis; measure phi_bar with the current
    y_O, take alpha_bar from :func:`select_alpha` (with ``margin`` on (42)), build the image
    direction at signed angle alpha_bar from u and carry it back to the body through
    ``H_start``; repeat ``iterations`` times, or until y_O turns by less than ``tolerance``
    (rad) in one iteration when a tolerance is given. Raises ValueError (from select_alpha)
    when the gains fail (29) at T = I.

    ``search="grid"``: V of (54) evaluated at ``grid`` body angles in [-pi, pi) and the
    smallest among those meeting (42) (``margin`` does not apply: the bound is pi/2). When the
    gains fail (29) at T = I, P of (31) is not positive definite and V has no minimum; then
    the direction closest to (57), alpha_bar = c phi_bar, is used. Raises ValueError when no
    grid direction meets (42).
    """
    if search not in DIRECTION_SEARCHES:
        raise ValueError(f"search must be one of {DIRECTION_SEARCHES}, got {search!r}")
    H_start = np.asarray(H_start, dtype=float)
    H_target = np.asarray(H_target, dtype=float)
    G = apply_homography(H_start, _ORIGIN)
    G_star = apply_homography(H_target, _ORIGIN)
    if search == "grid":
        return _grid_direction(H_start, H_target, G, G_star, gains, grid)
    y_O = np.array([0.0, 1.0])
    choice = None
    for _ in range(max(1, iterations)):
        state = image_state(
            G, G_star, map_direction(H_start, _ORIGIN, y_O), map_direction(H_target, _ORIGIN, y_O)
        )
        choice = select_alpha(state.phi_bar, margin=margin, **gains.as_kwargs())
        y_new = unmap_direction(H_start, _ORIGIN, direction_from_alpha(G, G_star, choice.alpha_bar))
        done = tolerance is not None and abs(signed_angle(y_O, y_new)) < tolerance
        y_O = y_new
        if done:
            break
    return MotionDirection(y_O=y_O, angle=math.atan2(y_O[1], y_O[0]), choice=choice)


def _grid_direction(H_start, H_target, G, G_star, gains: Gains, grid: int) -> MotionDirection:
    """The ``search="grid"`` branch of :func:`select_motion_direction`."""
    angles = np.linspace(-np.pi, np.pi, grid, endpoint=False)
    d = np.column_stack([np.cos(angles), np.sin(angles)])
    y_bar = d @ homography_jacobian(H_start, _ORIGIN).T
    y_bar_star = d @ homography_jacobian(H_target, _ORIGIN).T
    u = np.broadcast_to(G_star - G, y_bar.shape)
    rho_bar = np.full(grid, float(np.hypot(*(G_star - G))))
    alpha_bar = np.atleast_1d(signed_angle(u, y_bar))
    phi_bar = np.atleast_1d(signed_angle(y_bar_star, y_bar))
    psi_bar = np.atleast_1d(wrap_angle(phi_bar - alpha_bar))
    if gains.k_alpha - gains.k_phi - gains.k_rho > 0.0:  # (29) at T = I
        P = lyapunov_matrix(**gains.as_kwargs())  # (31) with T = I, so T_0 = 0
        x_bar = np.column_stack([rho_bar, alpha_bar, phi_bar])
        cost = np.einsum("ni,ij,nj->n", x_bar, P, x_bar)
    else:
        c = optimal_alpha(1.0, **gains.as_kwargs())  # (57): alpha = c phi
        cost = np.abs(alpha_bar - c * phi_bar)
    half_pi = 0.5 * np.pi
    cost[(np.abs(alpha_bar) > half_pi) | (np.abs(psi_bar) > half_pi)] = np.inf  # (42)
    if not np.isfinite(cost).any():
        raise ValueError("no motion direction satisfies the forward-motion condition (42)")
    i = int(np.argmin(cost))
    return MotionDirection(y_O=d[i], angle=float(angles[i]), choice=None)
