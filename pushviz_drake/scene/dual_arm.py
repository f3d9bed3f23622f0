"""The dual-arm pusher: two 7-DOF arms with the KUKA LBR iiwa 14's layout, built from primitives.

Kinematics (published iiwa 14 R820 numbers, zero configuration = arm straight up along the
base's +z): joint axes z, y, z, y, z, y, z; the bending joints 2, 4 and 6 sit 0.36 m, 0.78 m
(+0.42) and 1.18 m (+0.40) above the base, the flange 0.126 m above joint 6. The roll joints 1,
3, 5, 7 are placed along the links as in the real arm (0.1575, 0.5645, 0.9645, 1.261 m); their
height does not change the kinematics. Joint limits (deg) +-170, +-120, +-170, +-120, +-170,
+-120, +-175; velocity limits (deg/s) 85, 85, 100, 75, 130, 135, 135; torque limits (N m) 320,
320, 176, 176, 110, 40, 40. Link masses are the arm's (about 4, 4, 3, 2.7, 1.7, 1.8, 0.3 kg) on
solid cylinders.

Each arm is its own model instance ``arm_left`` / ``arm_right``: a base welded to the world at
the torso (:func:`arm_base_poses`), links ``<side>_link1`` ... ``<side>_link7`` and a tool body
``tool_<side>`` welded to the flange. The tool is a vertical finger (pointing down along the
flange axis) ending in a contact cylinder with *rigid hydroelastic* properties (the part
that touches the object), and it carries a thin horizontal plate with the arm's ArUco marker,
held beside the finger on the side of the arm's own base (towards the head camera, so the
finger and the arm above it do not hide it). The tool frame F has its origin on the finger
axis at the centre of the contact cylinder, z_F up when the finger points down, x_F along the
flange's x. The marker plate lies ``marker_height`` above F (at the object's top-face height
plus 1 mm when the tip is at contact height, so the plate is in the plane of the object's
markers, like the Khepera tops); its marker centre is ``marker_offset`` behind F along -x_F.

Actuation: one actuator per joint with Drake's implicit PD (``PdControllerGains``), driven
through ``plant.get_desired_state_input_port(arm_instance)`` (desired [q, v], 14) and limited to
the torque limits. Gravity is switched off for the arm instances: the real arm's controller
compensates gravity itself, which this stands for.

Collision: every link has a capsule (point contact fallback: no hydroelastic properties) so
that arm-arm, arm-table and arm-object contacts exist in the plant's contact results (the tests
assert there are none); pairs of links of one arm less than three joints apart are filtered
(their capsules overlap around the joints by construction). The torso is a rigid box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pushviz_drake.perception.markers import PUSHER_MARKER_IDS, Marker, MarkerLayout
from pushviz_drake.scenario import ArmConfig

ARM_SIDES = ("left", "right")
NUM_JOINTS = 7
#: Joint origins along the parent link (m): joint i sits JOINT_OFFSETS[i] above joint i - 1
#: (joint 1 above the base); FLANGE_OFFSET above joint 7.
JOINT_OFFSETS = (0.1575, 0.2025, 0.2045, 0.2155, 0.1845, 0.2155, 0.081)
FLANGE_OFFSET = 0.045
JOINT_AXES = ((0, 0, 1), (0, 1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1))
JOINT_LIMITS_DEG = (170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0)
VELOCITY_LIMITS_DEG = (85.0, 85.0, 100.0, 75.0, 130.0, 135.0, 135.0)
TORQUE_LIMITS = (320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0)
LINK_MASSES = (4.0, 4.0, 3.0, 2.7, 1.7, 1.8, 0.3)
LINK_RADII = (0.07, 0.07, 0.065, 0.065, 0.06, 0.055, 0.045)
#: Implicit PD gains per joint (N m / rad, N m s / rad): stiff enough that a 10 N push at the
#: tip deflects it by about 1 cm, well damped on the links' inertia at the 5 ms plant step.
PD_KP = (2500.0, 2500.0, 1200.0, 1200.0, 400.0, 300.0, 100.0)
PD_KD = (120.0, 120.0, 50.0, 50.0, 12.0, 8.0, 2.0)
#: Colours: links, the left and right tools, the torso.
LINK_RGBA = (0.92, 0.45, 0.05, 1.0)
TOOL_RGBA = ((0.80, 0.22, 0.18, 1.0), (0.18, 0.38, 0.85, 1.0))
TORSO_RGBA = (0.35, 0.35, 0.38, 1.0)
#: Tool plate thickness (m, visual only) and the marker's share of the plate diameter.
PLATE_THICKNESS = 0.002
MARKER_FILL = 0.625  # marker side = 1.25 * plate radius, as on the Khepera tops


def joint_limits() -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) joint position limits (rad)."""
    upper = np.radians(JOINT_LIMITS_DEG)
    return -upper, upper


