"""The low-polygon capsule the arms' links are drawn with: on the capsule's surface, closed,
wound outward, and read by Drake as a mesh of the capsule's size."""

from __future__ import annotations

import numpy as np
import pytest

from pushviz_drake.scene.mesh_cache import capsule_mesh, capsule_surface

RADIUS, LENGTH = 0.07, 0.2025


def _nearest_axis_point(points):
    """The point of the capsule's axis segment nearest to each of ``points`` (N, 3)."""
    z = np.clip(points[:, 2], -0.5 * LENGTH, 0.5 * LENGTH)
    return np.stack([0 * z, 0 * z, z], axis=1)


def test_vertices_lie_on_the_capsule_and_normals_point_out_of_it():
    vertices, normals, _ = capsule_surface(RADIUS, LENGTH, sides=24, rings=6)
    assert len(vertices) == 2 + 2 * 6 * 24
    axis_point = _nearest_axis_point(vertices)
    np.testing.assert_allclose(np.linalg.norm(vertices - axis_point, axis=1), RADIUS, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(axis_point + RADIUS * normals, vertices, atol=1e-12)
    assert vertices[:, 2].min() == pytest.approx(-0.5 * LENGTH - RADIUS)
    assert vertices[:, 2].max() == pytest.approx(0.5 * LENGTH + RADIUS)


def test_the_mesh_is_closed_and_wound_outward():
    vertices, _, triangles = capsule_surface(RADIUS, LENGTH, sides=16, rings=4)
    edges = {}
    for a, b, c in triangles:
        for e in ((a, b), (b, c), (c, a)):
            edges[e] = edges.get(e, 0) + 1
    # Closed and consistently oriented: every directed edge once, its reverse once.
    assert all(count == 1 for count in edges.values())
    assert all((b, a) in edges for a, b in edges)
    p = vertices[triangles]
    face_normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert np.all(np.linalg.norm(face_normal, axis=1) > 0.0)  # no degenerate triangle
    centres = p.mean(axis=1)
    outward = centres - _nearest_axis_point(centres)
    assert np.all(np.sum(face_normal * outward, axis=1) > 0.0)
    # Divergence theorem: the enclosed volume approaches the capsule's from below.
    volume = np.sum(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2]))) / 6.0
    exact = np.pi * RADIUS**2 * LENGTH + 4.0 / 3.0 * np.pi * RADIUS**3
    assert 0.9 * exact < volume < exact


def test_bad_sizes_are_refused():
    with pytest.raises(ValueError):
        capsule_surface(0.0, 0.1)
    with pytest.raises(ValueError):
        capsule_surface(0.05, 0.1, sides=2)


def test_drake_reads_the_file_with_the_capsules_extent(tmp_path, monkeypatch):
    from pydrake.geometry import Mesh

    monkeypatch.setenv("PUSHVIZ_CACHE_DIR", str(tmp_path))
    path = capsule_mesh(RADIUS, LENGTH)
    assert path.is_file() and path.parent.parent == tmp_path
    assert capsule_mesh(RADIUS, LENGTH) == path  # reused
    hull = Mesh(filename=str(path)).GetConvexHull()
    assert hull.num_vertices() == 2 + 2 * 6 * 24
    box = np.ptp(np.array([hull.vertex(i) for i in range(hull.num_vertices())]), axis=0)
    np.testing.assert_allclose(box, [2 * RADIUS, 2 * RADIUS, LENGTH + 2 * RADIUS], atol=1e-6)
