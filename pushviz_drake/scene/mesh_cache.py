"""Meshes the scene generates: textured prisms (OBJ + MTL + PNG) from footprints and marker
layouts, and plain low-polygon capsules (OBJ) for the arms' links.

Every body the camera must see (the pushed object, each pusher's top plate) is a right prism
over a convex footprint whose top face carries a marker texture. The meshes depend on scenario
values (object size, pusher radius), so they are generated at run time, not shipped in
``models/``.

Cache
-----
Files go to ``<cache>/meshes/<name>-<key>/`` where ``<cache>`` is ``$PUSHVIZ_CACHE_DIR`` if set,
else ``$XDG_CACHE_HOME/pushviz-drake``, else ``~/.cache/pushviz-drake``; if that is not
writable, a directory under the system temp dir is used. ``<key>`` is the first 16 hex digits of
the SHA-256 of everything that determines the files (format version, footprint vertices,
z range, marker layout, texture resolution, side colour), so a changed geometry never reuses stale
files and identical geometries share them. A directory is written under a temporary name and
renamed into place, so concurrent processes (parallel tests) never see half-written files.

Mesh convention
---------------
Vertices are in the body frame (metres). The top face (z = z_top) uses material ``top`` whose
``map_Kd`` is the texture of :func:`pushviz_drake.perception.markers.render_texture`; its UVs
follow that module's convention ``u = (x - x_min) / (x_max - x_min)``,
``v = (y - y_min) / (y_max - y_min)`` over the layout's bounding box. Side and bottom faces use
material ``side`` (flat colour ``Kd``); they carry dummy UVs (0, 0) because Drake's OBJ reader
wants every face of a mesh to have texture coordinates once any face has them.

Capsules (:func:`capsule_mesh`) have no material: the colour is the geometry's diffuse
property. They stand in for ``Capsule`` as *visual* geometry only (collision keeps Drake's
exact ``Capsule``): RenderEngineVtk tessellates a ``Capsule`` finely, and the dual arm's
fourteen link capsules, which cover much of the head camera's view, took about a third of a
1024 x 768 frame's CPU time (95-104 ms per frame, 67 ms without the links drawn; with these
meshes 68-72 ms). 24 sides and 6 rings per hemisphere keep the silhouette within 0.9 % of
the radius (r (1 - cos(pi / 24))).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from pushviz_drake.perception.markers import MarkerLayout, render_texture

#: Bump when the file format or layout of the generated meshes changes.
_FORMAT_VERSION = 2
#: Texture resolution of generated marker textures (pixels per metre of top face). 1500 px/m
#: gives a 0.8 m box a 1200 px wide texture, finer than any camera pixel at ~1.5 m.
TEXTURE_PIXELS_PER_METRE = 1500.0


def cache_dir() -> Path:
    """The root cache directory (see the module docstring); created if missing."""
    candidates = []
    if os.environ.get("PUSHVIZ_CACHE_DIR"):
        candidates.append(Path(os.environ["PUSHVIZ_CACHE_DIR"]))
    xdg = os.environ.get("XDG_CACHE_HOME")
    candidates.append((Path(xdg) if xdg else Path.home() / ".cache") / "pushviz-drake")
    candidates.append(Path(tempfile.gettempdir()) / f"pushviz-drake-{os.getuid()}")
    for candidate in candidates:
        try:
            candidate.mkdir(parents=True, exist_ok=True)
            if os.access(candidate, os.W_OK):
                return candidate
        except OSError:
            continue
    raise OSError("no writable cache directory for pushviz-drake meshes")


def _layout_key(layout: MarkerLayout) -> list:
    return [
        [m.marker_id, round(m.centre[0], 9), round(m.centre[1], 9), round(m.side, 9)]
        for m in layout.markers
    ] + [list(np.round(layout.bbox_min, 9)), list(np.round(layout.bbox_max, 9))]


def _obj_text(
    vertices: np.ndarray, z_bottom: float, z_top: float, layout: MarkerLayout, mtl_name: str
) -> str:
    """OBJ text of the prism (see the module docstring for the conventions)."""
    n = len(vertices)
    lo = np.array(layout.bbox_min, dtype=float)
    hi = np.array(layout.bbox_max, dtype=float)
    centre = vertices.mean(axis=0)  # inside a convex polygon: a good fan centre
    lines = [f"# pushviz-drake textured prism, format {_FORMAT_VERSION}", f"mtllib {mtl_name}"]
    # Positions: 1..n top ring, n+1..2n bottom ring, 2n+1 top centre, 2n+2 bottom centre.
    for x, y in vertices:
        lines.append(f"v {x:.9f} {y:.9f} {z_top:.9f}")
    for x, y in vertices:
        lines.append(f"v {x:.9f} {y:.9f} {z_bottom:.9f}")
    lines.append(f"v {centre[0]:.9f} {centre[1]:.9f} {z_top:.9f}")
    lines.append(f"v {centre[0]:.9f} {centre[1]:.9f} {z_bottom:.9f}")
    # UVs: 1..n top ring, n+1 top centre, n+2 the dummy (0, 0) of untextured faces.
    for p in list(vertices) + [centre]:
        u, v = (np.asarray(p) - lo) / (hi - lo)
        lines.append(f"vt {u:.9f} {v:.9f}")
    lines.append("vt 0 0")
    # Normals: 1 up, 2 down, 3.. one outward normal per side edge.
    lines.append("vn 0 0 1")
    lines.append("vn 0 0 -1")
    for i in range(n):
        edge = vertices[(i + 1) % n] - vertices[i]
        normal = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)  # outward for CCW
        lines.append(f"vn {normal[0]:.9f} {normal[1]:.9f} 0")
    tc, bc, dummy = 2 * n + 1, 2 * n + 2, n + 2
    lines.append("usemtl top")
    for i in range(n):
        a, b = i + 1, (i + 1) % n + 1
        lines.append(f"f {tc}/{n + 1}/1 {a}/{a}/1 {b}/{b}/1")
    lines.append("usemtl side")
    for i in range(n):
        a, b = i + 1, (i + 1) % n + 1
        lines.append(f"f {bc}/{dummy}/2 {n + b}/{dummy}/2 {n + a}/{dummy}/2")
    for i in range(n):
        ta, tb = i + 1, (i + 1) % n + 1
        ba, bb = n + ta, n + tb
        k = i + 3
        lines.append(f"f {ba}/{dummy}/{k} {bb}/{dummy}/{k} {tb}/{dummy}/{k}")
        lines.append(f"f {ba}/{dummy}/{k} {tb}/{dummy}/{k} {ta}/{dummy}/{k}")
    return "\n".join(lines) + "\n"


def _meshes_dir_and_key(key_data: list) -> tuple[Path, str]:
    """The meshes directory (created if missing) and the cache key of ``key_data``: the first
    16 hex digits of the SHA-256 of its ``repr``."""
    root = cache_dir() / "meshes"
    root.mkdir(parents=True, exist_ok=True)
    return root, hashlib.sha256(repr(key_data).encode()).hexdigest()[:16]


def capsule_surface(
    radius: float, length: float, *, sides: int = 24, rings: int = 6
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A closed triangle mesh of a capsule along z, centred at the origin.

    ``length`` is the cylinder part (pole to pole ``length + 2 radius``), as Drake's
    ``Capsule``. Returns ``(vertices (N, 3), normals (N, 3), triangles (M, 3))``: vertices on
    the capsule's surface, unit outward normals of the true capsule at each vertex (smooth
    shading), 0-based triangles wound counter-clockwise seen from outside. ``sides`` vertices
    around, ``rings`` latitude steps per hemisphere between pole and equator.
    """
    if radius <= 0.0 or length < 0.0 or sides < 3 or rings < 1:
        raise ValueError("capsule_surface: radius > 0, length >= 0, sides >= 3, rings >= 1")
    half = 0.5 * length
    # Latitudes of the vertex rings, bottom to top (each pole is one vertex): the bottom
    # hemisphere's rings end at its equator (z = -half), the top one's start at z = +half.
    lat = np.concatenate([
        -0.5 * np.pi + 0.5 * np.pi * np.arange(1, rings + 1) / rings,  # bottom hemisphere
        0.5 * np.pi * np.arange(0, rings) / rings,  # top hemisphere, equator first
    ])
    centre_z = np.concatenate([np.full(rings, -half), np.full(rings, half)])
    theta = 2.0 * np.pi * np.arange(sides) / sides
    normal_rings = np.stack(
        [
            np.cos(lat)[:, None] * np.cos(theta)[None, :],
            np.cos(lat)[:, None] * np.sin(theta)[None, :],
            np.repeat(np.sin(lat)[:, None], sides, axis=1),
        ],
        axis=-1,
    ).reshape(-1, 3)
    ring_centres = np.zeros((2 * rings * sides, 3))
    ring_centres[:, 2] = np.repeat(centre_z, sides)
    vertices = np.vstack([
        [[0.0, 0.0, -half - radius]],
        ring_centres + radius * normal_rings,
        [[0.0, 0.0, half + radius]],
    ])
    normals = np.vstack([[[0.0, 0.0, -1.0]], normal_rings, [[0.0, 0.0, 1.0]]])
    top = len(vertices) - 1
    j = np.arange(sides)
    k = (j + 1) % sides
    triangles = [np.stack([np.zeros(sides, dtype=int), 1 + k, 1 + j], axis=1)]
    for ring in range(2 * rings - 1):
        a, b = 1 + ring * sides, 1 + (ring + 1) * sides
        triangles.append(np.stack([a + j, a + k, b + k], axis=1))
        triangles.append(np.stack([a + j, b + k, b + j], axis=1))
    last = 1 + (2 * rings - 1) * sides
    triangles.append(np.stack([last + j, last + k, np.full(sides, top)], axis=1))
    return vertices, normals, np.vstack(triangles)


