"""Tests of the pure-NumPy pinhole camera and its plane-to-image homography."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pushviz_drake.core.camera_model import (
    PinholeCamera,
    depth_on_plane,
    look_at_rotation,
    plane_to_image_homography,
)

PIXEL_TOL = 1e-8  # px: exact arithmetic up to rounding
ROTATION_TOL = 1e-12  # orthonormality of look_at_rotation
RELATIVE_TOL = 1e-9

finite = st.floats(min_value=-5.0, max_value=5.0, allow_nan=False)


@st.composite
def cameras_above_plane(draw):
    """A random camera above z = 0 aimed at a point of the plane, random intrinsics and roll."""
    position = np.array([draw(finite), draw(finite), draw(st.floats(0.2, 8.0))])
    target = np.array([draw(finite), draw(finite), 0.0])
    roll = draw(st.floats(-math.pi, math.pi))
    width = draw(st.integers(64, 2000))
    height = draw(st.integers(64, 2000))
    fx = draw(st.floats(50.0, 5000.0))
    fy = fx * draw(st.floats(0.5, 2.0))
    cx = draw(st.floats(-100.0, width + 100.0))
    cy = draw(st.floats(-100.0, height + 100.0))
    camera = PinholeCamera.from_look_at(
        position=position, look_at=target, roll=roll, width=width, height=height,
        fx=fx, fy=fy, cx=cx, cy=cy,
    )
    return camera, target


def _image_frame(camera: PinholeCamera, points_W: np.ndarray) -> np.ndarray:
    uv = camera.project(points_W)
    return np.column_stack([uv[:, 0], -uv[:, 1]])


def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_look_at_rotation_is_upright_drake_camera_frame():
    position, target = np.array([-2.0, 1.0, 2.0]), np.array([0.0, 0.0, 0.0])
    R = look_at_rotation(position, target)
    assert np.allclose(R.T @ R, np.eye(3), atol=ROTATION_TOL)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=ROTATION_TOL)
    forward = (target - position) / np.linalg.norm(target - position)
    assert np.allclose(R[:, 2], forward, atol=ROTATION_TOL)  # +z_C is the optical axis
    assert abs(R[2, 0]) < ROTATION_TOL  # +x_C (image right) is horizontal at roll 0
    assert R[2, 1] < 0.0  # +y_C (image down) points downwards in the world


def test_look_at_straight_down_uses_world_y_as_image_up():
    R = look_at_rotation([0.0, 0.0, 3.0], [0.0, 0.0, 0.0])
    assert np.allclose(R[:, 2], [0.0, 0.0, -1.0], atol=ROTATION_TOL)
    assert np.allclose(-R[:, 1], [0.0, 1.0, 0.0], atol=ROTATION_TOL)  # image up = world +y
    assert np.allclose(R[:, 0], [1.0, 0.0, 0.0], atol=ROTATION_TOL)  # image right = world +x


def test_positive_roll_rotates_the_image_counter_clockwise():
    kwargs = dict(position=[0.0, 0.0, 3.0], look_at=[0.0, 0.0, 0.0], width=640, height=480,
                  fx=500.0)
    level = PinholeCamera.from_look_at(**kwargs)
    rolled = PinholeCamera.from_look_at(roll=math.pi / 2, **kwargs)
    right_of_centre = np.array([[0.5, 0.0, 0.0]])
    a = _image_frame(level, right_of_centre)[0] - [level.cx, -level.cy]
    b = _image_frame(rolled, right_of_centre)[0] - [rolled.cx, -rolled.cy]
    assert a[0] > 0.0 and abs(a[1]) < PIXEL_TOL  # to the right without roll
    assert math.atan2(b[1], b[0]) == pytest.approx(math.atan2(a[1], a[0]) + math.pi / 2,
                                                   abs=1e-12)  # 90 deg CCW with roll


@settings(max_examples=200, deadline=None)
@given(cameras_above_plane(), st.floats(0.0, 10.0))
def test_point_on_optical_axis_projects_to_principal_point(cam_target, distance):
    camera, _ = cam_target
    point = camera.p_WC + (distance + 0.1) * camera.R_WC[:, 2]
    u, v = camera.project(point)
    assert u == pytest.approx(camera.cx, abs=PIXEL_TOL)
    assert v == pytest.approx(camera.cy, abs=PIXEL_TOL)


def test_project_follows_camera_info_formula_and_drake_default_principal_point():
    from pydrake.systems.sensors import CameraInfo

    info = CameraInfo(width=640, height=480, fov_y=0.8)
    camera = PinholeCamera.from_look_at(
        position=[1.0, 2.0, 3.0], look_at=[0.0, 0.0, 0.0], width=640, height=480,
        fx=info.focal_x(),
    )
    assert camera.cx == info.center_x() and camera.cy == info.center_y()
    p_W = np.array([[0.3, -0.2, 0.1], [-1.0, 0.5, 0.0]])
    p_C = camera.points_in_camera(p_W)
    expected = np.column_stack([
        camera.fx * p_C[:, 0] / p_C[:, 2] + camera.cx,
        camera.fy * p_C[:, 1] / p_C[:, 2] + camera.cy,
    ])
    assert np.allclose(camera.project(p_W), expected, atol=PIXEL_TOL)
    assert np.allclose(camera.R_WC @ p_C.T + camera.p_WC[:, None], p_W.T, atol=1e-12)


def test_in_view_and_points_behind():
    camera = PinholeCamera.from_look_at(position=[0.0, 0.0, 2.0], look_at=[0.0, 0.0, 0.0],
                                        width=100, height=100, fx=100.0)
    pts = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [5.0, 0.0, 0.0]])
    assert camera.in_view(pts).tolist() == [True, False, False]  # centre, behind, outside
    assert np.isnan(camera.project(pts[1])).all()
    assert camera.in_view(pts[0]) is True


@settings(max_examples=200, deadline=None)
@given(cameras_above_plane(), st.lists(st.tuples(finite, finite), min_size=1, max_size=8))
def test_homography_agrees_with_projection_and_depth(cam_target, xy):
    camera, target = cam_target
    xy = np.asarray(xy) * 0.05 + target[:2]  # near the aimed-at point: in front of the camera
    H = plane_to_image_homography(camera)
    w = depth_on_plane(H, xy)
    points_W = np.column_stack([xy, np.zeros(len(xy))])
    depth = camera.points_in_camera(points_W)[:, 2]
    assert np.all(depth > 0.0)
    assert np.allclose(w, depth, rtol=RELATIVE_TOL, atol=1e-12)  # w is the depth (m)
    mapped = (np.column_stack([xy, np.ones(len(xy))]) @ H.T)
    mapped = mapped[:, :2] / mapped[:, 2:]
    expected = _image_frame(camera, points_W)
    scale = max(camera.fx, camera.fy) * (1.0 + np.max(np.abs(xy)))
    assert np.allclose(mapped, expected, atol=RELATIVE_TOL * scale)


@settings(max_examples=300, deadline=None)
@given(
    cameras_above_plane(),
    st.floats(0.01, 0.5),
    st.floats(-math.pi, math.pi),
    st.lists(st.floats(0.05, 1.0), min_size=3, max_size=7),
)
def test_ccw_world_polygons_stay_ccw_in_the_image_frame(cam_target, size, angle0, radii):
    camera, target = cam_target
    H = plane_to_image_homography(camera)
    assert np.linalg.det(H) > 0.0
    # A star-shaped CCW polygon around the aimed-at point, small enough to be in front.
    n = len(radii)
    angles = angle0 + 2.0 * math.pi * np.arange(n) / n
    r = size * np.asarray(radii) * min(1.0, camera.p_WC[2])
    poly = target[:2] + np.column_stack([r * np.cos(angles), r * np.sin(angles)])
    assert _signed_area(poly) > 0.0
    points_W = np.column_stack([poly, np.zeros(n)])
    if not np.all(camera.points_in_camera(points_W)[:, 2] > 0.0):
        return  # a very grazing camera can put part of the polygon behind it
    assert _signed_area(_image_frame(camera, points_W)) > 0.0


@pytest.mark.parametrize("z", [0.0, -1.0])
def test_camera_at_or_below_the_plane_is_rejected(z):
    camera = PinholeCamera.from_look_at(position=[0.0, 0.0, z], look_at=[1.0, 0.0, z - 1.0],
                                        width=100, height=100, fx=100.0)
    with pytest.raises(ValueError, match="above the plane"):
        plane_to_image_homography(camera)


def test_plane_above_the_camera_is_rejected():
    camera = PinholeCamera.from_look_at(position=[0.0, 0.0, 1.0], look_at=[0.0, 0.0, 0.0],
                                        width=100, height=100, fx=100.0)
    with pytest.raises(ValueError, match="above the plane"):
        plane_to_image_homography(camera, plane_z=2.0)
    H = plane_to_image_homography(camera, plane_z=0.5)  # a raised plane below the camera
    assert np.linalg.det(H) == pytest.approx(100.0 * 100.0 * 0.5, rel=RELATIVE_TOL)


def test_numerically_singular_homography_is_rejected():
    camera = PinholeCamera.from_look_at(position=[0.0, 0.0, 1e-13], look_at=[1.0, 0.0, 0.0],
                                        width=100, height=100, fx=100.0)
    with pytest.raises(ValueError, match="singular"):
        plane_to_image_homography(camera)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(fx=0.0), "focal"),
        (dict(fy=-1.0), "focal"),
        (dict(width=0), "positive"),
        (dict(cx=math.nan), "finite"),
        (dict(X_WC=np.diag([1.0, 1.0, -1.0, 1.0])), "rigid"),
        (dict(X_WC=np.eye(3)), "4 x 4"),
    ],
)
def test_invalid_cameras_are_rejected(kwargs, message):
    base = dict(width=100, height=100, fx=100.0, fy=100.0, cx=49.5, cy=49.5, X_WC=np.eye(4))
    base.update(kwargs)
    with pytest.raises(ValueError, match=message):
        PinholeCamera(**base)


def test_pose_as_rotation_and_translation_pair():
    R = look_at_rotation([1.0, 2.0, 3.0], [0.0, 0.0, 0.0])
    camera = PinholeCamera(width=10, height=10, fx=1.0, fy=1.0, cx=4.5, cy=4.5,
                           X_WC=(R, [1.0, 2.0, 3.0]))
    assert np.array_equal(camera.R_WC, R)
    assert np.array_equal(camera.p_WC, [1.0, 2.0, 3.0])
    assert not camera.X_WC.flags.writeable
    with pytest.raises(ValueError, match="differ"):
        look_at_rotation([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])
