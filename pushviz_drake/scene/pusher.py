"""The two Khepera-like pushers: cylinders on actuated planar (x, y, yaw) joints.

Each pusher is its own model instance ``pusher_left`` / ``pusher_right`` holding a chain
world -> prismatic ``x`` -> massless carriage -> prismatic ``y`` -> massless carriage ->
revolute ``yaw`` (axis +z) -> body ``pusher_<side>``. (A ``PlanarJoint`` would be simpler, but
Drake's ``JointActuator`` only actuates single-dof joints, so it cannot carry the PD servo.)
The joint positions are therefore, in order, [x, y, yaw] of the body frame P in W, and the
velocities [x_dot, y_dot, yaw_dot]: this is the layout of the instance's state output port
(6,) and of its desired-state input port (6,).

Body frame P: origin on the cylinder axis at *table level* (z = 0), +x the robot's forward
direction (the marker's right edge, see ``perception.markers.pusher_marker_layout``), z up. The
cylinder (radius and height from ``PusherConfig``) spans z in [clearance, height], clearance =
:data:`pushviz_drake.scene.contact.PUSHER_CLEARANCE` (1 mm), so the pusher never touches the
table and its top face is at ``height``, in the plane of the object's markers when the heights
match. The top 2 mm of the visual is a white plate carrying the marker texture; below it the
body has the robot's colour (left red, right blue).

Actuation: one actuator per joint, each with Drake's implicit PD (``PdControllerGains``) driven
through ``plant.get_desired_state_input_port(instance)`` by a
:class:`~pushviz_drake.scene.drive_servo.DifferentialDriveServo`. Gains are set from a natural
frequency and damping ratio on the body's own mass and yaw inertia (:func:`servo_gains`).
Effort limits: ``max_force`` (N) on each of x and y, ``max_force * axle_length / 2`` (N m) on
yaw (the torque of the two wheel forces, each ``max_force / 2``, at +-axle / 2). The x / y
limits form a box in world axes, not a disc in the robot's axes: a modelling simplification
(at most sqrt(2) more force along a diagonal).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pushviz_drake.perception.markers import MarkerLayout, pusher_marker_layout
from pushviz_drake.scenario import Pose2d, PusherConfig

#: Side names, index 0 = left, 1 = right (as in ``perception.markers.PUSHER_MARKER_IDS``).
PUSHER_SIDES = ("left", "right")
#: Body colours (RGBA) of the left and right pusher.
PUSHER_RGBA = ((0.80, 0.22, 0.18, 1.0), (0.18, 0.38, 0.85, 1.0))
#: Thickness (m) of the textured plate at the top of each pusher (visual only).
PLATE_THICKNESS = 0.002
#: Facets of the round top plate mesh.
PLATE_SEGMENTS = 72
#: Servo natural frequency (rad/s) and damping ratio of the implicit PD on each joint. 80 rad/s
#: (0.16 rad per 2 ms step) is far beyond the 10 Hz controller yet still well resolved by the
#: time step; critical damping avoids overshoot when a robot starts or stops.
SERVO_NATURAL_FREQUENCY = 80.0
SERVO_DAMPING_RATIO = 1.0


@dataclass(frozen=True)
class ServoGains:
    """PD gains and effort limits of one pusher's three joint actuators (x, y, yaw)."""

    kp: tuple[float, float, float]
    kd: tuple[float, float, float]
    effort_limit: tuple[float, float, float]

    def saturation_error(self) -> np.ndarray:
        """Position error (m, m, rad) at which the proportional term alone saturates."""
        return np.asarray(self.effort_limit) / np.asarray(self.kp)


def pusher_inertia(config: PusherConfig) -> tuple[float, float]:
    """(mass, yaw inertia about the axis) of a uniform solid cylinder."""
    return float(config.mass), 0.5 * float(config.mass) * float(config.radius) ** 2


def servo_gains(config: PusherConfig) -> ServoGains:
    """Kp = m w^2, Kd = 2 zeta m w (x, y) and the same with the yaw inertia (yaw)."""
    m, izz = pusher_inertia(config)
    w, z = SERVO_NATURAL_FREQUENCY, SERVO_DAMPING_RATIO
    torque = float(config.max_force) * float(config.axle_length) / 2.0
    return ServoGains(
        kp=(m * w**2, m * w**2, izz * w**2),
        kd=(2 * z * m * w, 2 * z * m * w, 2 * z * izz * w),
        effort_limit=(float(config.max_force), float(config.max_force), torque),
    )


def circle_polygon(radius: float, segments: int = PLATE_SEGMENTS) -> np.ndarray:
    """(segments, 2) CCW regular polygon inscribed in a circle of ``radius``."""
    t = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    return radius * np.c_[np.cos(t), np.sin(t)]


def pusher_plate_mesh_path(config: PusherConfig, index: int) -> Path:
    """Path of pusher ``index``'s textured top plate OBJ (mesh cache, see ``mesh_cache``)."""
    from pushviz_drake.scene.mesh_cache import textured_prism_mesh  # noqa: PLC0415

    h = float(config.height)
    return textured_prism_mesh(
        name=f"pusher_{PUSHER_SIDES[index]}_plate",
        vertices=circle_polygon(float(config.radius)),
        z_bottom=h - PLATE_THICKNESS,
        z_top=h,
        layout=pusher_marker_layout(index, float(config.radius)),
        side_rgb=tuple(PUSHER_RGBA[index][:3]),
    )