def velocity_limits() -> np.ndarray:
    """Joint velocity limits (rad/s)."""
    return np.radians(VELOCITY_LIMITS_DEG)


def arm_base_poses(config: ArmConfig) -> tuple[np.ndarray, np.ndarray]:
    """(left, right) base positions in W (m): the torso's shoulders, base z axis up."""
    x, y, z = float(config.mount_x), float(config.mount_y), float(config.mount_z)
    return np.array([-x, y, z]), np.array([x, y, z])


def home_positions(config: ArmConfig, side: int) -> np.ndarray:
    """Home joint positions (rad) of arm ``side`` (0 left, 1 right).

    The right arm mirrors the left one through its base's x = 0 plane: a reflection turns every
    rotation about z or y (all joint axes) into its inverse, so all joints change sign; joint 7
    then turns by another half turn so that the mirrored tool's x_F points the same way as the
    left one's (the mirror image of a frame is left-handed)."""
    return mirror_positions(np.radians(np.asarray(config.home_deg, dtype=float)), side)


def mirror_positions(q, side: int) -> np.ndarray:
    """Left-arm joint positions (rad) carried over to arm ``side`` (see home_positions)."""
    q = np.asarray(q, dtype=float).copy()
    if side == 1:
        q = -q
        q[6] = math.remainder(q[6] + math.pi, 2.0 * math.pi)
    return q


def tool_marker_layout(config: ArmConfig, side: int) -> MarkerLayout:
    """The tool plate's marker in the tool frame F (centre ``marker_offset`` behind the
    finger along -x_F)."""
    r = float(config.marker_radius)
    cx = -float(config.marker_offset)
    marker = Marker(PUSHER_MARKER_IDS[side], (cx, 0.0), 2.0 * MARKER_FILL * r)
    return MarkerLayout((marker,), (cx - r, -r), (cx + r, r))


def marker_height(config: ArmConfig, object_height: float) -> float:
    """Height (m) of the tool's marker plate above the tool frame origin."""
    return float(object_height) + 0.001 - contact_height(config, object_height)


def contact_height(config: ArmConfig, object_height: float) -> float:
    """Height (m) of the tool frame (centre of the contact cylinder) while pushing."""
    if config.contact_height > 0:
        return float(config.contact_height)
    return 0.5 * float(object_height)


def tool_plate_mesh_path(config: ArmConfig, side: int, object_height: float) -> Path:
    """Path of the tool plate's textured OBJ (mesh cache)."""
    from pushviz_drake.scene.mesh_cache import textured_prism_mesh  # noqa: PLC0415
    from pushviz_drake.scene.pusher import circle_polygon  # noqa: PLC0415

    h = marker_height(config, object_height)
    layout = tool_marker_layout(config, side)
    centre = np.array([-float(config.marker_offset), 0.0])
    return textured_prism_mesh(
        name=f"tool_{ARM_SIDES[side]}_plate",
        vertices=circle_polygon(float(config.marker_radius)) + centre,
        z_bottom=h - PLATE_THICKNESS,
        z_top=h,
        layout=layout,
        side_rgb=tuple(TOOL_RGBA[side][:3]),
    )


@dataclass(frozen=True)
class ArmModel:
    """What :func:`add_arm` registered (pydrake objects typed loosely)."""

    index: int
    model_instance: object
    links: tuple
    joints: tuple
    tool: object
    layout: MarkerLayout


