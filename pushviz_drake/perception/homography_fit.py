"""Fitting body-to-image homographies to marker corners, several bodies in one pass.

:func:`fit_homographies` fits one homography per body from stacked point pairs (the pushers'
single markers of a frame together, the object's markers on their own), with one batched SVD
and one batched solve instead of a chain of small NumPy calls per body: the features of a
projected-mode frame are a few dozen points, so the per-call overhead, not the arithmetic,
is their cost.
"""

from __future__ import annotations

import numpy as np


def normalising_transforms(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hartley's similarity of each of the (B, n, 2) point sets: centroid to the origin, RMS
    distance from it sqrt(2). Returns the (B, 3, 3) transforms and the (B, n, 2) mapped
    points."""
    n = points.shape[1]
    # np.add.reduce(x) / n is what np.mean computes, without its per-call overhead.
    mean = np.add.reduce(points, axis=1) / n
    centred = points - mean[:, None, :]
    scale = np.sqrt(np.add.reduce(np.add.reduce(centred**2, axis=2), axis=1) / n)
    k = np.sqrt(2.0) / np.where(scale > 0, scale, np.sqrt(2.0))
    T = np.zeros((len(points), 3, 3))
    T[:, 0, 0] = T[:, 1, 1] = k
    T[:, :2, 2] = -k[:, None] * mean
    T[:, 2, 2] = 1.0
    return T, k[:, None, None] * points + T[:, None, :2, 2]


def fit_homographies(
    body: np.ndarray, image: np.ndarray, *, iterations: int = 10
) -> list[np.ndarray | None]:
    """Least-squares homography body (m) -> image (px) of each of B bodies, or None.

    ``body`` and ``image``: (B, n, 2) point pairs, n >= 4 the same for all. Normalised DLT
    (Hartley), then, with more than 4 pairs, Levenberg-Marquardt on the image-space
    reprojection error (the maximum-likelihood fit for i.i.d. Gaussian corner noise). Plain
    float64 NumPy: on exact correspondences the result is exact to ~1e-9 px
    (``cv2.findHomography`` stops at ~1e-5 px). None for a degenerate configuration (e.g.
    collinear points) or a fit that is not finite.
    """
    body = np.asarray(body, dtype=float)
    image = np.asarray(image, dtype=float)
    count, n = body.shape[:2]
    T_b, b = normalising_transforms(body)
    T_i, q = normalising_transforms(image)
    A = np.zeros((count, 2 * n, 9))
    A[:, 0::2, 0:2] = b
    A[:, 0::2, 2] = 1.0
    A[:, 0::2, 6:8] = -q[:, :, :1] * b
    A[:, 0::2, 8] = -q[:, :, 0]
    A[:, 1::2, 3:5] = b
    A[:, 1::2, 5] = 1.0
    A[:, 1::2, 6:8] = -q[:, :, 1:] * b
    A[:, 1::2, 8] = -q[:, :, 1]
    try:
        _, singular, vt = np.linalg.svd(A)
    except np.linalg.LinAlgError:
        if count == 1:
            return [None]
        return [
            fit_homographies(body[k : k + 1], image[k : k + 1], iterations=iterations)[0]
            for k in range(count)
        ]
    Hn = vt[:, -1].reshape(count, 3, 3)
    ok = np.abs(Hn[:, 2, 2]) >= 1e-12
    if singular.shape[1] >= 8:
        ok &= singular[:, 7] >= 1e-12 * singular[:, 0]
    Hn = Hn / np.where(ok, Hn[:, 2, 2], 1.0)[:, None, None]
    if n > 4:
        for k in np.flatnonzero(ok):
            Hn[k] = _refine(Hn[k], b[k], q[k], iterations)
    H = np.linalg.solve(T_i, Hn @ T_b)
    fits: list[np.ndarray | None] = []
    for k in range(count):
        if not ok[k] or not np.all(np.isfinite(H[k])) or abs(H[k, 2, 2]) < 1e-300:
            fits.append(None)
        else:
            fits.append(H[k] / H[k, 2, 2])
    return fits


def fit_homography(body: np.ndarray, image: np.ndarray, *, iterations: int = 10):
    """:func:`fit_homographies` of one body's (n, 2) point pairs: a 3 x 3 array or None."""
    return fit_homographies(body[None], image[None], iterations=iterations)[0]


def _refine(H: np.ndarray, b: np.ndarray, q: np.ndarray, iterations: int) -> np.ndarray:
    """Levenberg-Marquardt on H's 8 free entries (H[2, 2] = 1) minimising |H(b) - q|^2."""
    h = H.reshape(-1)[:8].copy()
    x, y = b[:, 0], b[:, 1]

    def residual_and_jacobian(h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w = h[6] * x + h[7] * y + 1.0
        u = (h[0] * x + h[1] * y + h[2]) / w
        v = (h[3] * x + h[4] * y + h[5]) / w
        J = np.zeros((2 * len(b), 8))
        J[0::2, 0] = x / w
        J[0::2, 1] = y / w
        J[0::2, 2] = 1.0 / w
        J[1::2, 3:6] = J[0::2, 0:3]
        J[0::2, 6:8] = -(u / w)[:, None] * b
        J[1::2, 6:8] = -(v / w)[:, None] * b
        r = np.empty(2 * len(b))
        r[0::2] = u - q[:, 0]
        r[1::2] = v - q[:, 1]
        return r, J

    r, J = residual_and_jacobian(h)
    cost = r @ r
    damping = 1e-3
    for _ in range(iterations):
        if cost <= 1e-24 * len(r):  # exact correspondences: nothing left to refine
            break
        g = J.T @ r
        N = J.T @ J
        step = np.linalg.solve(N + damping * np.diag(np.diag(N) + 1e-12), -g)
        if np.linalg.norm(step) <= 1e-12 * (1.0 + np.linalg.norm(h)):
            break
        r_new, J_new = residual_and_jacobian(h + step)
        cost_new = r_new @ r_new
        if cost_new < cost:
            h, r, J = h + step, r_new, J_new
            converged = cost - cost_new <= 1e-10 * cost
            cost = cost_new
            damping *= 0.1
            if converged:
                break
        else:
            damping *= 10.0
    return np.append(h, 1.0).reshape(3, 3)


def keeps_orientation(H: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Per homography of the (B, 3, 3) ``H``: True when it is orientation-preserving on all of
    its (B, m, 2) ``points`` and none of them cross the horizon."""
    w = points[..., 0] * H[:, None, 2, 0] + points[..., 1] * H[:, None, 2, 1] + H[:, None, 2, 2]
    one_side = np.all(w > 0, axis=1) | np.all(w < 0, axis=1)
    # The Jacobian determinant of a mapped point is det(H) / w^3.
    with np.errstate(divide="ignore", invalid="ignore"):
        preserving = np.all(np.linalg.det(H)[:, None] / w**3 > 0, axis=1)
    return one_side & preserving


def squared_distances(H: np.ndarray, body: np.ndarray, image: np.ndarray) -> np.ndarray:
    """Squared distance (px^2) between ``H(body)`` and ``image``, point by point."""
    w = body[:, 0] * H[2, 0] + body[:, 1] * H[2, 1] + H[2, 2]
    u = (body[:, 0] * H[0, 0] + body[:, 1] * H[0, 1] + H[0, 2]) / w
    v = (body[:, 0] * H[1, 0] + body[:, 1] * H[1, 1] + H[1, 2]) / w
    return (u - image[:, 0]) ** 2 + (v - image[:, 1]) ** 2