def capsule_mesh(radius: float, length: float, *, sides: int = 24, rings: int = 6) -> Path:
    """Write (or reuse) :func:`capsule_surface` as an OBJ with normals; return its path."""
    root, key = _meshes_dir_and_key(
        [_FORMAT_VERSION, round(radius, 9), round(length, 9), sides, rings]
    )
    path = root / f"capsule-{key}.obj"
    if path.is_file():
        return path
    vertices, normals, triangles = capsule_surface(radius, length, sides=sides, rings=rings)
    lines = [f"# pushviz-drake capsule r {radius} l {length}, format {_FORMAT_VERSION}"]
    lines += [f"v {x:.9f} {y:.9f} {z:.9f}" for x, y, z in vertices]
    lines += [f"vn {x:.9f} {y:.9f} {z:.9f}" for x, y, z in normals]
    lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in triangles + 1]
    fd, staging = tempfile.mkstemp(prefix=".capsule-", suffix=".obj", dir=root)
    try:
        with os.fdopen(fd, "w") as handle:
            handle.write("\n".join(lines) + "\n")
        os.replace(staging, path)  # atomic: a parallel writer's file is identical
    except BaseException:
        Path(staging).unlink(missing_ok=True)
        raise
    return path


def _mtl_text(texture_name: str, side_rgb: tuple[float, float, float]) -> str:
    r, g, b = side_rgb
    return (
        "# pushviz-drake marker texture materials\n"
        "newmtl top\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nillum 1\n"
        f"map_Kd {texture_name}\n\n"
        f"newmtl side\nKa 0 0 0\nKd {r:.6f} {g:.6f} {b:.6f}\nKs 0 0 0\nillum 1\n"
    )


