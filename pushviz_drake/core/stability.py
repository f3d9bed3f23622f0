"""Bounds of the distortion factors T (Prop. 1) and the gain conditions of Sec. 3.3-3.5.

Given the ground-truth plane-to-image homography ``H`` (world plane, m -> image frame, px,
x right / y up; :func:`pushviz_drake.core.camera_model.plane_to_image_homography`) and a
*workspace* of object poses, this module

1. samples object poses and motion directions (seeded, uniform), computes the world state
   x = (rho, alpha, phi) and the image state x̄ (eq. 6 in both planes) of each sample, and from
   them the factors T_rho (15), T_alpha (18), T_phi (22) and T_0 (23) of x̄ = T x (8);
   alternatively the same along a closed-loop run (:func:`simulate_closed_loop`), which is what
   the paper's Sec. 3.5 numbers are ("simulated results using the proposed control law");
2. takes their sampled bounds (9)-(12), builds A (28) and P (31) at the worst case, and checks
   conditions (9)-(11) (positivity), (26), (29), (30), (45), (46) and the eigenvalues (48).

This is an *analysis* tool: it uses ground truth (``H``) and must not be used by the controller.

Units and scale (important: the conditions mix ``k_rho T_rho`` with ``k_alpha T_alpha``)
------------------------------------------------------------------------------------------
rho_bar is in px and (24) gives v in px/s. A world length unit ``L`` (``length_unit``, metres)
is chosen so that v [px/s] is applied to the object as v [L/s]; world lengths rho, r are then
expressed in L. T_rho = rho_bar / rho is in px/L and ``k_rho T_rho`` is the true closed-loop rate
(1/s) of (28). The paper's Sec. 3.5 works in millimetres (T_rho ~ 0.23 px/mm), i.e. L = 1 mm
with v in px/s applied as mm/s; that is the default here. T_0 is in rad/L, so P (its rho row)
and condition (30) depend on L; conditions (26), (29), (46) do not.

Splitting phi_bar into T_0 rho + T_phi phi (21)
-----------------------------------------------
``phi_split="paper"`` implements (22)-(23) with the thresholds of Sec. 3.2: a sample with
|phi| < phi_0 is the singular case "phi = 0". There T_0 = phi_bar / rho if |phi_bar| >=
phi_bar_0 (else 0), and T_phi takes the value of the second line of (22). That expression,
||H|| ||H^-T|| / lambda_min^2(H), is not scale invariant (a homography is defined up to scale)
so we use its scale-free analogue: sigma_max / sigma_min of the local Jacobian J of the
plane-to-image map at G, the largest factor by which J can stretch a small angle. Elsewhere
(|phi| >= phi_0) T_0 = 0 and T_phi = phi_bar / phi. Samples with |phi| >= phi_0 but
|phi_bar| < phi_bar_0, for which the paper's bound T_phi^min = phi_bar_0 / pi does not hold, and
samples where phi_bar and phi have opposite signs (perspective makes parallel lines meet, so
this happens near phi = 0), are counted and reported; they are not discarded.

``phi_split="offset"`` is a well-posed alternative (ours, not the paper's): phi_bar is split at
the image of G into phi_bar_off = angle from the image of y* at G* to the image of y* at G
(zero when rho = 0, so T_0 = phi_bar_off / rho is bounded) and phi_bar_rot = wrap(phi_bar -
phi_bar_off), the image at G of the world angle phi, which has the sign of phi; T_phi =
phi_bar_rot / phi. Then phi_bar = T_0 rho + T_phi phi (mod 2 pi) holds at every sample.

Worst cases and choices
-----------------------
* Ratios are skipped (not counted in the bounds) where their denominator is below
  ``RATIO_DENOMINATOR_MIN`` (rho, |alpha|, |phi| ~ 0); their limits are finite and are approached
  by neighbouring samples.
* With ``forward_only`` (default) only samples satisfying (42) in the image are kept: the
  direction to push is chosen so that (42) holds and the paper states it keeps holding.
* A (28) and the P shown use the worst case of (26): T_rho^max, T_alpha^min, T_phi^max and the
  T_0 bound of larger magnitude. lambda_max(P) in (30) is the largest over the 16 corners of the
  bounds box (P is not monotone in T), with P from :func:`solve_lyapunov` (exact). The printed
  (31) is reported next to it with its residual (its p12, p13 are wrong when T_0 != 0).
* (45): rho_bar_+ is the image distance of the start pose (``Workspace.start``; for a run, its
  first sample) unless given; without a start it is the largest sampled rho_bar (optimistic).
  r_bar = T_rho^max r with r = ``push_radius`` (the largest image lever arm, the worst case),
  and T_rho^min in the numerator; epsilon_alpha = ``epsilon_alpha`` (default 5 deg).
* (29) is checked at every sample with that sample's T (a frozen-T reading); (26) is its worst
  case over the bounds box, so (26) implies (29).

Condition (30) can never hold
-----------------------------
lambda_max(P) is at least the diagonal entry p22 of (31) (which does not involve T_0 and is
exact), and with a = T_alpha k_alpha, p = T_phi k_phi, r = T_rho k_rho, N = a - p - r > 0:
4 k_rho T_rho p22 = 2 (a^2 + p^2 + p r) / (p N) > 2 a^2 / (p N) > 2, since p < a and N < a.
So 1 > 4 k_rho T_rho^max lambda_max(P) fails for every gain and every T, and the paper's
lambda_max(P) = 0.733 of Sec. 3.5 cannot come from (31) with its printed bounds (any T in its
box gives lambda_max(P) > 100). We report (30) as computed; see
:func:`lambda_max_P_lower_bound`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from pushviz_drake.core.angles import signed_angle, wrap_angle
from pushviz_drake.core.camera_model import PinholeCamera, depth_on_plane
from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.lyapunov import lyapunov_matrix, solve_lyapunov, system_matrix

RATIO_DENOMINATOR_MIN = 1e-9
"""Below this |rho| (L), |alpha| or |phi| (rad) the ratio T = x̄ / x is not sampled."""

PhiSplit = Literal["paper", "offset"]


# --------------------------------------------------------------------------------------------
# Inputs
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PlanarPose:
    """Object pose on the plane: centre (x, y) in m, yaw in rad (world frame, CCW positive)."""

    x: float
    y: float
    yaw: float

    def __post_init__(self) -> None:
        if not all(math.isfinite(v) for v in (self.x, self.y, self.yaw)):
            raise ValueError("pose coordinates must be finite")


def _check_range(name: str, r) -> tuple[float, float]:
    lo, hi = (float(v) for v in r)
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise ValueError(f"{name} must be a finite (min, max) pair with min <= max, got {r!r}")
    return lo, hi


@dataclass(frozen=True)
class Workspace:
    """A box of object poses: x, y ranges (m) of the centre G, yaw range (rad), the target pose.

    ``start`` (optional) is the pose the task starts from; it fixes rho_bar_+ of (45).
    Motion directions (the object-fixed y of Sec. 3.1) are sampled over all angles.
    """

    x_range: tuple[float, float]
    y_range: tuple[float, float]
    yaw_range: tuple[float, float]
    target: PlanarPose = PlanarPose(0.0, 0.0, 0.0)
    start: PlanarPose | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "x_range", _check_range("x_range", self.x_range))
        object.__setattr__(self, "y_range", _check_range("y_range", self.y_range))
        yaw = _check_range("yaw_range", self.yaw_range)
        if yaw[1] - yaw[0] > 2.0 * math.pi + 1e-12:
            raise ValueError("yaw_range must span at most 2 pi")
        object.__setattr__(self, "yaw_range", yaw)


@dataclass(frozen=True)
class AnalysisSettings:
    """Choices of the analysis (see the module docstring).

    length_unit: metres per world length unit L (v [px/s] is applied as L/s); paper: 1 mm.
    phi_split: "paper" ((22)-(23) with thresholds) or "offset" (well-posed split).
    phi_0, phi_bar_0: thresholds (rad) of Sec. 3.2 ("arbitrarily small").
    epsilon_alpha: epsilon_alpha of (45) (rad). push_radius: r of (43)-(45) (m).
    rho_bar_plus: rho_bar_+ of (45) (px); None = from the start pose (see module docstring).
    forward_only: keep only samples meeting (42). num_samples, seed: workspace sampling.
    """

    length_unit: float = 1e-3
    phi_split: PhiSplit = "paper"
    phi_0: float = math.radians(1.0)
    phi_bar_0: float = math.radians(1.0)
    epsilon_alpha: float = math.radians(5.0)
    push_radius: float = 0.2
    rho_bar_plus: float | None = None
    forward_only: bool = True
    num_samples: int = 20000
    seed: int = 0

    def __post_init__(self) -> None:
        positive = {
            "length_unit": self.length_unit,
            "phi_0": self.phi_0,
            "phi_bar_0": self.phi_bar_0,
            "epsilon_alpha": self.epsilon_alpha,
            "push_radius": self.push_radius,
        }
        if self.rho_bar_plus is not None:
            positive["rho_bar_plus"] = self.rho_bar_plus
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        if self.phi_split not in ("paper", "offset"):
            raise ValueError(f"phi_split must be 'paper' or 'offset', got {self.phi_split!r}")
        if int(self.num_samples) != self.num_samples or self.num_samples < 1:
            raise ValueError("num_samples must be a positive integer")


# --------------------------------------------------------------------------------------------
# Geometry through H (vectorised)
# --------------------------------------------------------------------------------------------


def _map_points(H: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(N, 2) plane points -> (N, 2) image-frame points."""
    hom = p @ H[:2, :2].T + H[:2, 2]
    w = p @ H[2, :2] + H[2, 2]
    return hom / w[:, None]


