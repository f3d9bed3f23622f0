"""A pure-NumPy pinhole camera in Drake's conventions, and its plane-to-image homography.

Camera frame ``C`` (Drake's ``RgbdSensor`` convention): origin at the optical centre, +z along
the optical axis (forward), +x to the right of the image, +y down the image. Pixels follow
Drake's ``CameraInfo``: ``u = fx X/Z + cx``, ``v = fy Y/Z + cy`` for a point ``(X, Y, Z)`` in
``C``; pixel ``(i, j)`` is centred at ``(u, v) = (i, j)``, so the image covers
``u in [-0.5, width - 0.5]``, ``v in [-0.5, height - 0.5]`` and the centred principal point is
``(width / 2 - 0.5, height / 2 - 0.5)`` (what ``CameraInfo(width, height, fov_y)`` uses).

The *image frame* of the controller (see :mod:`pushviz_drake.core.angles`) is right-handed with
y up: ``(x, y) = (u, -v)``. :func:`plane_to_image_homography` maps world-plane points straight
into that frame; for a camera above the plane it preserves orientation (positive Jacobian
determinant at every visible point), which the sign arguments of Sec. 3.2 rely on.

This module is ground truth: evaluation, tests, the *projected* feature source and the stability
analysis may use it; the controller side must not (DESIGN.md, "the controller side is
uncalibrated").
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

ROTATION_TOLERANCE = 1e-6
"""Largest accepted |R^T R - I| entry and |det R - 1| for a camera orientation."""

HOMOGRAPHY_RCOND_MIN = 1e-12
"""Smallest accepted reciprocal condition number of the plane-to-image homography."""

_WORLD_UP = np.array([0.0, 0.0, 1.0])
_LOOK_DOWN_COS = 1.0 - 1e-12  # |cos| of optical axis vs world z beyond which "up" is undefined


def look_at_rotation(position, look_at, roll: float = 0.0) -> np.ndarray:
    """R_WC of a Drake camera frame at ``position`` whose optical axis passes through ``look_at``.

    With ``roll = 0`` the image x axis (+x_C) is horizontal and the image "up" (-y_C) has a
    positive world z component, as for a camera held upright. ``roll`` (rad) then rotates the
    camera about its optical axis: positive roll turns +x_C towards +y_C (the scene appears
    rotated counter-clockwise in the image). When the camera looks straight down (or up) world
    +y is used as the image-up hint, so that image up = world +y for a nadir camera.

    Raises ValueError when ``position`` and ``look_at`` coincide.
    """
    p = np.asarray(position, dtype=float).reshape(3)
    t = np.asarray(look_at, dtype=float).reshape(3)
    forward = t - p
    distance = np.linalg.norm(forward)
    if not np.isfinite(distance) or distance <= 0.0:
        raise ValueError("look_at must differ from the camera position")
    z_C = forward / distance
    up = _WORLD_UP if abs(z_C @ _WORLD_UP) < _LOOK_DOWN_COS else np.array([0.0, 1.0, 0.0])
    x_C = np.cross(z_C, up)
    x_C /= np.linalg.norm(x_C)
    y_C = np.cross(z_C, x_C)  # so that x_C x y_C = z_C (right-handed), y_C points image-down
    c, s = np.cos(roll), np.sin(roll)
    x_rolled = c * x_C + s * y_C
    y_rolled = -s * x_C + c * y_C
    return np.column_stack([x_rolled, y_rolled, z_C])


def _validated_pose(X_WC) -> np.ndarray:
    """X_WC as a read-only 4 x 4 array, from a 4 x 4 array or an (R_WC, p_WC) pair."""
    if isinstance(X_WC, tuple | list) and len(X_WC) == 2:
        R = np.asarray(X_WC[0], dtype=float)
        p = np.asarray(X_WC[1], dtype=float).reshape(-1)
        if R.shape != (3, 3) or p.shape != (3,):
            raise ValueError("X_WC as (R, p) needs a 3 x 3 R and a 3-vector p")
        X = np.eye(4)
        X[:3, :3] = R
        X[:3, 3] = p
    else:
        X = np.array(X_WC, dtype=float)
        if X.shape != (4, 4):
            raise ValueError("X_WC must be a 4 x 4 transform or an (R_WC, p_WC) pair")
    if not np.all(np.isfinite(X)):
        raise ValueError("X_WC must be finite")
    R = X[:3, :3]
    if (
        np.max(np.abs(R.T @ R - np.eye(3))) > ROTATION_TOLERANCE
        or abs(np.linalg.det(R) - 1.0) > ROTATION_TOLERANCE
        or np.max(np.abs(X[3] - [0.0, 0.0, 0.0, 1.0])) > 0.0
    ):
        raise ValueError("X_WC must be a rigid transform (orthonormal R with det +1)")
    X.setflags(write=False)
    return X


@dataclass(frozen=True, eq=False)
class PinholeCamera:
    """An ideal pinhole camera: image size (px), intrinsics (px) and pose X_WC.

    ``X_WC`` may be given as a 4 x 4 homogeneous transform or as an ``(R_WC, p_WC)`` pair; it is
    stored as a read-only 4 x 4 array. Raises ValueError for non-positive sizes or focal
    lengths, non-finite intrinsics or a non-rigid pose.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    X_WC: np.ndarray = field(default_factory=lambda: np.eye(4))

    def __post_init__(self) -> None:
        if int(self.width) != self.width or int(self.height) != self.height:
            raise ValueError("width and height must be whole numbers of pixels")
        if self.width <= 0 or self.height <= 0:
            raise ValueError("width and height must be positive")
        intrinsics = np.array([self.fx, self.fy, self.cx, self.cy], dtype=float)
        if not np.all(np.isfinite(intrinsics)):
            raise ValueError("intrinsics must be finite")
        if self.fx <= 0.0 or self.fy <= 0.0:
            raise ValueError("focal lengths fx, fy must be positive")
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        for name in ("fx", "fy", "cx", "cy"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "X_WC", _validated_pose(self.X_WC))

    @classmethod
    def from_look_at(
        cls,
        *,
        position,
        look_at,
        roll: float = 0.0,
        width: int,
        height: int,
        fx: float,
        fy: float | None = None,
        cx: float | None = None,
        cy: float | None = None,
    ) -> PinholeCamera:
        """A camera at ``position`` (m) aimed at ``look_at`` (m), see :func:`look_at_rotation`.

        ``fy`` defaults to ``fx``; ``cx``, ``cy`` default to the centred principal point
        ``(width / 2 - 0.5, height / 2 - 0.5)`` of Drake's ``CameraInfo``.
        """
        R_WC = look_at_rotation(position, look_at, roll)
        return cls(
            width=width,
            height=height,
            fx=fx,
            fy=fx if fy is None else fy,
            cx=width / 2.0 - 0.5 if cx is None else cx,
            cy=height / 2.0 - 0.5 if cy is None else cy,
            X_WC=(R_WC, np.asarray(position, dtype=float)),
        )

    @property
    def R_WC(self) -> np.ndarray:
        """Orientation of the camera frame C in the world W (columns: x_C, y_C, z_C)."""
        return self.X_WC[:3, :3]

    @property
    def p_WC(self) -> np.ndarray:
        """Position of the optical centre in the world (m)."""
        return self.X_WC[:3, 3]

    @property
    def K(self) -> np.ndarray:
        """The 3 x 3 intrinsic matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def points_in_camera(self, points_W) -> np.ndarray:
        """p_CP: (3,) or (N, 3) world points expressed in the camera frame C (m)."""
        P = np.asarray(points_W, dtype=float)
        flat = np.atleast_2d(P)
        p_C = (flat - self.p_WC) @ self.R_WC  # rows: R_CW (p_W - p_WC)
        return p_C[0] if P.ndim == 1 else p_C

    def project(self, points_W) -> np.ndarray:
        """Pixels (u, v) of (3,) or (N, 3) world points; NaN for points not in front (Z <= 0)."""
        P = np.asarray(points_W, dtype=float)
        p_C = np.atleast_2d(self.points_in_camera(P))
        Z = p_C[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = self.fx * p_C[:, 0] / Z + self.cx
            v = self.fy * p_C[:, 1] / Z + self.cy
        uv = np.column_stack([u, v])
        uv[Z <= 0.0] = np.nan
        return uv[0] if P.ndim == 1 else uv

    def in_view(self, points_W) -> np.ndarray | bool:
        """Whether each world point is in front of the camera and inside the image rectangle."""
        P = np.asarray(points_W, dtype=float)
        inside = self.pixels_in_view(np.atleast_2d(self.project(P)))
        return bool(inside[0]) if P.ndim == 1 else inside

    def pixels_in_view(self, uv: np.ndarray) -> np.ndarray:
        """Whether each of the (N, 2) projected pixels (from :meth:`project`; NaN: behind the
        camera) lies inside the image rectangle."""
        with np.errstate(invalid="ignore"):
            inside = (
                np.isfinite(uv).all(axis=1)
                & (uv[:, 0] >= -0.5)
                & (uv[:, 0] <= self.width - 0.5)
                & (uv[:, 1] >= -0.5)
                & (uv[:, 1] <= self.height - 0.5)
            )
        return inside


def plane_to_image_homography(camera: PinholeCamera, plane_z: float = 0.0) -> np.ndarray:
    """H mapping plane points (x, y, plane_z) (m) to image-frame points (u, -v) (px).

    ``H @ [x, y, 1] = w [u, -v, 1]`` where ``w`` is the point's depth Z along the optical axis
    (m): ``H = F K R_CW [e_x, e_y, plane_z e_z - p_WC]`` with ``F = diag(1, -1, 1)`` (v negated,
    so the image frame is right-handed with y up). ``det H = fx fy (p_WC,z - plane_z) > 0`` for
    a camera above the plane, hence the map preserves orientation wherever w > 0 (its Jacobian
    determinant is det H / w^3): counter-clockwise world polygons in front of the camera stay
    counter-clockwise in the image frame.

    Raises ValueError when the camera centre is at or below the plane, or when H is numerically
    singular (reciprocal condition number below ``HOMOGRAPHY_RCOND_MIN``).
    """
    plane_z = float(plane_z)
    height = camera.p_WC[2] - plane_z
    if not height > 0.0:
        raise ValueError(
            f"the camera must be above the plane z = {plane_z:g} m "
            f"(camera z = {camera.p_WC[2]:g} m)"
        )
    basis = np.column_stack(
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], np.array([0.0, 0.0, plane_z]) - camera.p_WC]
    )
    H = np.diag([1.0, -1.0, 1.0]) @ camera.K @ camera.R_WC.T @ basis
    if not np.all(np.isfinite(H)) or 1.0 / np.linalg.cond(H) < HOMOGRAPHY_RCOND_MIN:
        raise ValueError("the plane-to-image homography is singular")
    return H


def depth_on_plane(H: np.ndarray, points_xy) -> np.ndarray:
    """Third homogeneous coordinate w of H @ [x, y, 1] for (2,) or (N, 2) plane points.

    For H from :func:`plane_to_image_homography` this is the depth along the optical axis (m);
    a point is in front of the camera iff w > 0.
    """
    P = np.asarray(points_xy, dtype=float)
    flat = np.atleast_2d(P)
    H = np.asarray(H, dtype=float)
    w = flat @ H[2, :2] + H[2, 2]
    return w[0] if P.ndim == 1 else w
