"""Linearised closed loop (28) and the Lyapunov matrix (31) of the paper.

``T`` values are the image-to-world distortion factors of eq. (8): ``T_rho`` (px per metre),
``T_alpha``, ``T_phi`` (dimensionless) and ``T_0`` (rad per metre). With ``T = I`` (the
approximation (54) the controller uses, since T is unknown) the matrices are functions of the
gains only.
"""

from __future__ import annotations

import numpy as np


def system_matrix(
    *, k_rho: float, k_alpha: float, k_phi: float,
    T_rho: float = 1.0, T_alpha: float = 1.0, T_phi: float = 1.0, T_0: float = 0.0,
) -> np.ndarray:
    """A of eq. (28): the closed loop (27) linearised at x = 0, state (rho, alpha, phi)."""
    a, p, r = T_alpha * k_alpha, T_phi * k_phi, T_rho * k_rho
    return np.array(
        [
            [-r, 0.0, 0.0],
            [k_phi * T_0, r - a, p],
            [k_phi * T_0, -a, p],
        ]
    )


def lyapunov_matrix(
    *, k_rho: float, k_alpha: float, k_phi: float,
    T_rho: float = 1.0, T_alpha: float = 1.0, T_phi: float = 1.0, T_0: float = 0.0,
) -> np.ndarray:
    """P of eq. (31), the solution of A^T P + P A = -I for A of eq. (28).

    Raises ValueError when N of eq. (32) is not positive (condition (29) fails: A is not
    Hurwitz and P is not positive definite).
    """
    a, p, r = T_alpha * k_alpha, T_phi * k_phi, T_rho * k_rho
    t0 = T_0 * k_phi
    N = a - p - r  # eq. (32)
    if not N > 0.0:
        raise ValueError(
            f"condition (29) fails: T_alpha k_alpha - T_phi k_phi - T_rho k_rho = {N:.4g} <= 0"
        )
    p11 = (t0**2 * (a + p) + a * p * N) / a
    p12 = t0 * (p * r + (a - p) ** 2) / a
    p13 = t0 * (a * r - (a - p) ** 2) / a
    p22 = a**2 + p**2 + p * r
    p23 = -(a**2) - p**2 + a * r
    p33 = (a - r) ** 2 + p**2 + p * r
    M = np.array([[p11, p12, p13], [p12, p22, p23], [p13, p23, p33]])
    return M / (2.0 * p * r * N)


def solve_lyapunov(A: np.ndarray, Q: np.ndarray | None = None) -> np.ndarray:
    """The symmetric P with A^T P + P A = -Q (Q = I by default), by a Kronecker-form solve.

    This is the numerical reference for (31). With T_0 != 0 the printed p12 and p13 of (31)
    do not satisfy the equation (the other four entries do); callers that need the exact P
    (lambda_max in condition (30)) use this function.
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    Q = np.eye(n) if Q is None else np.asarray(Q, dtype=float)
    eye = np.eye(n)
    # Row-major vec: vec(A^T P) = (A^T kron I) vec(P), vec(P A) = (I kron A^T) vec(P).
    K = np.kron(A.T, eye) + np.kron(eye, A.T)
    P = np.linalg.solve(K, -Q.reshape(-1)).reshape(n, n)
    return 0.5 * (P + P.T)
