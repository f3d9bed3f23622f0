"""The pushed object: a uniform-density prism over a convex footprint, with top-face markers.

Body frame O: origin at the footprint's area centroid at *table level* (the bottom face is
z = 0, the top face z = ``height``), x/y as in the footprint, z up. The centre of mass is at
(0, 0, height / 2) (uniform density, so it lies above the centroid as the paper assumes).

The pure functions (footprint, polygon area moments, prism inertia) need no pydrake; the mesh
writer lives in :mod:`pushviz_drake.scene.mesh_cache` and :func:`add_object` registers the body
on a plant.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pushviz_drake.core.polygon import (
    convex_hull_ccw,
    polygon_area_centroid,
    polygon_second_moments,
)
from pushviz_drake.perception.markers import MarkerLayout, object_marker_layout
from pushviz_drake.scenario import ObjectConfig

#: Colour of the object's side and bottom faces (the top is the white marker texture).
OBJECT_SIDE_RGB = (0.72, 0.72, 0.68)


def footprint_vertices(config: ObjectConfig) -> np.ndarray:
    """(N, 2) footprint in O: CCW, centred on its area centroid.

    ``shape: box`` gives the 4 corners of ``size`` (x length, y width), starting at
    (+lx/2, -ly/2). ``shape: polygon`` re-orders ``vertices`` CCW (either orientation is accepted)
    and shifts them so the area centroid is the origin; a non-convex polygon is an error.
    """
    if config.shape == "box":
        lx, ly = (float(s) for s in config.size)
        hx, hy = 0.5 * lx, 0.5 * ly
        return np.array([[hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])
    if config.shape != "polygon":
        raise ValueError(f"object.shape: unknown shape {config.shape!r}")
    v = np.asarray(config.vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
        raise ValueError("object.vertices: needs at least three [x, y] vertices")
    area, _ = polygon_area_centroid(v)
    if area < 0:
        v = v[::-1]
        area = -area
    edges = np.roll(v, -1, axis=0) - v
    following = np.roll(edges, -1, axis=0)
    turns = edges[:, 0] * following[:, 1] - edges[:, 1] * following[:, 0]
    hull = convex_hull_ccw(v)
    hull_area = polygon_area_centroid(hull)[0] if len(hull) >= 3 else 0.0
    if (turns <= 1e-12).any() or len(hull) != len(v) or abs(hull_area - area) > 1e-9 * max(area, 1):
        raise ValueError("object.vertices: the footprint must be a simple convex polygon "
                         "(no collinear or repeated vertices)")
    _, centroid = polygon_area_centroid(v)
    return v - centroid


def object_layout(config: ObjectConfig) -> MarkerLayout:
    """The object's top-face marker layout (in O's x/y, see ``perception.markers``)."""
    return object_marker_layout(footprint_vertices(config), max_markers=config.markers)


def prism_inertia(
    vertices: np.ndarray, height: float, mass: float
) -> tuple[np.ndarray, np.ndarray]:
    """Centre of mass (3,) in O and central inertia matrix (3, 3) of a uniform prism.

    ``vertices`` are CCW with their area centroid at the origin; the prism spans z in
    [0, height]. With A the area, ρ = mass / (A h) and the area moments of
    :func:`polygon_second_moments`: I_xx = ρ h ∫y² + m h²/12, I_yy = ρ h ∫x² + m h²/12,
    I_zz = ρ h (∫x² + ∫y²), I_xy = -ρ h ∫xy, I_xz = I_yz = 0.
    """
    area, centroid = polygon_area_centroid(vertices)
    if np.linalg.norm(centroid) > 1e-9:
        raise ValueError("prism_inertia: vertices must be centred on their area centroid")
    sxx, syy, sxy = polygon_second_moments(vertices)
    k = mass / area  # = ρ h
    z2 = mass * height**2 / 12.0
    inertia = np.array(
        [
            [k * syy + z2, -k * sxy, 0.0],
            [-k * sxy, k * sxx + z2, 0.0],
            [0.0, 0.0, k * (sxx + syy)],
        ]
    )
    return np.array([0.0, 0.0, 0.5 * height]), inertia


def object_mesh_path(config: ObjectConfig) -> Path:
    """Path of the object's textured OBJ (written to the mesh cache on first use)."""
    from pushviz_drake.scene.mesh_cache import textured_prism_mesh  # noqa: PLC0415

    vertices = footprint_vertices(config)
    return textured_prism_mesh(
        name="object",
        vertices=vertices,
        z_bottom=0.0,
        z_top=float(config.height),
        layout=object_marker_layout(vertices, max_markers=config.markers),
        side_rgb=OBJECT_SIDE_RGB,
    )


