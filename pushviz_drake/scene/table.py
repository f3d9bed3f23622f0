"""The table: a rigid, world-welded box whose top face is the plane z = 0 of W.

2 m (x) by 1.5 m (y), as in the paper's Khepera set-up (Sec. 6.3.1), 4 cm thick, matte
green-grey so that the white top faces of the object and pushers stand out for the marker
detector and the contour extractor.
"""

from __future__ import annotations

#: Table top size (m): x, y, thickness.
TABLE_SIZE = (2.0, 1.5, 0.04)
#: The dual-arm set-up's table (Sec. 6.3.2: about 80 cm x 200 cm): x, y, thickness.
DUAL_ARM_TABLE_SIZE = (2.0, 0.8, 0.04)
#: Matte table colour (RGBA).
TABLE_RGBA = (0.32, 0.42, 0.36, 1.0)


def add_table(plant, *, friction: float, size=TABLE_SIZE):
    """Weld the table to the world in its own model instance ``table``; return its body.

    ``friction`` is the table's per-geometry Coulomb coefficient (see
    :func:`pushviz_drake.scene.contact.per_geometry_friction`); ``size`` (x, y, thickness).
    """
    from pydrake.geometry import Box  # noqa: PLC0415
    from pydrake.math import RigidTransform  # noqa: PLC0415

    from pushviz_drake.scene.contact import table_proximity_properties  # noqa: PLC0415

    lx, ly, lz = size
    instance = plant.AddModelInstance("table")
    body = plant.AddRigidBody(name="table", model_instance=instance)
    plant.WeldFrames(
        frame_on_parent_F=plant.world_frame(), frame_on_child_M=body.body_frame(),
        X_FM=RigidTransform(),
    )
    X_BG = RigidTransform(p=[0.0, 0.0, -0.5 * lz])
    shape = Box(width=lx, depth=ly, height=lz)
    plant.RegisterCollisionGeometry(
        body=body, X_BG=X_BG, shape=shape, name="table_collision",
        properties=table_proximity_properties(friction=friction),
    )
    plant.RegisterVisualGeometry(
        body=body, X_BG=X_BG, shape=shape, name="table_visual", diffuse_color=list(TABLE_RGBA)
    )
    return body
