"""Rendered frames show every marker where the pinhole model says it is."""

import math

import cv2
import numpy as np
from pydrake.systems.framework import DiagramBuilder

from pushviz_drake.core.camera_model import PinholeCamera, look_at_rotation
from pushviz_drake.perception.markers import (
    OBJECT_MARKER_IDS,
    PUSHER_MARKER_IDS,
    pusher_marker_layout,
)
from pushviz_drake.scenario import Pose2d, Scenario
from pushviz_drake.scene.builder import (
    add_push_scene,
    render_image,
    set_initial_state,
    set_object_pose,
)
from pushviz_drake.scene.camera import intrinsics
from pushviz_drake.scene.object_model import object_layout

#: Largest accepted distance (px) between a detected marker corner and its pinhole projection.
CORNER_TOLERANCE_PX = 2.0


def _scenario():
    s = Scenario()  # camera: CameraConfig defaults, 1280 x 960, 1.56 m from the table centre
    s.object.initial_pose = Pose2d(0.05, 0.1, 25.0)
    s.pushers.left_start = Pose2d(-0.35, -0.45, 60.0)
    s.pushers.right_start = Pose2d(0.3, -0.6, 90.0)
    return s


def _detect(image):
    detector = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), cv2.aruco.DetectorParameters()
    )
    corners, ids, _ = detector.detectMarkers(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY))
    if ids is None:
        return {}
    return {int(i): c.reshape(4, 2) for i, c in zip(ids.ravel(), corners, strict=True)}


def _to_world(pose, points, z):
    c, s = math.cos(math.radians(pose.yaw_deg)), math.sin(math.radians(pose.yaw_deg))
    xy = points @ np.array([[c, s], [-s, c]]) + [pose.x, pose.y]
    return np.c_[xy, np.full(len(xy), z)]


def test_all_markers_detected_at_their_projections():
    s = _scenario()
    image = render_image(s, object_pose=s.object.initial_pose, pushers=True)
    assert image.shape == (960, 1280, 3) and image.dtype == np.uint8
    found = _detect(image)
    assert set(found) == set(OBJECT_MARKER_IDS[:4]) | set(PUSHER_MARKER_IDS)

    fx, fy, cx, cy = intrinsics(s.camera)
    camera = PinholeCamera(
        width=s.camera.width, height=s.camera.height, fx=fx, fy=fy, cx=cx, cy=cy,
        X_WC=(look_at_rotation(s.camera.position, s.camera.look_at, 0.0),
              np.asarray(s.camera.position)),
    )
    expected = {
        marker_id: camera.project(_to_world(s.object.initial_pose, c, s.object.height))
        for marker_id, c in object_layout(s.object).corners_by_id().items()
    }
    for index, pose in enumerate((s.pushers.left_start, s.pushers.right_start)):
        layout = pusher_marker_layout(index, s.pushers.radius)
        for marker_id, c in layout.corners_by_id().items():
            expected[marker_id] = camera.project(_to_world(pose, c, s.pushers.height))
    for marker_id, corners in expected.items():
        error = np.abs(found[marker_id] - corners).max()
        assert error < CORNER_TOLERANCE_PX, (marker_id, error)


def test_target_image_has_no_pushers():
    s = _scenario()
    found = _detect(render_image(s, object_pose=Pose2d(-0.2, 0.15, -40.0), pushers=False))
    assert set(found) == set(OBJECT_MARKER_IDS[:4])


def test_every_frame_is_rendered_again_after_the_object_moves():
    """Moving the object changes the next image (no stale frame). Render time per frame is
    measured by ``tools/benchmark.py``."""
    s = _scenario()
    builder = DiagramBuilder()
    scene = add_push_scene(builder, s, camera=True)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = scene.plant.GetMyMutableContextFromRoot(context)
    set_initial_state(scene.plant, plant_context, s)
    sensor_context = scene.camera.GetMyContextFromRoot(context)
    port = scene.camera.color_image_output_port()
    frames = 4
    checksums = []
    for k in range(frames):
        set_object_pose(scene.plant, plant_context, x=0.01 * (k + 1), y=0.0, yaw=0.02 * k)
        checksums.append(int(port.Eval(sensor_context).data.sum()))
    assert len(set(checksums)) == frames  # every frame was really re-rendered
