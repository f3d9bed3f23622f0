"""Planar homographies: carrying body-fixed points and directions into the image.

A homography ``H`` here maps homogeneous body-frame points (metres, on the body's top face) to
homogeneous image-frame points (pixels, x right, y up). It is measured from the image (marker
corners with a known layout on the body), never taken from a camera model.
"""

from __future__ import annotations

import numpy as np


def apply_homography(H: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Map (2,) or (N, 2) points through the 3 x 3 homography ``H``."""
    points = np.asarray(points, dtype=float)
    flat = points.reshape(-1, 2)
    homogeneous = np.empty((len(flat), 3))
    homogeneous[:, :2] = flat
    homogeneous[:, 2] = 1.0
    homogeneous = homogeneous @ np.asarray(H, dtype=float).T
    mapped = homogeneous[:, :2] / homogeneous[:, 2:3]
    return mapped[0] if points.ndim == 1 else mapped


def homography_jacobian(H: np.ndarray, point: np.ndarray) -> np.ndarray:
    """2 x 2 derivative of the mapped point with respect to the body point at ``point``."""
    H = np.asarray(H, dtype=float)
    x, y = np.asarray(point, dtype=float)
    num = H[:2, :2] @ np.array([x, y]) + H[:2, 2]
    den = H[2, 0] * x + H[2, 1] * y + H[2, 2]
    return (H[:2, :2] * den - np.outer(num, H[2, :2])) / den**2


def map_direction(H: np.ndarray, point: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Unit image direction of the body direction ``direction`` attached at body ``point``."""
    d = homography_jacobian(H, point) @ np.asarray(direction, dtype=float)
    return d / np.linalg.norm(d)


def unmap_direction(H: np.ndarray, point: np.ndarray, image_direction: np.ndarray) -> np.ndarray:
    """Unit body direction whose image at body ``point`` is ``image_direction``."""
    d = np.linalg.solve(homography_jacobian(H, point), np.asarray(image_direction, dtype=float))
    return d / np.linalg.norm(d)


def invert_homography(H: np.ndarray) -> np.ndarray:
    """The inverse map, normalised so that its [2, 2] entry is 1 where possible."""
    Hi = np.linalg.inv(np.asarray(H, dtype=float))
    return Hi / Hi[2, 2] if abs(Hi[2, 2]) > 1e-12 else Hi
