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

The conditions on these bounds are in :mod:`pushviz_drake.core.stability_conditions`, the
closed-loop run in :mod:`pushviz_drake.core.stability_run`, the entry points
(:func:`~pushviz_drake.core.stability_analysis.analyze_workspace`, ``analyze_run``) in
:mod:`pushviz_drake.core.stability_analysis`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from pushviz_drake.core.angles import signed_angle, wrap_angle
from pushviz_drake.core.camera_model import depth_on_plane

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


def map_plane_points(H: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(N, 2) plane points -> (N, 2) image-frame points."""
    hom = p @ H[:2, :2].T + H[:2, 2]
    w = p @ H[2, :2] + H[2, 2]
    return hom / w[:, None]


def map_plane_directions(H: np.ndarray, p: np.ndarray, d: np.ndarray) -> np.ndarray:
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


def unit_headings(theta: np.ndarray) -> np.ndarray:
    """(N, 2) unit vectors at world headings theta (rad)."""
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
    y, y_star = unit_headings(theta), unit_headings(theta_star)

    # World state, eq. (6); rho in L.
    d = G_star - G
    rho_m = np.hypot(d[:, 0], d[:, 1])
    rho = rho_m / L
    alpha = np.atleast_1d(signed_angle(d, y))
    phi = np.atleast_1d(signed_angle(y_star, y))

    # Image state, eq. (6) in the image frame.
    Gb, Gb_star = map_plane_points(H, G), map_plane_points(H, G_star)
    yb = map_plane_directions(H, G, y)
    yb_star = map_plane_directions(H, G_star, y_star)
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
            yb_star_at_G = map_plane_directions(H, G, y_star)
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
# Bounds (9)-(12)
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