@dataclass(frozen=True)
class ObjectModel:
    """What :func:`add_object` registered."""

    model_instance: object  # pydrake ModelInstanceIndex
    body: object  # pydrake RigidBody
    footprint: np.ndarray
    layout: MarkerLayout
    mesh_path: Path


def add_object(plant, config: ObjectConfig, *, friction: float) -> ObjectModel:
    """Add the object as a free body in its own model instance ``object``.

    ``friction`` is the object's own per-geometry Coulomb coefficient (see
    :func:`pushviz_drake.scene.contact.per_geometry_friction`). Collision: a compliant
    hydroelastic ``Box`` (box shape) or ``Convex`` prism (polygon shape). Visual: the textured
    mesh, with illustration and perception roles, material from its MTL file.
    """
    from pydrake.geometry import (  # noqa: PLC0415
        Box,
        Convex,
        GeometryInstance,
        IllustrationProperties,
        Mesh,
        PerceptionProperties,
    )
    from pydrake.math import RigidTransform  # noqa: PLC0415
    from pydrake.multibody.tree import RotationalInertia, SpatialInertia  # noqa: PLC0415

    from pushviz_drake.scene.contact import object_proximity_properties  # noqa: PLC0415

    footprint = footprint_vertices(config)
    layout = object_marker_layout(footprint, max_markers=config.markers)
    h = float(config.height)
    p_OScm, inertia = prism_inertia(footprint, h, float(config.mass))
    instance = plant.AddModelInstance("object")
    body = plant.AddRigidBody(
        name="object",
        model_instance=instance,
        M_BBo_B=SpatialInertia.MakeFromCentralInertia(
            mass=float(config.mass),
            p_PScm_E=p_OScm,
            I_SScm_E=RotationalInertia(
                Ixx=inertia[0, 0],
                Iyy=inertia[1, 1],
                Izz=inertia[2, 2],
                Ixy=inertia[0, 1],
                Ixz=0.0,
                Iyz=0.0,
            ),
        ),
    )
    if config.shape == "box":
        shape = Box(width=float(config.size[0]), depth=float(config.size[1]), height=h)
        X_OG = RigidTransform(p=[0.0, 0.0, 0.5 * h])
    else:
        n = len(footprint)
        points = np.vstack([np.c_[footprint, np.zeros(n)], np.c_[footprint, np.full(n, h)]]).T
        shape = Convex(points=points, label="object_prism")
        X_OG = RigidTransform()
    plant.RegisterCollisionGeometry(
        body=body,
        X_BG=X_OG,
        shape=shape,
        name="object_collision",
        properties=object_proximity_properties(friction=friction),
    )
    mesh_path = object_mesh_path(config)
    visual = GeometryInstance(X_PG=RigidTransform(), shape=Mesh(filename=str(mesh_path)),
                              name="object_visual")
    visual.set_illustration_properties(IllustrationProperties())
    visual.set_perception_properties(PerceptionProperties())
    plant.RegisterVisualGeometry(body=body, geometry_instance=visual)
    return ObjectModel(instance, body, footprint, layout, mesh_path)
