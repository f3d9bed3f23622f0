"""Meshcat additions: the target pose as a translucent ghost, traces, a camera that frames the
table, and replay export."""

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
#: Vertical field of view (degrees) of Meshcat's default camera (a three.js PerspectiveCamera).
MESHCAT_FOV_Y_DEG = 75.0
#: The table view is fitted to a window of this shape (width / height: 1280 x 800, a laptop
#: screen); in a narrower window the same vertical extent shows less of the sides.
VIEW_ASPECT = 1280 / 800
#: Share of the view's half-height and half-width that the table's corners may reach.
VIEW_FILL = 0.92
#: Elevation range (degrees above the table) of the table view: the scenario camera's elevation
#: is kept inside it, so a camera straight overhead or grazing the table still gives a
#: three-quarter view.
VIEW_ELEVATION_DEG = (30.0, 65.0)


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


def table_view(scenario) -> tuple[np.ndarray, np.ndarray]:
    """Camera and target points ``(p_WC, p_WT)`` of a Meshcat view that frames the table.

    The target is the table's centre (W's origin); the camera looks at it from the scenario
    camera's side (the azimuth of ``camera.position`` about ``camera.look_at``, turned by the
    robot kind's ``view_azimuth_offset_deg``: the dual arm is seen from the front, so that its
    arms do not hide the table) at the scenario
    camera's elevation clamped to :data:`VIEW_ELEVATION_DEG`, from the distance at which the
    table's corners just fit in :data:`VIEW_FILL` of a :data:`VIEW_ASPECT` view with Meshcat's
    field of view. (The scenario camera's own pose frames the object's workspace for a 4:3
    image, not the whole table; this view shows the whole table, the target ghost and the traces
    on it.) Presentation only: nothing of the run depends on it.
    """
    from pushviz_drake.robots import robot_kind  # noqa: PLC0415

    kind = robot_kind(scenario)
    lx, ly, lz = kind.table_size
    corners = np.array(
        [[sx * lx / 2, sy * ly / 2, z] for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, -lz)]
    )
    view = np.asarray(scenario.camera.position, float) - np.asarray(scenario.camera.look_at, float)
    horizontal = math.hypot(view[0], view[1])
    azimuth = math.atan2(view[1], view[0]) if horizontal > 1e-9 else -math.pi / 2
    azimuth += math.radians(kind.view_azimuth_offset_deg)
    low, high = (math.radians(a) for a in VIEW_ELEVATION_DEG)
    elevation = min(max(math.atan2(view[2], horizontal), low), high)
    u = np.array([math.cos(elevation) * math.cos(azimuth),
                  math.cos(elevation) * math.sin(azimuth), math.sin(elevation)])
    forward = -u
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    tan_y = VIEW_FILL * math.tan(math.radians(MESHCAT_FOV_Y_DEG) / 2)

    def fits(distance: float) -> bool:
        q = corners - distance * u
        depth = q @ forward
        if np.any(depth <= 0.0):
            return False
        return bool(np.all(np.abs(q @ up) <= tan_y * depth)
                    and np.all(np.abs(q @ right) <= VIEW_ASPECT * tan_y * depth))

    near, far = 0.0, 1.0
    while not fits(far):
        near, far = far, 2.0 * far
    for _ in range(50):  # bisection to well under a millimetre
        middle = 0.5 * (near + far)
        near, far = (near, middle) if fits(middle) else (middle, far)
    return far * u, np.zeros(3)


def frame_table(meshcat, scenario) -> None:
    """Point Meshcat's camera along :func:`table_view`; ``StaticHtml`` keeps the pose, so a
    replay page opens on it."""
    camera_in_world, target_in_world = table_view(scenario)
    meshcat.SetCameraPose(camera_in_world=camera_in_world, target_in_world=target_in_world)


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
