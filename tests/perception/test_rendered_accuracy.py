"""Acceptance: features extracted from rendered images match the exact projection.

"Extracted object centre vs. the exact projection of the true centre, < 1 px at 1280 x 960
over a range of poses; headings within 1 deg." Frames are rendered by the scene
(``render_image``: Drake's RenderEngineVtk, the scenario's camera) and run through the
extractor; the truth is ``PinholeCamera`` (``core.camera_model``) applied to the true top-face
points: the object's origin raised to its height, the pushers' top centres, and the image
direction of each pusher's +x axis. Two cameras: one with fx != fy and an off-centre principal
point, one strongly oblique (about 20 deg above the table) and rolled.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushviz_drake.core.angles import pixel_to_image
from pushviz_drake.core.camera_model import PinholeCamera, plane_to_image_homography
from pushviz_drake.core.homography import map_direction
from pushviz_drake.perception.extract import MarkerDetector, extract_features
from pushviz_drake.perception.markers import PUSHER_MARKER_IDS, pusher_marker_layout
from pushviz_drake.scenario import CameraConfig, Pose2d, Scenario

builder = pytest.importorskip("pushviz_drake.scene.builder")
scene_camera = pytest.importorskip("pushviz_drake.scene.camera")
object_model = pytest.importorskip("pushviz_drake.scene.object_model")

#: The issue's acceptance tolerances.
CENTRE_TOLERANCE_PX = 1.0
HEADING_TOLERANCE_DEG = 1.0
#: Pusher top centres: held to the same 1 px.
PUSHER_POSITION_TOLERANCE_PX = 1.0
#: Largest mean (over all frames) offset of the extracted object centre from the projection:
#: a systematic shift means renderer and camera model disagree on the pixel convention.
SYSTEMATIC_OFFSET_TOLERANCE_PX = 0.15

CAMERAS = {
    "anisotropic_off_centre": CameraConfig(
        position=[0.3, -1.1, 1.3],
        look_at=[0.0, 0.0, 0.0],
        fx=1000.0,
        fy=880.0,
        cx=600.0,
        cy=520.0,
    ),
    "oblique_rolled": CameraConfig(
        position=[-0.4, -1.6, 0.6], look_at=[0.0, 0.0, 0.0], roll_deg=10.0, fov_y_deg=45.0
    ),
}
#: (object pose, left pusher pose, right pusher pose): yaws 0..180 deg, pushers in view and
#: clear of the object's top face.
CASES = [
    (Pose2d(0.0, 0.1, 0.0), Pose2d(-0.35, -0.5, 60.0), Pose2d(0.4, -0.45, 120.0)),
    (Pose2d(0.05, 0.12, 45.0), Pose2d(-0.45, -0.4, 0.0), Pose2d(0.35, -0.5, 170.0)),
    (Pose2d(-0.1, 0.15, 90.0), Pose2d(-0.5, -0.35, -45.0), Pose2d(0.3, -0.4, 90.0)),
    (Pose2d(0.1, 0.05, 135.0), Pose2d(-0.3, -0.55, 150.0), Pose2d(0.45, -0.4, -100.0)),
    (Pose2d(0.0, 0.2, 180.0), Pose2d(-0.4, -0.45, 95.0), Pose2d(0.4, -0.5, 30.0)),
]


def pinhole(config: CameraConfig) -> PinholeCamera:
    """Ground truth: the pinhole the scene's renderer is configured with."""
    fx, fy, cx, cy = scene_camera.intrinsics(config)
    return PinholeCamera(
        width=config.width,
        height=config.height,
        fx=fx,
        fy=fy,
        cx=cx,
        cy=cy,
        X_WC=scene_camera.camera_pose(config).GetAsMatrix4(),
    )


def true_heading(camera: PinholeCamera, pose: Pose2d, height: float) -> np.ndarray:
    """Image-frame unit direction of the body's +x axis at its top centre."""
    yaw = math.radians(pose.yaw_deg)
    c, s = math.cos(yaw), math.sin(yaw)
    H = plane_to_image_homography(camera, height) @ np.array(
        [[c, -s, pose.x], [s, c, pose.y], [0.0, 0.0, 1.0]]
    )
    return map_direction(H, np.zeros(2), np.array([1.0, 0.0]))


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return abs(math.degrees(math.atan2(a[0] * b[1] - a[1] * b[0], a @ b)))