def add_arm(
    plant,
    config: ArmConfig,
    side: int,
    *,
    X_WBase=None,
    object_height: float,
    friction: float,
    visual: bool = True,
    collision: bool = True,
    name_prefix: str = "",
) -> ArmModel:
    """Add arm ``side`` (0 left, 1 right) to ``plant`` before ``Finalize``.

    ``X_WBase``: pose of the base (a ``RigidTransform``; default from
    :func:`arm_base_poses`). ``visual=False, collision=False`` builds the bare kinematic model
    the controller side uses for its differential IK (the robot's own, known kinematics).
    """
    from pydrake.geometry import (  # noqa: PLC0415
        Capsule,
        Cylinder,
        GeometryInstance,
        IllustrationProperties,
        Mesh,
        PerceptionProperties,
    )
    from pydrake.math import RigidTransform, RollPitchYaw  # noqa: PLC0415
    from pydrake.multibody.tree import (  # noqa: PLC0415
        PdControllerGains,
        RevoluteJoint,
        SpatialInertia,
        WeldJoint,
    )

    from pushviz_drake.scene.contact import pusher_proximity_properties  # noqa: PLC0415
    from pushviz_drake.scene.mesh_cache import capsule_mesh  # noqa: PLC0415

    name = f"{name_prefix}{ARM_SIDES[side]}"
    instance = plant.AddModelInstance(f"arm_{name}")
    if X_WBase is None:
        X_WBase = RigidTransform(p=arm_base_poses(config)[side])
    base = plant.AddRigidBody(
        name=f"{name}_link0",
        model_instance=instance,
        M_BBo_B=SpatialInertia.SolidCylinderWithMass(
            mass=5.0, radius=0.08, length=0.1575, unit_vector=[0, 0, 1]
        ),
    )
    plant.WeldFrames(
        frame_on_parent_F=plant.world_frame(), frame_on_child_M=base.body_frame(), X_FM=X_WBase
    )
    lower, upper = joint_limits()
    speeds = velocity_limits()
    offsets = (*JOINT_OFFSETS[1:], FLANGE_OFFSET)
    parent, links, joints = base, [], []
    link_lengths = [JOINT_OFFSETS[0], *offsets]
    for i in range(NUM_JOINTS):
        length = offsets[i]
        link = plant.AddRigidBody(
            name=f"{name}_link{i + 1}",
            model_instance=instance,
            M_BBo_B=SpatialInertia.SolidCylinderWithMass(
                mass=LINK_MASSES[i], radius=LINK_RADII[i], length=length, unit_vector=[0, 0, 1]
            ).Shift(p_PQ_E=[0.0, 0.0, -0.5 * length]),
        )
        frame_on_parent = plant.AddFrame(
            _fixed_frame(f"{name}_joint{i + 1}_parent", parent, [0, 0, link_lengths[i]])
        )
        joint = plant.AddJoint(
            RevoluteJoint(
                name=f"{name}_joint{i + 1}",
                frame_on_parent=frame_on_parent,
                frame_on_child=link.body_frame(),
                axis=list(JOINT_AXES[i]),
                pos_lower_limit=float(lower[i]),
                pos_upper_limit=float(upper[i]),
                damping=0.0,
            )
        )
        joint.set_velocity_limits([-float(speeds[i])], [float(speeds[i])])
        actuator = plant.AddJointActuator(
            name=f"{name}_joint{i + 1}_motor", joint=joint, effort_limit=TORQUE_LIMITS[i]
        )
        actuator.set_controller_gains(PdControllerGains(p=PD_KP[i], d=PD_KD[i]))
        links.append(link)
        joints.append(joint)
        parent = link
    # Tool: F at the contact cylinder's centre, tool_length below the flange along its axis.
    tool = plant.AddRigidBody(
        name=f"tool_{name}",
        model_instance=instance,
        M_BBo_B=SpatialInertia.SolidCylinderWithMass(
            mass=0.2, radius=0.015, length=float(config.tool_length), unit_vector=[0, 0, 1]
        ).Shift(p_PQ_E=[0.0, 0.0, -0.5 * float(config.tool_length)]),
    )
    X_L7F = RigidTransform(
        rpy=RollPitchYaw(math.pi, 0.0, 0.0),
        p=[0.0, 0.0, FLANGE_OFFSET + float(config.tool_length)],
    )
    plant.AddJoint(
        WeldJoint(
            name=f"{name}_tool_weld",
            frame_on_parent_F=links[-1].body_frame(),
            frame_on_child_M=tool.body_frame(),
            X_FM=X_L7F,
        )
    )
    tip_r, tip_l = float(config.tip_radius), float(config.tip_length)
    shaft = float(config.tool_length) - 0.5 * tip_l
    if collision:
        plant.RegisterCollisionGeometry(
            body=tool,
            X_BG=RigidTransform(),
            shape=Cylinder(radius=tip_r, length=tip_l),
            name=f"tool_{name}_tip",
            properties=pusher_proximity_properties(friction=friction),
        )
        for i, link in enumerate(links):
            length = link_lengths[i + 1]
            plant.RegisterCollisionGeometry(
                body=link,
                X_BG=RigidTransform(p=[0.0, 0.0, 0.5 * length]),
                shape=Capsule(radius=0.9 * LINK_RADII[i], length=max(length, 0.01)),
                name=f"{name}_link{i + 1}_collision",
                properties=_point_contact_properties(friction),
            )
        plant.RegisterCollisionGeometry(
            body=tool,
            X_BG=RigidTransform(p=[0.0, 0.0, 0.5 * tip_l + 0.5 * (shaft - 0.02)]),
            shape=Cylinder(radius=0.012, length=shaft - 0.02),
            name=f"tool_{name}_shaft_collision",
            properties=_point_contact_properties(friction),
        )
    if visual:
        plant.RegisterVisualGeometry(
            body=base,
            X_BG=RigidTransform(p=[0.0, 0.0, 0.5 * JOINT_OFFSETS[0]]),
            shape=Cylinder(radius=0.08, length=JOINT_OFFSETS[0]),
            name=f"{name}_link0_visual",
            diffuse_color=list(TORSO_RGBA),
        )
        for i, link in enumerate(links):
            length = link_lengths[i + 1]
            plant.RegisterVisualGeometry(
                body=link,
                X_BG=RigidTransform(p=[0.0, 0.0, 0.5 * length]),
                shape=Mesh(filename=str(capsule_mesh(LINK_RADII[i], max(length, 0.01)))),
                name=f"{name}_link{i + 1}_visual",
                diffuse_color=list(LINK_RGBA),
            )
        colour = list(TOOL_RGBA[side])
        plant.RegisterVisualGeometry(
            body=tool, X_BG=RigidTransform(), shape=Cylinder(radius=tip_r, length=tip_l),
            name=f"tool_{name}_tip_visual", diffuse_color=colour,
        )
        plant.RegisterVisualGeometry(
            body=tool,
            X_BG=RigidTransform(p=[0.0, 0.0, 0.5 * tip_l + 0.5 * shaft]),
            shape=Cylinder(radius=0.012, length=shaft),
            name=f"tool_{name}_shaft_visual",
            diffuse_color=[0.7, 0.7, 0.72, 1.0],
        )
        h = marker_height(config, object_height)
        d = float(config.marker_offset)
        plant.RegisterVisualGeometry(
            body=tool,
            X_BG=RigidTransform(p=[-0.5 * d, 0.0, h - 0.006]),
            shape=_box(d, 0.01, 0.008),
            name=f"tool_{name}_plate_arm",
            diffuse_color=[0.7, 0.7, 0.72, 1.0],
        )
        plate = GeometryInstance(
            X_PG=RigidTransform(),
            shape=Mesh(filename=str(tool_plate_mesh_path(config, side, object_height))),
            name=f"tool_{name}_plate",
        )
        plate.set_illustration_properties(IllustrationProperties())
        plate.set_perception_properties(PerceptionProperties())
        plant.RegisterVisualGeometry(body=tool, geometry_instance=plate)
    return ArmModel(
        index=side,
        model_instance=instance,
        links=(base, *links),
        joints=tuple(joints),
        tool=tool,
        layout=tool_marker_layout(config, side),
    )


