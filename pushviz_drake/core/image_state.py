"""The measured state x̄ = (rho_bar, alpha_bar, phi_bar) of eq. (6), computed in the image.

Proposition 1 relates it to the world state by x̄ = T x (8); the controller only ever sees x̄.
All quantities are in the right-handed image frame (x right, y up): rho_bar in pixels, angles
in radians wrapped to (-pi, pi].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.angles import signed_angle, wrap_angle
from pushviz_drake.core.lyapunov import lyapunov_matrix

RHO_EPS = 1e-9
"""Below this image distance (px) the direction u towards the goal is undefined; alpha_bar = 0."""


@dataclass(frozen=True)
class ImageState:
    """Image state of eq. (6) plus psi_bar = wrap(phi_bar - alpha_bar) of Sec. 3.4.

    rho_bar: image distance |G* - G| (px). alpha_bar: angle from u (towards the goal) to the
    motion direction y. phi_bar: angle from y* to y. psi_bar: angle from y* to u (constraint (42)).
    """

    rho_bar: float
    alpha_bar: float
    phi_bar: float
    psi_bar: float

    def as_array(self) -> np.ndarray:
        """x̄ = [rho_bar, alpha_bar, phi_bar] as a (3,) array."""
        return np.array([self.rho_bar, self.alpha_bar, self.phi_bar])


def image_state(G, G_star, y, y_star) -> ImageState:
    """Eq. (6) applied to the image centre G, target centre G*, and directions y, y*.

    rho = |G* - G|, u = (G* - G) / rho, alpha = atan2((u x y)_z, u.y),
    phi = atan2((y* x y)_z, y*.y), psi = wrap(phi - alpha). ``y`` and ``y_star`` need not be
    unit vectors. When rho < RHO_EPS (the object is on the goal in the image) u is undefined and
    alpha_bar is reported as 0, so psi_bar = phi_bar; the control law then gives v = 0 there.
    """
    G = np.asarray(G, dtype=float)
    d = np.asarray(G_star, dtype=float) - G
    rho = float(np.hypot(d[0], d[1]))
    if not np.isfinite(rho):
        raise ValueError("image points must be finite")
    alpha = signed_angle(d, y) if rho >= RHO_EPS else 0.0
    phi = signed_angle(y_star, y)
    psi = wrap_angle(phi - alpha)
    return ImageState(rho_bar=rho, alpha_bar=float(alpha), phi_bar=float(phi), psi_bar=float(psi))


def lyapunov_value(state: ImageState, *, k_rho: float, k_alpha: float, k_phi: float) -> float:
    """V of eq. (54): x̄ᵀ P x̄ with P of eq. (31) at T = I (so T_0 = 0)."""
    P = lyapunov_matrix(k_rho=k_rho, k_alpha=k_alpha, k_phi=k_phi)
    x = state.as_array()
    return float(x @ P @ x)


def lyapunov_values(states, *, k_rho: float, k_alpha: float, k_phi: float) -> np.ndarray:
    """:func:`lyapunov_value` of every row of ``states`` ((N, >= 3), columns rho_bar,
    alpha_bar, phi_bar, ...): (N,), bit for bit (NumPy's stacked matmul makes the same
    vector-matrix and dot products per row as ``x @ P @ x``)."""
    P = lyapunov_matrix(k_rho=k_rho, k_alpha=k_alpha, k_phi=k_phi)
    x = np.array(np.asarray(states, dtype=float)[:, :3])[:, None, :]  # (N, 1, 3), contiguous
    return (x @ P @ x.transpose(0, 2, 1))[:, 0, 0]