def textured_prism_mesh(
    *,
    name: str,
    vertices: np.ndarray,
    z_bottom: float,
    z_top: float,
    layout: MarkerLayout,
    side_rgb: tuple[float, float, float],
) -> Path:
    """Write (or reuse) a textured prism and return the path of its ``.obj`` file.

    ``vertices`` is the (N, 2) convex footprint, counter-clockwise, in the body frame.
    """
    vertices = np.asarray(vertices, dtype=float)
    if z_top <= z_bottom:
        raise ValueError("textured_prism_mesh: z_top must be above z_bottom")
    root, key = _meshes_dir_and_key(
        [
            _FORMAT_VERSION,
            np.round(vertices, 9).tolist(),
            round(z_bottom, 9),
            round(z_top, 9),
            _layout_key(layout),
            TEXTURE_PIXELS_PER_METRE,
            [round(c, 6) for c in side_rgb],
        ]
    )
    final = root / f"{name}-{key}"
    obj_path = final / f"{name}.obj"
    if obj_path.is_file():
        return obj_path
    import cv2  # noqa: PLC0415  (only needed when a texture is written)

    staging = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=root))
    try:
        texture_name = f"{name}_top.png"
        texture = render_texture(layout, pixels_per_metre=TEXTURE_PIXELS_PER_METRE)
        if not cv2.imwrite(str(staging / texture_name), texture[:, :, ::-1]):
            raise OSError(f"could not write {staging / texture_name}")
        (staging / f"{name}.mtl").write_text(_mtl_text(texture_name, side_rgb))
        (staging / f"{name}.obj").write_text(
            _obj_text(vertices, z_bottom, z_top, layout, f"{name}.mtl")
        )
        try:
            staging.rename(final)
        except OSError:
            # Another process won the race; its files are identical.
            shutil.rmtree(staging, ignore_errors=True)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return obj_path
