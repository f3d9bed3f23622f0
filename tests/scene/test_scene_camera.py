"""Camera intrinsics and pose."""

import math

import numpy as np
import pytest

from pushviz_drake.scenario import CameraConfig
from pushviz_drake.scene.camera import (
    RENDER_PIXEL_OFFSET,
    camera_pose,
    color_camera,
    intrinsics,
)


def test_defaults_match_drake_camera_info_from_fov():
    from pydrake.systems.sensors import CameraInfo

    config = CameraConfig()
    fx, fy, cx, cy = intrinsics(config)
    info = CameraInfo(width=1280, height=960, fov_y=math.radians(60.0))
    assert (fx, fy, cx, cy) == pytest.approx(
        (info.focal_x(), info.focal_y(), info.center_x(), info.center_y())
    )


def test_explicit_values_are_kept():
    config = CameraConfig(fx=900.0, fy=1100.0, cx=600.0, cy=500.0)
    assert intrinsics(config) == (900.0, 1100.0, 600.0, 500.0)
    fx, fy, cx, cy = intrinsics(CameraConfig(fx=900.0, fov_y_deg=90.0, width=640, height=480))
    assert (fx, fy, cx, cy) == pytest.approx((900.0, 240.0, 319.5, 239.5))


def test_render_camera_carries_intrinsics():
    config = CameraConfig(fx=900.0, fy=1100.0, cx=600.0, cy=500.0, width=1024, height=768)
    color, depth = color_camera(config)
    info = color.core().intrinsics()
    assert (info.width(), info.height()) == (1024, 768)
    assert (info.focal_x(), info.focal_y(), info.center_x(), info.center_y()) == (
        900.0, 1100.0, 600.0 + RENDER_PIXEL_OFFSET, 500.0 + RENDER_PIXEL_OFFSET)
    assert color.core().clipping().near() <= 0.1 and color.core().clipping().far() >= 20.0
    assert depth.depth_range().min_depth() >= color.core().clipping().near()


def test_pose_looks_at_target():
    config = CameraConfig(position=[0.3, -1.2, 1.0], look_at=[0.1, 0.2, 0.0], roll_deg=10.0)
    X_WC = camera_pose(config)
    z_C = X_WC.rotation().matrix()[:, 2]
    direction = np.subtract(config.look_at, config.position)
    np.testing.assert_allclose(z_C, direction / np.linalg.norm(direction), atol=1e-12)
    np.testing.assert_allclose(X_WC.translation(), config.position)