def _fixed_frame(name, body, p):
    from pydrake.math import RigidTransform  # noqa: PLC0415
    from pydrake.multibody.tree import FixedOffsetFrame  # noqa: PLC0415

    return FixedOffsetFrame(name=name, P=body.body_frame(), X_PF=RigidTransform(p=p))


def _point_contact_properties(friction: float):
    """Proximity properties without hydroelastic ones (point contact), with friction."""
    from pydrake.geometry import AddContactMaterial, ProximityProperties  # noqa: PLC0415

    from pushviz_drake.scene.contact import coulomb_friction  # noqa: PLC0415

    props = ProximityProperties()
    AddContactMaterial(properties=props, friction=coulomb_friction(float(friction)))
    return props


def _box(x, y, z):
    from pydrake.geometry import Box  # noqa: PLC0415

    return Box(width=x, depth=y, height=z)


def add_torso(plant, config: ArmConfig, *, friction: float):
    """The torso the arms hang from: a rigid box behind the table edge, welded to the world."""
    from pydrake.math import RigidTransform  # noqa: PLC0415

    instance = plant.AddModelInstance("torso")
    body = plant.AddRigidBody(name="torso", model_instance=instance)
    plant.WeldFrames(
        frame_on_parent_F=plant.world_frame(), frame_on_child_M=body.body_frame(),
        X_FM=RigidTransform(),
    )
    width = 2.0 * float(config.mount_x) - 0.2
    depth = 0.3
    top = float(config.mount_z) + 0.2
    X_BG = RigidTransform(p=[0.0, float(config.mount_y) - 0.1, 0.5 * (top - 0.75)])
    shape = _box(max(width, 0.1), depth, top + 0.75)
    plant.RegisterCollisionGeometry(
        body=body, X_BG=X_BG, shape=shape, name="torso_collision",
        properties=_point_contact_properties(friction),
    )
    plant.RegisterVisualGeometry(
        body=body, X_BG=X_BG, shape=shape, name="torso_visual", diffuse_color=list(TORSO_RGBA)
    )
    return body


