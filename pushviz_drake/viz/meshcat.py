"""Meshcat additions: the target pose as a translucent ghost, traces, and replay export."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from pydrake.geometry import Rgba, SurfaceTriangle, TriangleSurfaceMesh
from pydrake.math import RigidTransform, RollPitchYaw

#: Colours of the target ghost, the object's trace and the pushers' traces.
GHOST_RGBA = Rgba(0.1, 0.8, 0.2, 0.35)
OBJECT_TRACE_RGBA = Rgba(0.1, 0.6, 0.1, 1.0)
PUSHER_TRACE_RGBA = (Rgba(0.8, 0.2, 0.2, 1.0), Rgba(0.2, 0.3, 0.9, 1.0))
#: Height above the table at which traces are drawn (m), so the table does not hide them.
TRACE_HEIGHT = 0.003


def prism_mesh(footprint: np.ndarray, height: float) -> TriangleSurfaceMesh:
    """A closed surface mesh of the prism over a convex CCW ``footprint`` (z in [0, height])."""
    footprint = np.asarray(footprint, dtype=float)
    n = len(footprint)
    vertices = [np.array([x, y, 0.0]) for x, y in footprint]
    vertices += [np.array([x, y, height]) for x, y in footprint]
    triangles = []
    for i in range(1, n - 1):
        triangles.append(SurfaceTriangle(0, i + 1, i))  # bottom, facing -z
        triangles.append(SurfaceTriangle(n, n + i, n + i + 1))  # top, facing +z
    for i in range(n):
        j = (i + 1) % n
        triangles.append(SurfaceTriangle(i, j, n + j))
        triangles.append(SurfaceTriangle(i, n + j, n + i))
    return TriangleSurfaceMesh(triangles=triangles, vertices=vertices)


def add_target_ghost(meshcat, scenario, footprint: np.ndarray, *, path: str = "/target") -> None:
    """Draw the object at its target pose, translucent."""
    meshcat.SetObject(path, prism_mesh(footprint, scenario.object.height), GHOST_RGBA)
    pose = scenario.object.target_pose
    meshcat.SetTransform(
        path,
        RigidTransform(
            rpy=RollPitchYaw(0.0, 0.0, math.radians(pose.yaw_deg)), p=[pose.x, pose.y, 0.001]
        ),
    )


def _line(points_xy: np.ndarray) -> np.ndarray:
    points_xy = np.asarray(points_xy, dtype=float)
    return np.asfortranarray(
        np.vstack([points_xy[:, 0], points_xy[:, 1], np.full(len(points_xy), TRACE_HEIGHT)])
    )


def add_traces(meshcat, result, *, path: str = "/traces") -> None:
    """Lines along the object's and the pushers' ground-truth paths of a finished run."""
    meshcat.SetLine(f"{path}/object", _line(result.object_poses[:, :2]), 3.0, OBJECT_TRACE_RGBA)
    for i in range(result.pusher_poses.shape[1]):
        meshcat.SetLine(
            f"{path}/pusher_{i}", _line(result.pusher_poses[:, i, :2]), 2.0, PUSHER_TRACE_RGBA[i]
        )


def write_replay_html(meshcat, path: str | Path) -> Path:
    """Write Meshcat's self-contained replay page (scene, recording, traces) to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(meshcat.StaticHtml(), encoding="utf-8")
    return path
