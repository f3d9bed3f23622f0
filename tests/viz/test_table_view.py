"""The Meshcat table view: the table's corners fit the view, and the replay page keeps the pose.

No browser here (see test_replay_browser.py for the pixels): the view is checked by projecting
the table's corners through Meshcat's camera model, and the static page by decoding the
camera messages it embeds.
"""

from __future__ import annotations

import base64
import math
import re
import struct
from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario_io import load_scenario, load_scenario_text
from pushviz_drake.viz.meshcat import (
    MESHCAT_FOV_Y_DEG,
    VIEW_ASPECT,
    VIEW_ELEVATION_DEG,
    VIEW_FILL,
    frame_table,
    table_view,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: How close (in the view's normalised half-extent) the widest corner comes to VIEW_FILL: the
#: distance is the smallest that fits, so the table fills the view up to this.
FIT_TOLERANCE = 1e-6


def _normalised_extent(scenario) -> float:
    """Largest |corner| in the view, as a share of the half-height / half-width of the view."""
    camera, target = table_view(scenario)
    lx, ly, lz = robot_kind(scenario).table_size
    corners = np.array(
        [[sx * lx / 2, sy * ly / 2, z] for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, -lz)]
    )
    forward = (target - camera) / np.linalg.norm(target - camera)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    q = corners - camera
    depth = q @ forward
    assert np.all(depth > 0.0)
    tan_y = math.tan(math.radians(MESHCAT_FOV_Y_DEG) / 2)
    return float(max(np.max(np.abs(q @ up) / depth) / tan_y,
                     np.max(np.abs(q @ right) / depth) / (VIEW_ASPECT * tan_y)))


@pytest.mark.parametrize("name", ["khepera_fig12.yaml", "dual_arm_fig15.yaml"])
def test_table_view_fits_the_whole_table_tightly(name):
    scenario = load_scenario(EXAMPLES / name)
    assert _normalised_extent(scenario) == pytest.approx(VIEW_FILL, abs=FIT_TOLERANCE)
    camera, target = table_view(scenario)
    np.testing.assert_allclose(target, 0.0)
    elevation = math.degrees(math.asin(camera[2] / np.linalg.norm(camera)))
    assert VIEW_ELEVATION_DEG[0] - 1e-9 <= elevation <= VIEW_ELEVATION_DEG[1] + 1e-9


def test_table_view_follows_the_scenario_camera_side_and_clamps_its_elevation():
    # Khepera, camera on the -y side at 45 degrees: the view is on the -y side, 45 degrees up.
    fig12 = load_scenario(EXAMPLES / "khepera_fig12.yaml")
    camera, _ = table_view(fig12)
    assert camera[0] == pytest.approx(0.0, abs=1e-9) and camera[1] < 0.0
    assert math.degrees(math.atan2(camera[2], -camera[1])) == pytest.approx(45.0)
    # A camera straight overhead still gives a three-quarter view (the highest elevation).
    overhead = load_scenario_text(
        "name: top\nmode: projected\ncamera: {position: [0.0, 0.0, 2.5], look_at: [0, 0, 0]}"
    )
    camera, _ = table_view(overhead)
    horizontal = math.hypot(camera[0], camera[1])
    assert math.degrees(math.atan2(camera[2], horizontal)) == pytest.approx(VIEW_ELEVATION_DEG[1])
    # Dual arm: seen from the front (the side opposite its head camera), arms towards the viewer.
    fig15 = load_scenario(EXAMPLES / "dual_arm_fig15.yaml")
    camera, _ = table_view(fig15)
    assert fig15.camera.position[1] < 0.0 < camera[1]


def _camera_messages(html: str) -> tuple[np.ndarray, np.ndarray]:
    """The default camera's position and orbit target (three.js frame, y up) in the page."""
    position = target = None
    for blob in re.findall(r"base64,([A-Za-z0-9+/=]+)", html):
        data = base64.b64decode(blob)
        # msgpack: "value" (\xa5value), an array of 3 (\x93), three float64s (\xcb + 8 bytes).
        found = re.search(rb"\xa5value\x93\xcb(.{8})\xcb(.{8})\xcb(.{8})", data, flags=re.DOTALL)
        if found is None:
            continue
        value = np.array([struct.unpack(">d", g)[0] for g in found.groups()])
        if b"set_target" in data:
            target = value
        elif b"/Cameras/default/rotated/<object>" in data and b"position" in data:
            position = value
    assert position is not None and target is not None, "no camera pose in the page"
    return position, target


def test_static_html_keeps_the_table_view():
    from pydrake.geometry import Meshcat  # noqa: PLC0415

    scenario = load_scenario(EXAMPLES / "khepera_fig12.yaml")
    meshcat = Meshcat()
    frame_table(meshcat, scenario)
    position, target = _camera_messages(meshcat.StaticHtml())
    camera, look_at = table_view(scenario)
    # Drake's z-up W to three.js' y-up frame: (x, y, z) -> (x, z, -y).
    np.testing.assert_allclose(position, [camera[0], camera[2], -camera[1]], atol=1e-9)
    np.testing.assert_allclose(target, [look_at[0], look_at[2], -look_at[1]], atol=1e-9)