@dataclass(frozen=True)
class DualArmModel:
    """Both arms and the torso."""

    arms: tuple
    torso: object


def add_dual_arm(plant, config: ArmConfig, *, object_height: float, friction: float):
    """Torso and both arms (before ``Finalize``); gravity off for the arms (see module doc)."""
    torso = add_torso(plant, config, friction=friction)
    arms = tuple(
        add_arm(plant, config, side, object_height=object_height, friction=friction)
        for side in (0, 1)
    )
    for arm in arms:
        plant.set_gravity_enabled(arm.model_instance, False)
    return DualArmModel(arms=arms, torso=torso)


def filter_arm_collisions(plant, scene_graph, model: DualArmModel) -> None:
    """After ``Finalize``: filter collisions between links of one arm fewer than three joints
    apart, and between each arm's base and the torso and table it stands on."""
    from pydrake.geometry import CollisionFilterDeclaration  # noqa: PLC0415

    manager = scene_graph.collision_filter_manager()
    for arm in model.arms:
        bodies = (*arm.links, arm.tool)
        for i in range(len(bodies)):
            for j in range(i + 1, min(i + 3, len(bodies))):
                a = plant.CollectRegisteredGeometries(bodies=[bodies[i]])
                b = plant.CollectRegisteredGeometries(bodies=[bodies[j]])
                manager.Apply(CollisionFilterDeclaration().ExcludeBetween(set_A=a, set_B=b))
        near_base = plant.CollectRegisteredGeometries(bodies=list(arm.links[:3]))
        fixed = plant.CollectRegisteredGeometries(bodies=[model.torso])
        manager.Apply(CollisionFilterDeclaration().ExcludeBetween(set_A=near_base, set_B=fixed))


def arm_kinematics_plant(config: ArmConfig, *, object_height: float):
    """A bare plant holding one arm at the identity base pose (no geometry): the robot's own
    kinematic model, for the controller side's differential IK. Returns (plant, tool frame)."""
    from pydrake.math import RigidTransform  # noqa: PLC0415
    from pydrake.multibody.plant import MultibodyPlant  # noqa: PLC0415

    plant = MultibodyPlant(time_step=0.0)
    arm = add_arm(
        plant, config, 0, X_WBase=RigidTransform(), object_height=object_height, friction=0.5,
        visual=False, collision=False,
    )
    plant.Finalize()
    return plant, arm.tool.body_frame()


def geometry_categories(plant, scene_graph) -> dict:
    """Collision geometry id -> "tip" (a finger's contact tip), "arm" (links, tool shafts,
    torso), "table" or "object", for :class:`pushviz_drake.systems.probe.ArmContactProbe`."""
    inspector = scene_graph.model_inspector()
    categories = {}
    for name, category in (("table", "table"), ("object", "object"), ("torso", "arm"),
                           ("arm_left", "arm"), ("arm_right", "arm")):
        if not plant.HasModelInstanceNamed(name):
            continue
        instance = plant.GetModelInstanceByName(name)
        for index in plant.GetBodyIndices(instance):
            body = plant.get_body(index)
            for geometry in plant.GetCollisionGeometriesForBody(body):
                tip = inspector.GetName(geometry).endswith("_tip")
                categories[geometry] = "tip" if tip else category
    return categories