def _map_directions(H: np.ndarray, p: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(N, 2) image directions J(p) d of world directions d attached at plane points p.

    J is the Jacobian of the plane-to-image map; the positive factor 1 / w^2 is dropped.
    """
    num = p @ H[:2, :2].T + H[:2, 2]
    w = p @ H[2, :2] + H[2, 2]
    return (d @ H[:2, :2].T) * w[:, None] - num * (d @ H[2, :2])[:, None]


def _jacobian_stretch_ratio(H: np.ndarray, p: np.ndarray) -> np.ndarray:
    """sigma_max / sigma_min of the local Jacobian J at each (N, 2) point (scale free)."""
    num = p @ H[:2, :2].T + H[:2, 2]
    w = p @ H[2, :2] + H[2, 2]
    J = H[None, :2, :2] * w[:, None, None] - num[:, :, None] * H[None, 2, :2][:, None, :]
    s = np.linalg.svd(J, compute_uv=False)
    return s[:, 0] / s[:, 1]


def _heading(theta: np.ndarray) -> np.ndarray:
    return np.column_stack([np.cos(theta), np.sin(theta)])


def check_in_front(H: np.ndarray, points_xy) -> None:
    """Raise ValueError unless every plane point maps with w > 0 (in front of the camera)."""
    w = np.atleast_1d(depth_on_plane(H, points_xy))
    if not np.all(w > 0.0):
        raise ValueError("part of the workspace or target is not in front of the camera")


@dataclass(frozen=True, eq=False)
class StateSamples:
    """World states x and image states x̄ (eq. 6) and factors T (15)-(23) of N samples.

    Arrays are (N,). T entries are NaN where the ratio is not sampled (RATIO_DENOMINATOR_MIN).
    ``case`` per sample: 0 regular, 1 singular (|phi| < phi_0, |phi_bar| >= phi_bar_0),
    2 both small, 3 uncovered (|phi| >= phi_0, |phi_bar| < phi_bar_0); paper split only.
    """

    rho: np.ndarray
    alpha: np.ndarray
    phi: np.ndarray
    rho_bar: np.ndarray
    alpha_bar: np.ndarray
    phi_bar: np.ndarray
    psi_bar: np.ndarray
    T_rho: np.ndarray
    T_alpha: np.ndarray
    T_phi: np.ndarray
    T_0: np.ndarray
    case: np.ndarray

    def __len__(self) -> int:
        return len(self.rho)

    def subset(self, mask: np.ndarray) -> StateSamples:
        """The samples where ``mask`` is True."""
        return StateSamples(**{k: getattr(self, k)[mask] for k in self.__dataclass_fields__})


def state_samples(
    H: np.ndarray,
    G,
    G_star,
    theta,
    theta_star,
    *,
    settings: AnalysisSettings = AnalysisSettings(),
) -> StateSamples:
    """Eq. (6) in the world and in the image, and T of (15), (18), (22)-(23), for N samples.

    G, G_star: (N, 2) or (2,) world centres (m); theta, theta_star: world headings (rad) of
    the motion direction y and its target y*. Raises ValueError when a point is behind the
    camera.
    """
    H = np.asarray(H, dtype=float)
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    n = len(theta)
    G = np.broadcast_to(np.asarray(G, dtype=float), (n, 2))
    G_star = np.broadcast_to(np.asarray(G_star, dtype=float), (n, 2))
    theta_star = np.broadcast_to(np.asarray(theta_star, dtype=float), (n,))
    check_in_front(H, G)
    check_in_front(H, G_star)
    L = settings.length_unit
    y, y_star = _heading(theta), _heading(theta_star)

    # World state, eq. (6); rho in L.
    d = G_star - G
    rho_m = np.hypot(d[:, 0], d[:, 1])
    rho = rho_m / L
    alpha = np.atleast_1d(signed_angle(d, y))
    phi = np.atleast_1d(signed_angle(y_star, y))

    # Image state, eq. (6) in the image frame.
    Gb, Gb_star = _map_points(H, G), _map_points(H, G_star)
    yb = _map_directions(H, G, y)
    yb_star = _map_directions(H, G_star, y_star)
    db = Gb_star - Gb
    rho_bar = np.hypot(db[:, 0], db[:, 1])
    alpha_bar = np.atleast_1d(signed_angle(db, yb))
    phi_bar = np.atleast_1d(signed_angle(yb_star, yb))
    psi_bar = np.atleast_1d(wrap_angle(phi_bar - alpha_bar))

    nan = np.full(n, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        T_rho = np.where(rho > RATIO_DENOMINATOR_MIN, rho_bar / rho, nan)  # (15)
        T_alpha = np.where(np.abs(alpha) > RATIO_DENOMINATOR_MIN, alpha_bar / alpha, nan)  # (18)
        case = np.zeros(n, dtype=int)
        if settings.phi_split == "paper":
            small_phi = np.abs(phi) < settings.phi_0
            small_phi_bar = np.abs(phi_bar) < settings.phi_bar_0
            case[small_phi & ~small_phi_bar] = 1
            case[small_phi & small_phi_bar] = 2
            case[~small_phi & small_phi_bar] = 3
            kappa = _jacobian_stretch_ratio(H, G)
            T_phi = np.where(small_phi, kappa, phi_bar / phi)  # (22)
            T_0 = np.where(  # (23)
                case == 1, np.where(rho > RATIO_DENOMINATOR_MIN, phi_bar / rho, nan), 0.0
            )
        else:
            yb_star_at_G = _map_directions(H, G, y_star)
            phi_off = np.atleast_1d(signed_angle(yb_star, yb_star_at_G))
            phi_rot = np.atleast_1d(wrap_angle(phi_bar - phi_off))
            T_0 = np.where(rho > RATIO_DENOMINATOR_MIN, phi_off / rho, 0.0)
            T_phi = np.where(np.abs(phi) > RATIO_DENOMINATOR_MIN, phi_rot / phi, nan)
    return StateSamples(
        rho=rho, alpha=alpha, phi=phi, rho_bar=rho_bar, alpha_bar=alpha_bar, phi_bar=phi_bar,
        psi_bar=psi_bar, T_rho=T_rho, T_alpha=T_alpha, T_phi=T_phi, T_0=T_0, case=case,
    )


def forward_motion_mask(samples: StateSamples) -> np.ndarray:
    """Condition (42) per sample: |alpha_bar| <= pi/2 and |psi_bar| <= pi/2."""
    half_pi = 0.5 * np.pi
    return (np.abs(samples.alpha_bar) <= half_pi) & (np.abs(samples.psi_bar) <= half_pi)


def sample_workspace(
    H: np.ndarray, workspace: Workspace, settings: AnalysisSettings = AnalysisSettings()
) -> StateSamples:
    """``settings.num_samples`` seeded uniform samples (x, y, yaw, motion direction).

    The motion direction is the object-fixed y at body angle beta ~ U(-pi, pi): world heading
    theta = yaw + beta, target heading theta* = yaw* + beta (so phi = yaw - yaw*). With
    ``settings.forward_only`` the samples violating (42) are dropped.
    """
    rng = np.random.default_rng(settings.seed)
    n = int(settings.num_samples)
    G = np.column_stack([rng.uniform(*workspace.x_range, n), rng.uniform(*workspace.y_range, n)])
    yaw = rng.uniform(*workspace.yaw_range, n)
    beta = rng.uniform(-np.pi, np.pi, n)
    t = workspace.target
    samples = state_samples(
        H, G, np.array([t.x, t.y]), yaw + beta, t.yaw + beta, settings=settings
    )
    return samples.subset(forward_motion_mask(samples)) if settings.forward_only else samples


# --------------------------------------------------------------------------------------------
# Closed loop (7) with (24)-(25) measured through H, for the "along the run" bounds
# --------------------------------------------------------------------------------------------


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
    Gb = _map_points(H, p)[0]
    yb = _map_directions(H, p, _heading(np.array([theta])))[0]
    db = Gb_star - Gb
    rho_bar = math.hypot(db[0], db[1])
    alpha_bar = signed_angle(db, yb) if rho_bar > 0.0 else 0.0
    return rho_bar, alpha_bar, signed_angle(yb_star, yb)


def select_motion_direction(
    H: np.ndarray, start: PlanarPose, target: PlanarPose, gains: Gains, *, grid: int = 3600
) -> float:
    """Body angle beta of the motion direction y minimising V of (54) (T = I) subject to (42).

    This is (53) solved in the image by a dense search over beta (the image analogue of (57),
    since phi_bar itself depends on beta through the perspective). When the gains fail (29) at
    T = I, P of (31) is not positive definite and V has no minimum; then the direction meeting
    (57), alpha_bar = c phi_bar, best is used. Raises ValueError when no direction satisfies
    (42).
    """
    beta = np.linspace(-np.pi, np.pi, grid, endpoint=False)
    s = state_samples(
        H, np.array([start.x, start.y]), np.array([target.x, target.y]),
        start.yaw + beta, target.yaw + beta,
    )
    if gains.k_alpha - gains.k_phi - gains.k_rho > 0.0:  # (29) at T = I
        P = lyapunov_matrix(**gains.as_kwargs())  # (31) with T = I, so T_0 = 0
        x_bar = np.column_stack([s.rho_bar, s.alpha_bar, s.phi_bar])
        cost = np.einsum("ni,ij,nj->n", x_bar, P, x_bar)
    else:
        k_r, k_a, k_p = gains.k_rho, gains.k_alpha, gains.k_phi
        c = (k_p**2 - k_a * k_r + k_a**2) / (k_p**2 + k_p * k_r + k_a**2)  # (57)
        cost = np.abs(s.alpha_bar - c * s.phi_bar)
    cost[~forward_motion_mask(s)] = np.inf
    if not np.isfinite(cost).any():
        raise ValueError("no motion direction satisfies the forward-motion condition (42)")
    return float(beta[int(np.argmin(cost))])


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
    applied (the paper's Sec. 3.5 uses the bare law). beta defaults to
    :func:`select_motion_direction`. Stops (converged) when rho_bar < rho_bar_stop (px) and
    both |alpha_bar|, |phi_bar| < angle_stop (rad): rho converges whatever the angles do
    (rho' = -v cos alpha with v ~ rho cos alpha_bar), and a growing spiral in (alpha, phi) still
    crosses phi = 0 now and then, so both angles are checked. Otherwise runs to t_final, or
    until the object leaves the half-plane in front of the camera.
    """
    H = np.asarray(H, dtype=float)
    check_in_front(H, np.array([[start.x, start.y], [target.x, target.y]]))
    if beta is None:
        beta = select_motion_direction(H, start, target, gains)
    p_star = np.array([[target.x, target.y]])
    Gb_star = _map_points(H, p_star)[0]
    yb_star = _map_directions(H, p_star, _heading(np.array([target.yaw + beta])))[0]
    n_max = int(math.ceil(t_final / dt)) + 1
    log = np.empty((n_max, 6))  # t, x, y, yaw, v, omega
    x, y, yaw = start.x, start.y, start.yaw
    converged = False
    n = 0
    for i in range(n_max):
        if H[2, 0] * x + H[2, 1] * y + H[2, 2] <= 0.0:
            break  # left the half-plane in front of the camera
        rho_bar, alpha_bar, phi_bar = _image_state_scalar(H, (x, y), Gb_star, yb_star, yaw + beta)
        v = gains.k_rho * rho_bar * math.cos(alpha_bar)  # (24)
        omega = gains.k_phi * phi_bar - gains.k_alpha * alpha_bar  # (25)
        log[i] = (i * dt, x, y, yaw, v, omega)
        n = i + 1
        if rho_bar < rho_bar_stop and max(abs(alpha_bar), abs(phi_bar)) < angle_stop:
            converged = True
            break
        speed = v * length_unit  # px/s applied as length_unit/s
        x += speed * math.cos(yaw + beta) * dt  # (7) in Cartesian form: G' = v y
        y += speed * math.sin(yaw + beta) * dt
        yaw += omega * dt  # (7): y' turns at omega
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


# --------------------------------------------------------------------------------------------
# Bounds (9)-(12) and conditions
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TBounds:
    """(min, max) of T_rho (px/L), T_alpha, T_phi (1), T_0 (rad/L): the bounds (9)-(12)."""

    T_rho: tuple[float, float]
    T_alpha: tuple[float, float]
    T_phi: tuple[float, float]
    T_0: tuple[float, float]

    def __post_init__(self) -> None:
        for name in ("T_rho", "T_alpha", "T_phi", "T_0"):
            lo, hi = (float(v) for v in getattr(self, name))
            if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
                raise ValueError(f"{name} bounds must be finite with min <= max")
            object.__setattr__(self, name, (lo, hi))

    def worst_case(self) -> dict[str, float]:
        """The T of (26)'s worst case: T_rho^max, T_alpha^min, T_phi^max, largest |T_0|."""
        T_0 = self.T_0[1] if abs(self.T_0[1]) >= abs(self.T_0[0]) else self.T_0[0]
        return {"T_rho": self.T_rho[1], "T_alpha": self.T_alpha[0], "T_phi": self.T_phi[1],
                "T_0": T_0}

    def corners(self):
        """The 16 corners of the bounds box, as keyword dicts for system_matrix."""
        names = ("T_rho", "T_alpha", "T_phi", "T_0")
        for values in itertools.product(*(getattr(self, n) for n in names)):
            yield dict(zip(names, values, strict=True))


def t_bounds(samples: StateSamples) -> TBounds:
    """Sampled bounds (9)-(12): min and max of each T over the samples (NaNs skipped)."""
    if len(samples) == 0:
        raise ValueError("no samples (is the workspace empty after the (42) filter?)")

    def mm(a):
        a = a[np.isfinite(a)]
        if a.size == 0:
            raise ValueError("no sample defines this ratio")
        return float(a.min()), float(a.max())

    return TBounds(mm(samples.T_rho), mm(samples.T_alpha), mm(samples.T_phi), mm(samples.T_0))


@dataclass(frozen=True)
class Condition:
    """One checked inequality ``lhs rel rhs``; margin = lhs - rhs (positive = satisfied)."""

    label: str
    expression: str
    lhs: float
    relation: str
    rhs: float
    group: str

    @property
    def margin(self) -> float:
        return self.lhs - self.rhs

    @property
    def satisfied(self) -> bool:
        m = self.margin
        return bool(np.isfinite(m) and (m > 0.0 if self.relation == ">" else m >= 0.0))


def condition_26(b: TBounds, g: Gains) -> Condition:
    """(26): T_alpha^min k_alpha - (T_phi^max k_phi + T_rho^max k_rho) > 0 (Theorem 1)."""
    return Condition(
        "(26)", "Ta_min ka > Tp_max kp + Tr_max kr",
        b.T_alpha[0] * g.k_alpha, ">", b.T_phi[1] * g.k_phi + b.T_rho[1] * g.k_rho, "stability",
    )


def condition_29_pointwise(samples: StateSamples, g: Gains) -> Condition:
    """(29) at every sample: min_i (T_alpha k_alpha - T_phi k_phi - T_rho k_rho) > 0."""
    N = samples.T_alpha * g.k_alpha - samples.T_phi * g.k_phi - samples.T_rho * g.k_rho
    N = N[np.isfinite(N)]
    return Condition(
        "(29)", "min over samples of N (32)", float(N.min()) if N.size else math.nan, ">", 0.0,
        "stability",
    )


def lambda_max_P_over_box(b: TBounds, g: Gains) -> float:
    """Largest lambda_max(P) over the 16 box corners, P from solve_lyapunov (inf if A is not
    Hurwitz at a corner, i.e. (29) fails there)."""
    worst = 0.0
    for T in b.corners():
        a, p, r = T["T_alpha"] * g.k_alpha, T["T_phi"] * g.k_phi, T["T_rho"] * g.k_rho
        if not a - p - r > 0.0:
            return math.inf
        P = solve_lyapunov(system_matrix(**g.as_kwargs(), **T))
        worst = max(worst, float(np.linalg.eigvalsh(P).max()))
    return worst


def condition_30(b: TBounds, g: Gains, lambda_max_P: float) -> Condition:
    """(30): 1 > 4 k_rho T_rho^max lambda_max(P) (Theorem 2)."""
    return Condition(
        "(30)", "1 > 4 kr Tr_max lmax(P)", 1.0, ">", 4.0 * g.k_rho * b.T_rho[1] * lambda_max_P,
        "stability",
    )


def condition_45(
    b: TBounds, g: Gains, *, rho_bar_plus: float, r_bar: float, epsilon_alpha: float
) -> Condition:
    """(45): eps_a (T_rho^min k_rho rho_bar_+ / r_bar - k_alpha) >= pi/2 |2 k_phi - k_alpha|."""
    return Condition(
        "(45)", "ea (Tr_min kr rb+ / r_bar - ka) >= pi/2 |2kp - ka|",
        epsilon_alpha * (b.T_rho[0] * g.k_rho * rho_bar_plus / r_bar - g.k_alpha), ">=",
        0.5 * math.pi * abs(2.0 * g.k_phi - g.k_alpha), "angular speed",
    )


def condition_46(b: TBounds, g: Gains) -> Condition:
    """(46): 2 (k_rho T_rho^min + k_phi T_phi^min) > k_alpha T_alpha^max (Prop. 2)."""
    return Condition(
        "(46)", "2 (kr Tr_min + kp Tp_min) > ka Ta_max",
        2.0 * (g.k_rho * b.T_rho[0] + g.k_phi * b.T_phi[0]), ">", g.k_alpha * b.T_alpha[1],
        "angular speed",
    )


def condition_positive_T(b: TBounds) -> Condition:
    """(9)-(11): T_rho^min, T_alpha^min, T_phi^min > 0 (the premise of Prop. 1)."""
    return Condition(
        "(9)-(11)", "min(Tr_min, Ta_min, Tp_min) > 0",
        min(b.T_rho[0], b.T_alpha[0], b.T_phi[0]), ">", 0.0, "stability",
    )


def eigenvalues_48(T: dict[str, float], g: Gains) -> np.ndarray:
    """(48): lambda_rho = -k_rho T_rho, lambda_{alpha,phi} = (-N -+ sqrt(N^2 - 4 kr Tr kp Tp))/2."""
    a, p, r = T["T_alpha"] * g.k_alpha, T["T_phi"] * g.k_phi, T["T_rho"] * g.k_rho
    N = a - p - r  # (32)
    root = np.sqrt(complex(N * N - 4.0 * r * p))
    return np.array([-r, (-N - root) / 2.0, (-N + root) / 2.0])


def lyapunov_residual(A: np.ndarray, P: np.ndarray) -> float:
    """max |A^T P + P A + I|."""
    return float(np.max(np.abs(A.T @ P + P @ A + np.eye(len(A)))))


# --------------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PaperReference:
    """Numbers printed in a paper section, shown next to ours by StabilityReport.format()."""

    bounds: TBounds
    lambda_max_P: float
    note: str = ""


@dataclass(frozen=True, eq=False)
class StabilityReport:
    """Bounds, matrices and conditions of Sec. 3.2-3.5 for one set of samples.

    bounds: sampled (9)-(12). T_worst: the worst case of (26) (A, P and (48) are at it).
    A: (28). P_numeric: solve_lyapunov(A); P_printed: (31) (None when (29) fails at T_worst).
    residual_*: max |A^T P + P A + I|. lambda_max_P: largest over the bounds box (for (30)).
    eigenvalues: (48) at T_worst. conditions: the checks; notes: counts and choices.
    """

    source: str
    gains: Gains
    settings: AnalysisSettings
    num_samples: int
    bounds: TBounds
    T_worst: dict[str, float]
    A: np.ndarray
    P_numeric: np.ndarray | None
    P_printed: np.ndarray | None
    residual_numeric: float
    residual_printed: float
    lambda_max_P: float
    lambda_max_P_worst: float
    eigenvalues: np.ndarray
    rho_bar_plus: float
    r_bar: float
    conditions: tuple[Condition, ...]
    notes: tuple[str, ...] = ()
    reference: PaperReference | None = field(default=None)

    @property
    def all_satisfied(self) -> bool:
        """Whether every condition holds."""
        return all(c.satisfied for c in self.conditions)

    @property
    def failed(self) -> tuple[str, ...]:
        """Labels of the conditions that do not hold."""
        return tuple(c.label for c in self.conditions if not c.satisfied)

    def condition(self, label: str) -> Condition:
        """The condition with this label, e.g. "(26)"."""
        for c in self.conditions:
            if c.label == label:
                return c
        raise KeyError(label)

    def format(self) -> str:
        """A readable multi-line table."""
        L = self.settings.length_unit
        unit = {1.0: "m", 1e-2: "cm", 1e-3: "mm"}.get(L, f"({L:g} m)")
        g = self.gains
        ref = self.reference
        lines = [
            f"Stability check ({self.source}, {self.num_samples} samples)",
            f"  gains: k_rho = {g.k_rho:g}, k_alpha = {g.k_alpha:g}, k_phi = {g.k_phi:g}; "
            f"lengths in {unit} (v [px/s] applied as {unit}/s); phi split: "
            f"{self.settings.phi_split}"
            + (
                f" (phi_0 = {math.degrees(self.settings.phi_0):g} deg, "
                f"phi_bar_0 = {math.degrees(self.settings.phi_bar_0):g} deg)"
                if self.settings.phi_split == "paper"
                else ""
            ),
            "",
            "  Bounds (9)-(12)            min          max" + ("     paper min    paper max"
                                                            if ref else ""),
        ]
        names = {"T_rho": f"T_rho   [px/{unit}]", "T_alpha": "T_alpha [-]",
                 "T_phi": "T_phi   [-]", "T_0": f"T_0     [rad/{unit}]"}
        for key, title in names.items():
            lo, hi = getattr(self.bounds, key)
            row = f"  {title:<22}{lo:>10.4g}   {hi:>10.4g}"
            if ref:
                rlo, rhi = getattr(ref.bounds, key)
                row += f"   {rlo:>10.4g}   {rhi:>10.4g}"
            lines.append(row)
        T = self.T_worst
        lines += [
            "",
            "  Worst case of (26): T_rho = {T_rho:.4g}, T_alpha = {T_alpha:.4g}, "
            "T_phi = {T_phi:.4g}, T_0 = {T_0:.4g}".format(**T),
            "  A (28) = " + _fmt_matrix(self.A, indent=11),
        ]
        if self.P_numeric is not None:
            lines.append("  P (solve_lyapunov) = " + _fmt_matrix(self.P_numeric, indent=23))
            lines.append(
                f"    lambda_max = {self.lambda_max_P_worst:.4g}; "
                f"residual |A'P + PA + I| = {self.residual_numeric:.2e}"
            )
        else:
            lines.append("  P: not computed, (29) fails at the worst case (A is not Hurwitz)")
        if self.P_printed is not None:
            lines.append(
                f"  P printed (31): lambda_max = "
                f"{float(np.linalg.eigvalsh(self.P_printed).max()):.4g}; "
                f"residual = {self.residual_printed:.2e}"
            )
        lam = (f"{self.lambda_max_P:.4g}" if np.isfinite(self.lambda_max_P)
               else "inf (A is not Hurwitz at some corner of the box)")
        lines.append(
            f"  lambda_max(P) over the bounds box (used in (30)) = {lam}"
            + (f"   (paper: {ref.lambda_max_P:g})" if ref else "")
        )
        ev = ", ".join(_fmt_complex(e) for e in self.eigenvalues)
        lines += [
            f"  Eigenvalues (48) at the worst case: {ev}",
            f"  (45) inputs: rho_bar_+ = {self.rho_bar_plus:.4g} px, r_bar = {self.r_bar:.4g} px,"
            f" epsilon_alpha = {self.settings.epsilon_alpha:.4g} rad"
            f" ({math.degrees(self.settings.epsilon_alpha):.3g} deg)",
            "",
            f"  {'condition':<10}{'inequality':<52}{'lhs':>10}{'rhs':>11}{'margin':>11}  ok",
        ]
        for c in self.conditions:
            lines.append(
                f"  {c.label:<10}{c.expression:<52}{c.lhs:>10.4g}{c.rhs:>11.4g}"
                f"{c.margin:>11.4g}  {'yes' if c.satisfied else 'NO'}"
            )
        lines.append("")
        lines.append(
            "  all conditions hold" if self.all_satisfied
            else "  failing: " + ", ".join(self.failed)
        )
        lines += [f"  note: {n}" for n in self.notes]
        if ref and ref.note:
            lines.append(f"  paper: {ref.note}")
        return "\n".join(lines)


def _fmt_matrix(M: np.ndarray, indent: int) -> str:
    rows = ["[" + "  ".join(f"{v:>10.4g}" for v in row) + "]" for row in np.asarray(M)]
    return ("\n" + " " * indent).join(rows)


def _fmt_complex(z: complex) -> str:
    z = complex(z)
    if abs(z.imag) < 1e-12:
        return f"{z.real:.4g}"
    return f"{z.real:.4g}{'+' if z.imag >= 0 else '-'}{abs(z.imag):.4g}j"


def _sample_notes(samples: StateSamples, settings: AnalysisSettings) -> list[str]:
    notes = []
    flips = int(np.sum(samples.phi * samples.phi_bar < 0.0))
    if settings.phi_split == "paper":
        counts = np.bincount(samples.case, minlength=4)
        notes.append(
            f"(22)-(23) cases: {counts[0]} regular, {counts[1]} singular (|phi| < phi_0, "
            f"|phi_bar| >= phi_bar_0), {counts[2]} both below threshold, {counts[3]} with "
            f"|phi| >= phi_0 but |phi_bar| < phi_bar_0 (not covered by the paper)"
        )
        notes.append(
            f"a-priori bounds of Sec. 3.2: T_phi in [phi_bar_0/pi, pi/phi_0] = "
            f"[{settings.phi_bar_0 / math.pi:.3g}, {math.pi / settings.phi_0:.3g}]; the table "
            "uses the sampled bounds"
        )
        if counts[1] == 0:
            notes.append("no singular sample, so T_0 = 0 everywhere by (23)")
        regular = samples.T_phi[(samples.case == 0) | (samples.case == 3)]
        regular = regular[np.isfinite(regular)]
        if regular.size:
            notes.append(
                f"T_phi over |phi| >= phi_0 only: [{regular.min():.4g}, {regular.max():.4g}]; "
                "the rest is the (22) 'phi = 0' value sigma_max/sigma_min of the local "
                "Jacobian"
            )
    notes.append(f"{flips} samples have phi_bar and phi of opposite signs")
    return notes


def evaluate(
    samples: StateSamples,
    gains: Gains,
    *,
    settings: AnalysisSettings = AnalysisSettings(),
    rho_bar_plus: float | None = None,
    source: str = "samples",
    notes: tuple[str, ...] = (),
    reference: PaperReference | None = None,
) -> StabilityReport:
    """Bounds (9)-(12) of ``samples`` and every condition, as a StabilityReport.

    rho_bar_plus (px) for (45): ``settings.rho_bar_plus``, else this argument, else the largest
    sampled rho_bar.
    """
    b = t_bounds(samples)
    return report_from_bounds(
        b, gains, settings=settings,
        rho_bar_plus=next(
            v for v in (settings.rho_bar_plus, rho_bar_plus, float(samples.rho_bar.max()))
            if v is not None
        ),
        source=source, num_samples=len(samples),
        extra_conditions=(condition_29_pointwise(samples, gains),),
        notes=tuple(_sample_notes(samples, settings)) + tuple(notes), reference=reference,
    )


def report_from_bounds(
    b: TBounds,
    gains: Gains,
    *,
    settings: AnalysisSettings = AnalysisSettings(),
    rho_bar_plus: float,
    source: str = "bounds",
    num_samples: int = 0,
    extra_conditions: tuple[Condition, ...] = (),
    notes: tuple[str, ...] = (),
    reference: PaperReference | None = None,
) -> StabilityReport:
    """All conditions for given bounds (9)-(12). (29) is checked at the worst case unless a
    pointwise (29) is passed in ``extra_conditions``."""
    T = b.worst_case()
    A = system_matrix(**gains.as_kwargs(), **T)  # (28)
    N = T["T_alpha"] * gains.k_alpha - T["T_phi"] * gains.k_phi - T["T_rho"] * gains.k_rho
    if N > 0.0:
        P_num = solve_lyapunov(A)
        P_pr = lyapunov_matrix(**gains.as_kwargs(), **T)  # (31)
        res_num, res_pr = lyapunov_residual(A, P_num), lyapunov_residual(A, P_pr)
        lam_worst = float(np.linalg.eigvalsh(P_num).max())
    else:
        P_num = P_pr = None
        res_num = res_pr = lam_worst = math.nan
    lam_box = lambda_max_P_over_box(b, gains)
    if N > 0.0:
        bound = 4.0 * gains.k_rho * T["T_rho"] * lambda_max_P_lower_bound(T, gains)
        notes = notes + (
            f"(30) cannot hold for any gains: lambda_max(P) >= p22 of (31), and "
            f"4 k_rho T_rho p22 = 2 (a^2 + p^2 + p r) / (p N) > 2 (here {bound:.3g})",
        )
    r_bar = b.T_rho[1] * settings.push_radius / settings.length_unit
    conds = [condition_positive_T(b), condition_26(b, gains)]
    pointwise = [c for c in extra_conditions if c.label == "(29)"]
    conds += pointwise or [Condition("(29)", "N (32) at the worst case", N, ">", 0.0, "stability")]
    conds += [
        condition_30(b, gains, lam_box),
        condition_45(b, gains, rho_bar_plus=rho_bar_plus, r_bar=r_bar,
                     epsilon_alpha=settings.epsilon_alpha),
        condition_46(b, gains),
    ]
    return StabilityReport(
        source=source, gains=gains, settings=settings, num_samples=num_samples, bounds=b,
        T_worst=T, A=A, P_numeric=P_num, P_printed=P_pr, residual_numeric=res_num,
        residual_printed=res_pr, lambda_max_P=lam_box, lambda_max_P_worst=lam_worst,
        eigenvalues=eigenvalues_48(T, gains), rho_bar_plus=rho_bar_plus, r_bar=r_bar,
        conditions=tuple(conds), notes=notes, reference=reference,
    )


def analyze_workspace(
    H: np.ndarray,
    workspace: Workspace,
    gains: Gains,
    settings: AnalysisSettings = AnalysisSettings(),
    *,
    reference: PaperReference | None = None,
) -> StabilityReport:
    """Sample the workspace (:func:`sample_workspace`) and evaluate all conditions."""
    samples = sample_workspace(H, workspace, settings)
    rho_bar_plus = None
    if workspace.start is not None:
        s = workspace.start
        t = workspace.target
        rho_bar_plus = float(state_samples(H, [s.x, s.y], [t.x, t.y], s.yaw, t.yaw).rho_bar[0])
    kept = f", {len(samples)} of {settings.num_samples} kept by (42)" if settings.forward_only \
        else ""
    return evaluate(
        samples, gains, settings=settings, rho_bar_plus=rho_bar_plus,
        source=f"workspace x {list(workspace.x_range)} m, y {list(workspace.y_range)} m, yaw "
        f"[{math.degrees(workspace.yaw_range[0]):g}, {math.degrees(workspace.yaw_range[1]):g}]"
        f" deg; seed {settings.seed}{kept}",
        reference=reference,
    )


def analyze_run(
    H: np.ndarray,
    start: PlanarPose,
    target: PlanarPose,
    gains: Gains,
    settings: AnalysisSettings = AnalysisSettings(),
    *,
    reference: PaperReference | None = None,
    dt: float = 0.02,
    t_final: float = 600.0,
) -> tuple[StabilityReport, ClosedLoopRun]:
    """Bounds along the closed-loop run from ``start`` (the paper's "simulated results").

    The run is :func:`simulate_closed_loop` (Euler step ``dt`` s up to ``t_final`` s); every
    step is one sample. rho_bar_+ of (45) is rho_bar at the start unless set in ``settings``.
    Raises ValueError when the run has fewer than two steps (start already at the target).
    """
    run = simulate_closed_loop(
        H, gains, start, target, length_unit=settings.length_unit, dt=dt, t_final=t_final
    )
    if len(run.t) < 2:
        raise ValueError("the closed-loop run stopped at once: is the start at the target?")
    samples = run_samples(H, run, settings)
    r = settings.push_radius / settings.length_unit  # L; v [px/s] is a speed in L/s
    within_43 = np.abs(run.omega) <= run.v / r
    notes = (
        f"run: beta = {math.degrees(run.beta):.4g} deg (select_motion_direction), "
        f"{'converged' if run.converged else 'NOT converged'} at t = {run.t[-1]:.4g} s, "
        f"min v = {run.v.min():.3g} px/s",
        f"along the run |omega| <= v/r (43) held at {100.0 * within_43.mean():.1f}% of steps "
        f"(r = {settings.push_radius:g} m)",
        f"(42) held at {100.0 * forward_motion_mask(samples).mean():.1f}% of steps",
    )
    report = evaluate(
        samples, gains, settings=settings, rho_bar_plus=float(samples.rho_bar[0]),
        source=f"closed-loop run from ({start.x:g} m, {start.y:g} m, "
        f"{math.degrees(start.yaw):g} deg), Euler dt = {dt:g} s",
        notes=notes, reference=reference,
    )
    return report, run


# --------------------------------------------------------------------------------------------
# The paper's Sec. 3.5 illustrative scenario
# --------------------------------------------------------------------------------------------

PAPER_SEC35_GAINS = Gains(k_rho=0.2, k_alpha=0.7, k_phi=0.4)
"""Gains of Sec. 3.5."""

PAPER_SEC35_FOCAL_LENGTH = 6e-3
"""Focal length of Sec. 3.5 (m)."""

PAPER_SEC35_PIXEL_PITCH = 8e-6
"""Pixel pitch (m) we assume for Sec. 3.5 (the paper gives none): fx = fy = 6 mm / 8 um = 750 px.

The 640 x 640 image then sees the whole default workspace, and T_rho (proportional to fx, the
only T that depends on it) comes out close to the paper's 0.22-0.25 px/mm."""

PAPER_SEC35_CAMERA_POSITION = (-2.0, 1.0, 2.0)
"""Camera position of Sec. 3.5 (m)."""

PAPER_SEC35_LOOK_AT = (-0.25, 0.5, 0.0)
"""Our reading of the camera orientation of Sec. 3.5: aimed at the midpoint of start and target.

The printed "orientation angles (-20, -10, 0) deg" come without a convention or a reference
orientation. Applied (as x-y-z Euler angles, about world or camera axes, either order) to a
nadir camera or to a horizontal one, they leave both object and target outside a 750 px / 640 px
image; applied as an offset to a camera already aimed at the target or at the object, some
conventions see both, some do not. We keep the sense of the scenario (a camera above and beside
the workspace looking at object and target) and aim it at the centre of the task, roll 0."""

PAPER_SEC35_START = PlanarPose(-0.5, 1.0, math.radians(45.0))
"""Object start of Sec. 3.5: (-500, 1000) mm, phi = 45 deg (target yaw 0)."""

PAPER_SEC35_TARGET = PlanarPose(0.0, 0.0, 0.0)
"""Target of Sec. 3.5: the origin."""

PAPER_SEC35_WORKSPACE = Workspace(
    x_range=(-0.6, 0.1), y_range=(-0.1, 1.1), yaw_range=(math.radians(-45.0), math.radians(90.0)),
    target=PAPER_SEC35_TARGET, start=PAPER_SEC35_START,
)
"""Our workspace for Sec. 3.5: the box around start and target with a 0.1 m margin, yaw from
-45 to 90 deg (the run goes from 45 deg to 0 and may overshoot)."""

PAPER_SEC35_REFERENCE = PaperReference(
    bounds=TBounds(T_rho=(0.223, 0.247), T_alpha=(0.885, 1.070), T_phi=(0.888, 1.043),
                   T_0=(2.546, 5.193)),
    lambda_max_P=0.733,
    note="Sec. 3.5 prints these bounds along its run and lambda_max(P) = 0.733, and states "
    "that (26) and (30) hold",
)
"""The numbers printed in Sec. 3.5 (T_rho in px/mm, T_0 in the paper's unspecified unit)."""


def paper_sec35_camera(pixel_pitch: float = PAPER_SEC35_PIXEL_PITCH) -> PinholeCamera:
    """The Sec. 3.5 camera: 6 mm focal length, 640 x 640 px, at (-2, 1, 2) m (see above)."""
    f_px = PAPER_SEC35_FOCAL_LENGTH / pixel_pitch
    return PinholeCamera.from_look_at(
        position=PAPER_SEC35_CAMERA_POSITION, look_at=PAPER_SEC35_LOOK_AT, roll=0.0,
        width=640, height=640, fx=f_px, fy=f_px,
    )


def lambda_max_P_lower_bound(T: dict[str, float], g: Gains) -> float:
    """p22 of (31), a lower bound of lambda_max(P) (a diagonal entry), independent of T_0.

    It shows that (30) can never hold: 4 k_rho T_rho p22 = 2 (a^2 + p^2 + p r) / (p N) > 2
    with a = T_alpha k_alpha, p = T_phi k_phi, r = T_rho k_rho, N = a - p - r, because
    p N < a^2 when (29) holds.
    """
    a, p, r = T["T_alpha"] * g.k_alpha, T["T_phi"] * g.k_phi, T["T_rho"] * g.k_rho
    N = a - p - r
    return (a * a + p * p + p * r) / (2.0 * p * r * N)
