"""Object footprint, inertia and textured mesh (pure functions + written files)."""

import math

import numpy as np
import pytest

from pushviz_drake.core.polygon import polygon_area_centroid
from pushviz_drake.perception.markers import object_marker_layout
from pushviz_drake.scenario import ObjectConfig
from pushviz_drake.scene.object_model import (
    footprint_vertices,
    object_layout,
    object_mesh_path,
    prism_inertia,
)

INERTIA_TOLERANCE = 1e-12  # kg m^2, exact formulas


def test_box_footprint_is_ccw_and_centred():
    v = footprint_vertices(ObjectConfig(shape="box", size=[0.8, 0.4]))
    area, centroid = polygon_area_centroid(v)
    assert v.shape == (4, 2)
    assert area == pytest.approx(0.32)
    np.testing.assert_allclose(centroid, 0.0, atol=1e-15)
    np.testing.assert_allclose(v.max(axis=0), [0.4, 0.2])


def test_polygon_is_recentred_and_made_ccw():
    cw = [[1.0, 1.0], [1.3, 0.2], [0.7, 0.0], [0.5, 0.8]]  # clockwise, off-centre
    v = footprint_vertices(ObjectConfig(shape="polygon", vertices=cw))
    area, centroid = polygon_area_centroid(v)
    assert area > 0
    np.testing.assert_allclose(centroid, 0.0, atol=1e-12)
    # Same shape: the vertex set is the input shifted by one vector.
    shift = np.asarray(cw) - v[::-1]
    np.testing.assert_allclose(shift, np.broadcast_to(shift[0], shift.shape), atol=1e-12)


def test_non_convex_polygon_is_rejected():
    dart = [[0, 0], [1, 0.5], [0, 1], [0.3, 0.5]]
    with pytest.raises(ValueError, match="convex"):
        footprint_vertices(ObjectConfig(shape="polygon", vertices=dart))


def test_box_inertia_matches_drake_solid_box():
    from pydrake.multibody.tree import SpatialInertia

    config = ObjectConfig(shape="box", size=[0.8, 0.4], height=0.07, mass=1.5)
    com, inertia = prism_inertia(footprint_vertices(config), 0.07, 1.5)
    np.testing.assert_allclose(com, [0, 0, 0.035])
    expected = SpatialInertia.SolidBoxWithMass(mass=1.5, lx=0.8, ly=0.4, lz=0.07)
    np.testing.assert_allclose(
        inertia, expected.CalcRotationalInertia().CopyToFullMatrix3(), atol=INERTIA_TOLERANCE
    )


def test_rotated_box_as_polygon_has_rotated_inertia():
    box = footprint_vertices(ObjectConfig(shape="box", size=[0.6, 0.3]))
    a = math.radians(30)
    R2 = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    rotated = footprint_vertices(ObjectConfig(shape="polygon", vertices=(box @ R2.T).tolist()))
    _, inertia_box = prism_inertia(box, 0.05, 2.0)
    _, inertia_rot = prism_inertia(rotated, 0.05, 2.0)
    R = np.eye(3)
    R[:2, :2] = R2
    np.testing.assert_allclose(inertia_rot, R @ inertia_box @ R.T, atol=INERTIA_TOLERANCE)


def test_layout_helper_matches_markers_module():
    config = ObjectConfig()
    assert object_layout(config) == object_marker_layout(footprint_vertices(config))
    assert object_layout(config).ids() == (0, 1, 2, 3)


def _parse_obj(path):
    v, vt, faces, material = [], [], [], None
    for line in path.read_text().splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            v.append([float(p) for p in parts[1:4]])
        elif parts[0] == "vt":
            vt.append([float(p) for p in parts[1:3]])
        elif parts[0] == "usemtl":
            material = parts[1]
        elif parts[0] == "f":
            faces.append((material, [tuple(int(i) - 1 for i in p.split("/")) for p in parts[1:]]))
    return np.array(v), np.array(vt), faces


def test_mesh_top_face_uvs_follow_marker_convention(tmp_path, monkeypatch):
    monkeypatch.setenv("PUSHVIZ_CACHE_DIR", str(tmp_path))
    config = ObjectConfig(shape="polygon", vertices=[[0, 0], [0.5, -0.1], [0.6, 0.3], [0.1, 0.4]])
    path = object_mesh_path(config)
    assert path.is_file() and path.is_relative_to(tmp_path)
    assert (path.parent / "object.mtl").is_file()
    assert (path.parent / "object_top.png").is_file()
    v, vt, faces = _parse_obj(path)
    layout = object_layout(config)
    lo, hi = np.array(layout.bbox_min), np.array(layout.bbox_max)
    top = [f for f in faces if f[0] == "top"]
    assert top
    for _, corners in top:
        for vi, ti, _ in corners:
            assert v[vi, 2] == pytest.approx(config.height)
            np.testing.assert_allclose(vt[ti], (v[vi, :2] - lo) / (hi - lo), atol=1e-8)
    assert v[:, 2].min() == pytest.approx(0.0)
    # A second call reuses the cached files.
    mtime = path.stat().st_mtime_ns
    assert object_mesh_path(config) == path and path.stat().st_mtime_ns == mtime
