"""Projected mode: exact marker corners through features_from_corners give exact features."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pushviz_drake.core.angles import pixel_to_image
from pushviz_drake.core.camera_model import PinholeCamera, plane_to_image_homography
from pushviz_drake.core.homography import apply_homography, map_direction
from pushviz_drake.perception.extract import features_from_corners
from pushviz_drake.perception.markers import (
    OBJECT_MARKER_IDS,
    PUSHER_MARKER_IDS,
    object_marker_layout,
    pusher_marker_layout,
)
from pushviz_drake.perception.projected import body_pose_matrix, project_corners, projected_features

#: Exact corners must reproduce the exact projection up to floating-point error.
EXACT_TOLERANCE_PX = 1e-6
EXACT_HEADING_TOLERANCE_RAD = 1e-9

BOX = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
HEXAGON = np.array(
    [[0.3, 0.0], [0.15, 0.26], [-0.15, 0.26], [-0.3, 0.0], [-0.15, -0.26], [0.15, -0.26]]
)
OBJECT_HEIGHT = 0.07
PUSHER_HEIGHT = 0.07
PUSHER_LAYOUTS = (pusher_marker_layout(0, 0.065), pusher_marker_layout(1, 0.065))

CAMERAS = {
    "centred": PinholeCamera.from_look_at(
        position=[0.0, -1.0, 1.2], look_at=[0.0, 0.0, 0.0], width=1280, height=960, fx=831.4
    ),
    "anisotropic_off_centre": PinholeCamera.from_look_at(
        position=[0.4, -0.9, 1.5],
        look_at=[0.1, 0.1, 0.0],
        width=1280,
        height=960,
        fx=1050.0,
        fy=870.0,
        cx=580.0,
        cy=530.0,
    ),
    "oblique_rolled": PinholeCamera.from_look_at(
        position=[-1.3, -1.2, 0.55],
        look_at=[0.0, 0.0, 0.0],
        roll=np.radians(20.0),
        width=1280,
        height=960,
        fx=1200.0,
    ),
    "nadir": PinholeCamera.from_look_at(
        position=[0.0, 0.0, 2.2], look_at=[0.0, 0.0, 0.0], width=640, height=480, fx=500.0
    ),
}
POSES = [(0.0, 0.0, 0.0), (0.1, -0.05, 0.7), (-0.2, 0.15, np.pi / 2), (0.05, 0.1, np.pi)]
PUSHER_POSES = ((-0.35, -0.45, 1.2), (0.3, -0.5, 2.0))


def planar_homography(camera, pose, height):
    """Exact body (x, y) at ``height`` -> image-frame (x right, y up) map of a planar pose."""
    return (
        plane_to_image_homography(camera, height) @ body_pose_matrix(pose)[[0, 1, 3]][:, [0, 1, 3]]
    )


def signed_area(polygon):
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _features(camera, pose, footprint, pusher_poses=PUSHER_POSES):
    return projected_features(
        camera,
        object_pose_W=pose,
        object_height=OBJECT_HEIGHT,
        object_layout=object_marker_layout(footprint),
        footprint=footprint,
        pusher_poses=pusher_poses,
        pusher_height=PUSHER_HEIGHT,
        pusher_layouts=PUSHER_LAYOUTS,
    )


@pytest.mark.parametrize("camera_name", sorted(CAMERAS))
@pytest.mark.parametrize("pose", POSES)
def test_exact_centre_contour_and_pushers(camera_name, pose):
    camera = CAMERAS[camera_name]
    features = _features(camera, pose, BOX)
    assert features.valid
    assert features.reprojection_error < EXACT_TOLERANCE_PX

    x, y, _ = pose
    centre = pixel_to_image(camera.project([x, y, OBJECT_HEIGHT]))
    assert np.linalg.norm(features.centre - centre) < EXACT_TOLERANCE_PX
    X_WO = body_pose_matrix(pose)
    top = np.column_stack([BOX, np.full(len(BOX), OBJECT_HEIGHT), np.ones(len(BOX))]) @ X_WO.T
    contour = pixel_to_image(camera.project(top[:, :3]))
    assert np.max(np.linalg.norm(features.contour - contour, axis=1)) < EXACT_TOLERANCE_PX

    for pusher, pusher_pose in zip(features.pushers, PUSHER_POSES, strict=True):
        assert pusher.valid
        position = pixel_to_image(camera.project([*pusher_pose[:2], PUSHER_HEIGHT]))
        assert np.linalg.norm(pusher.position - position) < EXACT_TOLERANCE_PX
        H = planar_homography(camera, pusher_pose, PUSHER_HEIGHT)
        heading = map_direction(H, np.zeros(2), np.array([1.0, 0.0]))
        assert np.linalg.norm(pusher.heading - heading) < EXACT_HEADING_TOLERANCE_RAD


@pytest.mark.parametrize("camera_name", sorted(CAMERAS))
def test_homography_matches_plane_to_image(camera_name):
    """The fitted object homography equals the exact top-plane map (up to scale)."""
    camera = CAMERAS[camera_name]
    pose = POSES[1]
    features = _features(camera, pose, BOX)
    H_true = planar_homography(camera, pose, OBJECT_HEIGHT)
    probe = np.array([[0.0, 0.0], [0.5, 0.3], [-0.6, 0.2], [0.1, -0.4]])
    mapped = apply_homography(features.object_homography, probe)
    assert np.max(np.abs(mapped - apply_homography(H_true, probe))) < 10 * EXACT_TOLERANCE_PX


@pytest.mark.parametrize("camera_name", sorted(CAMERAS))
@pytest.mark.parametrize("footprint", [BOX, HEXAGON], ids=["box", "hexagon"])
def test_ccw_footprint_stays_ccw(camera_name, footprint):
    assert signed_area(footprint) > 0
    for pose in POSES:
        features = _features(CAMERAS[camera_name], pose, footprint)
        assert features.valid
        assert signed_area(features.contour) > 0
        # Orientation is kept everywhere on the object: positive Jacobian determinant.
        assert np.linalg.det(features.object_homography) > 0  # H[2, 2] = 1 > 0


def test_pose_forms_agree():
    camera = CAMERAS["anisotropic_off_centre"]
    pose = (0.12, -0.07, 0.9)
    layout = object_marker_layout(BOX)
    from pydrake.math import RigidTransform, RollPitchYaw  # noqa: PLC0415

    forms = [
        pose,
        body_pose_matrix(pose),
        RigidTransform(RollPitchYaw(0, 0, pose[2]), [*pose[:2], 0]),
    ]
    results = [
        project_corners(
            camera, object_pose_W=form, object_height=OBJECT_HEIGHT, object_layout=layout
        )
        for form in forms
    ]
    for other in results[1:]:
        assert set(other) == set(results[0])
        for marker_id, quad in results[0].items():
            np.testing.assert_allclose(other[marker_id], quad, atol=1e-9)


def test_markers_outside_the_image_are_dropped():
    camera = CAMERAS["nadir"]
    # The nadir camera sees about +-1.36 m x +-1.0 m of the top-face plane: put the object's
    # left-hand markers and the left pusher out of view.
    features_corners = project_corners(
        camera,
        object_pose_W=(-1.15, 0.0, 0.0),
        object_height=OBJECT_HEIGHT,
        object_layout=object_marker_layout(BOX),
        pusher_poses=((-2.0, 0.0, 0.0), (0.3, 0.0, 0.0)),
        pusher_height=PUSHER_HEIGHT,
        pusher_layouts=PUSHER_LAYOUTS,
    )
    object_ids = set(features_corners) & set(OBJECT_MARKER_IDS)
    assert object_ids == {1, 2}  # the right-hand markers (+x side of the box)
    assert PUSHER_MARKER_IDS[0] not in features_corners
    assert PUSHER_MARKER_IDS[1] in features_corners
    for quad in features_corners.values():
        assert np.all((quad >= -0.5) & (quad <= np.array([camera.width, camera.height]) - 0.5))
    features = features_from_corners(
        features_corners,
        object_layout=object_marker_layout(BOX),
        footprint=BOX,
        pusher_layouts=PUSHER_LAYOUTS,
    )
    assert features.valid  # two markers are enough
    assert features.num_object_markers == 2
    centre = pixel_to_image(camera.project([-1.15, 0.0, OBJECT_HEIGHT]))
    assert np.linalg.norm(features.centre - centre) < EXACT_TOLERANCE_PX
    assert not features.pushers[0].valid and features.pushers[1].valid


def test_object_out_of_view_is_invalid():
    features = _features(CAMERAS["nadir"], (5.0, 0.0, 0.0), BOX, pusher_poses=((9.0, 0, 0),) * 2)
    assert not features.valid
    assert features.num_object_markers == 0
    assert not any(p.valid for p in features.pushers)


def test_points_behind_the_camera_are_dropped():
    camera = PinholeCamera.from_look_at(
        position=[0.0, -1.0, 1.0], look_at=[0.0, 1.0, 1.0], width=640, height=480, fx=500.0
    )  # looking horizontally along +y: the table behind (y < -1) is not seen
    corners = project_corners(
        camera,
        object_pose_W=(0.0, -3.0, 0.0),
        object_height=OBJECT_HEIGHT,
        object_layout=object_marker_layout(BOX),
    )
    assert corners == {}


def test_mismatched_pushers_raise():
    with pytest.raises(ValueError):
        project_corners(
            CAMERAS["nadir"],
            object_pose_W=(0.0, 0.0, 0.0),
            object_height=OBJECT_HEIGHT,
            object_layout=object_marker_layout(BOX),
            pusher_poses=((0.0, 0.0, 0.0),),
            pusher_layouts=PUSHER_LAYOUTS,
        )


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(-0.3, 0.3),
    y=st.floats(-0.3, 0.3),
    yaw=st.floats(-np.pi, np.pi),
    cam_x=st.floats(-1.5, 1.5),
    cam_y=st.floats(-1.5, -0.5),
    cam_z=st.floats(0.6, 2.5),
    fx=st.floats(600.0, 1400.0),
    aspect=st.floats(0.75, 1.3),
    cx=st.floats(500.0, 780.0),
    cy=st.floats(380.0, 580.0),
)
def test_exact_centre_property(x, y, yaw, cam_x, cam_y, cam_z, fx, aspect, cx, cy):
    camera = PinholeCamera.from_look_at(
        position=[cam_x, cam_y, cam_z],
        look_at=[0.0, 0.0, 0.0],
        width=1280,
        height=960,
        fx=fx,
        fy=fx * aspect,
        cx=cx,
        cy=cy,
    )
    features = _features(camera, (x, y, yaw), BOX, pusher_poses=((x, y, yaw),) * 2)
    if features.num_object_markers < 2:
        assert not features.valid
        return
    assert features.valid
    centre = pixel_to_image(camera.project([x, y, OBJECT_HEIGHT]))
    assert np.linalg.norm(features.centre - centre) < EXACT_TOLERANCE_PX
    assert signed_area(features.contour) > 0


def _corners_marker_by_marker(camera, X_WB, height, layout):
    """The projection one marker at a time (the reference the batched one must equal)."""
    found = {}
    for marker_id, corners_B in layout.corners_by_id().items():
        p_B = np.column_stack([corners_B, np.full(4, float(height)), np.ones(4)])
        uv = camera.project((p_B @ X_WB.T)[:, :3])
        if np.all(camera.pixels_in_view(uv)):
            found[marker_id] = uv
    return found


@pytest.mark.parametrize("camera_name", sorted(CAMERAS))
@pytest.mark.parametrize("pose", [*POSES, (0.9, 0.0, 0.3), (0.0, -0.8, -1.0)])
def test_batched_projection_equals_marker_by_marker_bit_for_bit(camera_name, pose):
    camera = CAMERAS[camera_name]
    layout = object_marker_layout(BOX)
    X_WB = body_pose_matrix(pose)
    expected = _corners_marker_by_marker(camera, X_WB, OBJECT_HEIGHT, layout)
    got = project_corners(
        camera, object_pose_W=pose, object_height=OBJECT_HEIGHT, object_layout=layout
    )
    assert got.keys() == expected.keys()
    for marker_id, uv in expected.items():
        assert np.array_equal(got[marker_id], uv)