@pytest.fixture(scope="module")
def frames():
    """Every (camera, case) rendered once, with its extracted features and its scenario."""
    detector = MarkerDetector()
    out = {}
    for camera_name, camera_config in CAMERAS.items():
        for index, (object_pose, left, right) in enumerate(CASES):
            scenario = Scenario()
            scenario.camera = camera_config
            scenario.pushers.left_start = left
            scenario.pushers.right_start = right
            image = builder.render_image(scenario, object_pose=object_pose, pushers=True)
            radius = scenario.pushers.radius
            features = extract_features(
                image,
                detector=detector,
                object_layout=object_model.object_layout(scenario.object),
                footprint=object_model.footprint_vertices(scenario.object),
                pusher_layouts=(pusher_marker_layout(0, radius), pusher_marker_layout(1, radius)),
            )
            out[camera_name, index] = (scenario, object_pose, features)
    return out


FRAME_IDS = [(camera, index) for camera in CAMERAS for index in range(len(CASES))]


@pytest.mark.parametrize("key", FRAME_IDS, ids=[f"{c}-{i}" for c, i in FRAME_IDS])
def test_object_centre_and_heading(frames, key):
    scenario, object_pose, features = frames[key]
    camera = pinhole(scenario.camera)
    assert features.valid
    assert features.num_object_markers == len(object_model.object_layout(scenario.object).markers)
    height = scenario.object.height
    centre = pixel_to_image(camera.project([object_pose.x, object_pose.y, height]))
    assert np.linalg.norm(features.centre - centre) < CENTRE_TOLERANCE_PX
    heading = map_direction(features.object_homography, np.zeros(2), np.array([1.0, 0.0]))
    assert angle_deg(heading, true_heading(camera, object_pose, height)) < HEADING_TOLERANCE_DEG


@pytest.mark.parametrize("key", FRAME_IDS, ids=[f"{c}-{i}" for c, i in FRAME_IDS])
def test_pusher_positions_and_headings(frames, key):
    scenario, _, features = frames[key]
    camera = pinhole(scenario.camera)
    height = scenario.pushers.height
    poses = (scenario.pushers.left_start, scenario.pushers.right_start)
    assert len(features.pushers) == len(PUSHER_MARKER_IDS)
    for pusher, pose in zip(features.pushers, poses, strict=True):
        assert pusher.valid
        position = pixel_to_image(camera.project([pose.x, pose.y, height]))
        assert np.linalg.norm(pusher.position - position) < PUSHER_POSITION_TOLERANCE_PX
        assert angle_deg(pusher.heading, true_heading(camera, pose, height)) < HEADING_TOLERANCE_DEG


def test_no_systematic_pixel_offset(frames):
    """Renderer and ``PinholeCamera`` agree on where pixel centres are (no half-pixel shift).

    Drake's ``CameraInfo`` (and ``core.camera_model``) put pixel (i, j)'s centre at (u, v) =
    (i, j); if the renderer draws the scene as if pixel *corners* were integers, every feature
    lands (-0.5, -0.5) px off. The fix belongs where the renderer's intrinsics are built.
    """
    offsets = []
    for scenario, object_pose, features in frames.values():
        camera = pinhole(scenario.camera)
        centre = camera.project([object_pose.x, object_pose.y, scenario.object.height])
        offsets.append(features.centre * np.array([1.0, -1.0]) - centre)  # pixels (du, dv)
    mean = np.mean(offsets, axis=0)
    assert np.linalg.norm(mean) < SYSTEMATIC_OFFSET_TOLERANCE_PX, (
        f"rendered features are shifted by (du, dv) = {mean.round(3)} px from the pinhole "
        "model; with RenderEngineVtk this is its half-pixel convention: render with "
        "CameraInfo center (cx + 0.5, cy + 0.5) to match the model's (cx, cy)"
    )
