"""The *projected* feature source: exact pinhole projection of the markers, no rendering.

Plant side (it reads ground truth: the bodies' poses and the camera). It produces the same
marker-corner dictionary as :func:`pushviz_drake.perception.extract.detect_markers` does from
a rendered image (id -> (4, 2) pixel corners (u, v), OpenCV order, pixel centres at integer
coordinates as in Drake's ``CameraInfo``), so that
:func:`pushviz_drake.perception.extract.features_from_corners` turns both into
:class:`~pushviz_drake.perception.features.ImageFeatures` with identical downstream code.

Each marker lies in its body's top face: body-frame corners (x, y) (metres, from the layout)
at height z = the body's height above its frame origin, which sits at table level. The
projection models neither occlusion nor image noise; a marker with any corner behind the
camera or outside the image rectangle is dropped, as the detector would miss it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from functools import lru_cache

import numpy as np

from pushviz_drake.core.camera_model import PinholeCamera
from pushviz_drake.perception.extract import DEFAULT_CONFIG, ExtractionConfig, features_from_corners
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.perception.markers import MarkerLayout


class SharedCorners(Mapping):
    """A read-only marker id -> (4, 2) pixel corners mapping that Drake's copies share.

    Drake copies a Python abstract value (``copy.deepcopy``) whenever it stores or hands one
    on; the projected camera's corners are made once per frame and never modified (the
    arrays are read-only), so a copy can be the mapping itself, as for
    :class:`~pushviz_drake.core.values.SharedValue`.
    """

    __slots__ = ("_corners", "capture_time")

    def __init__(self, corners: Mapping[int, np.ndarray], *, capture_time: float = math.nan):
        self._corners = dict(corners)
        #: When the frame was taken (s; NaN: not known).
        self.capture_time = float(capture_time)
        for quad in self._corners.values():
            quad.setflags(write=False)

    def __getitem__(self, marker_id: int) -> np.ndarray:
        return self._corners[marker_id]

    def __iter__(self) -> Iterator[int]:
        return iter(self._corners)

    def __len__(self) -> int:
        return len(self._corners)

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self


def body_pose_matrix(pose) -> np.ndarray:
    """X_WB as a 4 x 4 array from a 4 x 4 array, a pydrake ``RigidTransform`` or (x, y, yaw).

    ``(x, y, yaw)``: planar pose (m, m, rad) of a body frame whose origin is on the table
    (z = 0) and whose z axis is the world's.
    """
    if hasattr(pose, "GetAsMatrix4"):
        return np.asarray(pose.GetAsMatrix4(), dtype=float)
    array = np.asarray(pose, dtype=float)
    if array.shape == (4, 4):
        return array
    if array.shape == (3,):
        x, y, yaw = array
        c, s = np.cos(yaw), np.sin(yaw)
        X = np.eye(4)
        X[:2, :2] = [[c, -s], [s, c]]
        X[:2, 3] = [x, y]
        return X
    raise ValueError(f"a pose is a 4 x 4 transform or (x, y, yaw), got shape {array.shape}")


@lru_cache(maxsize=64)
def _layout_points(layout: MarkerLayout, height: float) -> tuple[tuple[int, ...], np.ndarray]:
    """The layout's marker ids and all their corners stacked, homogeneous in B: (4 m, 4)
    rows (x, y, height, 1), four per marker in the ids' order (read-only, cached)."""
    by_id = layout.corners_by_id()
    corners_B = np.vstack(list(by_id.values()))
    p_B = np.column_stack([corners_B, np.full(len(corners_B), height), np.ones(len(corners_B))])
    p_B.setflags(write=False)
    return tuple(by_id), p_B


def _project_bodies(
    camera: PinholeCamera, bodies: Sequence[tuple[np.ndarray, float, MarkerLayout]]
) -> dict[int, np.ndarray]:
    """Visible markers of the ``(X_WB, height, layout)`` bodies: id -> (4, 2) pixel corners.

    Each body's corners go through one transform, then all bodies' corners through one
    projection: each row of a matrix product and each element of the projection is computed
    on its own, so the pixels equal marker-by-marker projection.
    """
    ids, points_W = [], []
    for X_WB, height, layout in bodies:
        body_ids, p_B = _layout_points(layout, float(height))
        ids += body_ids
        points_W.append((p_B @ X_WB.T)[:, :3])
    uv = camera.project(np.vstack(points_W))
    visible = camera.pixels_in_view(uv).reshape(-1, 4).all(axis=1)
    return {i: uv[4 * k : 4 * k + 4].copy() for k, i in enumerate(ids) if visible[k]}


def project_corners(
    camera: PinholeCamera,
    *,
    object_pose_W,
    object_height: float,
    object_layout: MarkerLayout,
    pusher_poses: Sequence = (),
    pusher_height: float = 0.0,
    pusher_layouts: Sequence[MarkerLayout] = (),
) -> dict[int, np.ndarray]:
    """Marker id -> (4, 2) exact pixel corners (u, v), OpenCV order, of the visible markers.

    Args:
        camera: the (ground-truth) pinhole camera.
        object_pose_W: X_WO of the object (4 x 4, ``RigidTransform`` or (x, y, yaw) in m, rad).
        object_height: height of the object's top face above O (m).
        object_layout: the object's markers in O.
        pusher_poses: X_WP of each pusher, same forms, in the order of ``pusher_layouts``.
        pusher_height: height of the pushers' top faces above their frames (m).
        pusher_layouts: the pushers' layouts (left, right).

    A marker with any corner behind the camera or outside the image
    (``PinholeCamera.in_view``) is left out.
    """
    if len(pusher_poses) != len(pusher_layouts):
        raise ValueError("give one pusher pose per pusher layout")
    bodies = [(body_pose_matrix(object_pose_W), object_height, object_layout)]
    bodies += [
        (body_pose_matrix(pose), pusher_height, layout)
        for pose, layout in zip(pusher_poses, pusher_layouts, strict=True)
    ]
    return _project_bodies(camera, bodies)


def projected_features(
    camera: PinholeCamera,
    *,
    object_pose_W,
    object_height: float,
    object_layout: MarkerLayout,
    footprint: np.ndarray,
    pusher_poses: Sequence = (),
    pusher_height: float = 0.0,
    pusher_layouts: Sequence[MarkerLayout] = (),
    config: ExtractionConfig = DEFAULT_CONFIG,
) -> ImageFeatures:
    """:func:`project_corners` then ``features_from_corners``: the projected-mode features.

    ``footprint`` is the (N, 2) object footprint in O (m); other arguments as in
    :func:`project_corners`.
    """
    corners = project_corners(
        camera,
        object_pose_W=object_pose_W,
        object_height=object_height,
        object_layout=object_layout,
        pusher_poses=pusher_poses,
        pusher_height=pusher_height,
        pusher_layouts=pusher_layouts,
    )
    return features_from_corners(
        corners,
        object_layout=object_layout,
        footprint=footprint,
        pusher_layouts=pusher_layouts,
        config=config,
    )