@dataclass(frozen=True)
class PusherModel:
    """What :func:`add_pusher` registered (pydrake objects typed loosely on purpose)."""

    index: int
    model_instance: object
    body: object
    joints: tuple  # (x, y, yaw)
    actuators: tuple
    gains: ServoGains
    layout: MarkerLayout
    mesh_path: Path


def add_pusher(plant, config: PusherConfig, index: int, *, friction: float) -> PusherModel:
    """Add pusher ``index`` (0 left, 1 right) to ``plant`` (before ``Finalize``).

    ``friction``: the pusher's per-geometry Coulomb coefficient (see
    :func:`pushviz_drake.scene.contact.per_geometry_friction`).
    """
    from pydrake.geometry import (  # noqa: PLC0415
        Cylinder,
        GeometryInstance,
        IllustrationProperties,
        Mesh,
        PerceptionProperties,
    )
    from pydrake.math import RigidTransform  # noqa: PLC0415
    from pydrake.multibody.tree import (  # noqa: PLC0415
        PdControllerGains,
        PrismaticJoint,
        RevoluteJoint,
        SpatialInertia,
    )

    from pushviz_drake.scene.contact import (  # noqa: PLC0415
        PUSHER_CLEARANCE,
        pusher_proximity_properties,
    )

    side = PUSHER_SIDES[index]
    instance = plant.AddModelInstance(f"pusher_{side}")
    r, h, m = float(config.radius), float(config.height), float(config.mass)
    length = h - PUSHER_CLEARANCE
    z_mid = PUSHER_CLEARANCE + 0.5 * length
    body = plant.AddRigidBody(
        name=f"pusher_{side}",
        model_instance=instance,
        M_BBo_B=SpatialInertia.SolidCylinderWithMass(
            mass=m, radius=r, length=length, unit_vector=[0.0, 0.0, 1.0]
        ).Shift(p_PQ_E=[0.0, 0.0, -z_mid]),
    )
    carriage_x = plant.AddRigidBody(name=f"pusher_{side}_carriage_x", model_instance=instance)
    carriage_y = plant.AddRigidBody(name=f"pusher_{side}_carriage_y", model_instance=instance)
    joint_x = plant.AddJoint(
        PrismaticJoint(
            name=f"pusher_{side}_x", frame_on_parent=plant.world_frame(),
            frame_on_child=carriage_x.body_frame(), axis=[1.0, 0.0, 0.0],
        )
    )
    joint_y = plant.AddJoint(
        PrismaticJoint(
            name=f"pusher_{side}_y", frame_on_parent=carriage_x.body_frame(),
            frame_on_child=carriage_y.body_frame(), axis=[0.0, 1.0, 0.0],
        )
    )
    joint_yaw = plant.AddJoint(
        RevoluteJoint(
            name=f"pusher_{side}_yaw", frame_on_parent=carriage_y.body_frame(),
            frame_on_child=body.body_frame(), axis=[0.0, 0.0, 1.0],
        )
    )
    gains = servo_gains(config)
    actuators = []
    for k, joint in enumerate((joint_x, joint_y, joint_yaw)):
        actuator = plant.AddJointActuator(
            name=f"{joint.name()}_drive", joint=joint, effort_limit=gains.effort_limit[k]
        )
        actuator.set_controller_gains(PdControllerGains(p=gains.kp[k], d=gains.kd[k]))
        actuators.append(actuator)

    X_PG = RigidTransform(p=[0.0, 0.0, z_mid])
    plant.RegisterCollisionGeometry(
        body=body, X_BG=X_PG, shape=Cylinder(radius=r, length=length),
        name=f"pusher_{side}_collision",
        properties=pusher_proximity_properties(friction=friction),
    )
    body_length = h - PLATE_THICKNESS - PUSHER_CLEARANCE
    plant.RegisterVisualGeometry(
        body=body,
        X_BG=RigidTransform(p=[0.0, 0.0, PUSHER_CLEARANCE + 0.5 * body_length]),
        shape=Cylinder(radius=r, length=body_length),
        name=f"pusher_{side}_visual",
        diffuse_color=list(PUSHER_RGBA[index]),
    )
    mesh_path = pusher_plate_mesh_path(config, index)
    plate = GeometryInstance(
        X_PG=RigidTransform(), shape=Mesh(filename=str(mesh_path)), name=f"pusher_{side}_plate"
    )
    plate.set_illustration_properties(IllustrationProperties())
    plate.set_perception_properties(PerceptionProperties())
    plant.RegisterVisualGeometry(body=body, geometry_instance=plate)
    return PusherModel(
        index=index,
        model_instance=instance,
        body=body,
        joints=(joint_x, joint_y, joint_yaw),
        actuators=tuple(actuators),
        gains=gains,
        layout=pusher_marker_layout(index, r),
        mesh_path=mesh_path,
    )


def set_pusher_pose(plant, plant_context, *, side: str, pose: Pose2d) -> None:
    """Set pusher ``side`` ("left"/"right") to ``pose``, at rest."""
    instance = plant.GetModelInstanceByName(f"pusher_{side}")
    x, y, yaw = float(pose.x), float(pose.y), math.radians(float(pose.yaw_deg))
    plant.SetPositions(plant_context, instance, [x, y, yaw])
    plant.SetVelocities(plant_context, instance, np.zeros(3))
