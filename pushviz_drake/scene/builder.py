"""The push scene: table, object, two pushers with drive servos, camera.

:func:`add_push_scene` adds everything to a ``DiagramBuilder`` and finalizes the plant;
:func:`set_initial_state` poses the bodies from the scenario; :func:`object_pose_2d` and
:func:`pusher_poses_2d` read ground truth (for evaluation and plots only: the controller side
must not use them); :func:`render_image` renders one frame of a static scene (the target image).

Frames: W has its origin at the centre of the table top, z up. The object's frame O and each
pusher's frame P have their origin at table level (z = 0), so a planar pose (x, y, yaw) of the
body is the pose of O (or P) in W.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant

from pushviz_drake.perception.markers import MarkerLayout
from pushviz_drake.scenario import Pose2d, Scenario
from pushviz_drake.scene.camera import add_camera
from pushviz_drake.scene.contact import exclude_collisions, per_geometry_friction, plant_config
from pushviz_drake.scene.drive_servo import DifferentialDriveServo
from pushviz_drake.scene.object_model import add_object
from pushviz_drake.scene.pusher import add_pusher
from pushviz_drake.scene.table import add_table


@dataclass
class PushScene:
    """Handles to what :func:`add_push_scene` built (pydrake objects typed loosely)."""

    plant: object
    scene_graph: object
    object_instance: object
    object_body: object
    #: Model instances and bodies of the (left, right) pushers; empty without pushers.
    pusher_instances: tuple = ()
    pusher_bodies: tuple = ()
    #: The drive servos (left, right) and their ports: ``wheel_speeds`` inputs (2,) rad/s
    #: [left wheel, right wheel] to connect the controller side to, and ``body_velocity``
    #: outputs (v, omega) after saturation.
    drive_servos: tuple = ()
    wheel_speed_ports: tuple = ()
    body_velocity_ports: tuple = ()
    #: The world-fixed ``RgbdSensor`` (None with ``camera=False``).
    camera: object | None = None
    #: (N, 2) CCW object footprint in O (m).
    footprint: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    object_layout: MarkerLayout | None = None
    pusher_layouts: tuple = ()
    #: ``robots: dual_arm`` only: the arms' model instances (left, right), their home joint
    #: positions (rad), and the height of the tools' marker plates above the tool frames
    #: (the pushers' bodies are then the tools). None for the Khepera pushers.
    arm_instances: tuple = ()
    arm_homes: tuple = ()
    pusher_marker_height: float | None = None


def add_push_scene(builder, scenario: Scenario, *, camera: bool = True,
                   pushers: bool = True) -> PushScene:
    """Add plant + SceneGraph, table, object, pushers + drive servos and (optionally) the camera.

    Calls ``plant.Finalize()``. The servos' ``robot_state`` inputs and ``desired_state`` outputs
    are wired to the plant; their ``wheel_speeds`` inputs are left for the caller (an
    unconnected input must be fixed before simulating). ``pushers=False`` leaves the pushers
    out altogether (used for the target image).
    """
    plant, scene_graph = AddMultibodyPlant(
        config=plant_config(time_step=scenario.time_step), builder=builder
    )
    mu = per_geometry_friction(
        friction_table=scenario.object.friction_table,
        # The plant's real box-pusher friction (a fault may lower it below what the controller
        # plans with).
        friction_pusher=scenario.faults.pusher_friction or scenario.object.friction_pusher,
    )
    if scenario.robots == "dual_arm":
        return _add_dual_arm_scene(
            builder, scenario, plant, scene_graph, mu, camera=camera, arms=pushers
        )
    table = add_table(plant, friction=mu.table)
    obj = add_object(plant, scenario.object, friction=mu.object)
    models = []
    if pushers:
        models = [add_pusher(plant, scenario.pushers, i, friction=mu.pusher) for i in (0, 1)]
    plant.Finalize()
    if models:
        exclude_collisions(plant, scene_graph, [table], [m.body for m in models])

    servos, wheel_ports, velocity_ports = [], [], []
    for model in models:
        _check_joint_layout(plant, model)
        servo = builder.AddSystem(
            DifferentialDriveServo(
                wheel_radius=scenario.pushers.wheel_radius,
                axle_length=scenario.pushers.axle_length,
                max_wheel_speed=scenario.pushers.max_wheel_speed,
                time_step=scenario.time_step,
                saturation_error=model.gains.saturation_error(),
            )
        )
        servo.set_name(f"drive_servo_{('left', 'right')[model.index]}")
        builder.Connect(
            plant.get_state_output_port(model.model_instance),
            servo.GetInputPort("robot_state"),
        )
        builder.Connect(
            servo.GetOutputPort("desired_state"),
            plant.get_desired_state_input_port(model.model_instance),
        )
        servos.append(servo)
        wheel_ports.append(servo.GetInputPort("wheel_speeds"))
        velocity_ports.append(servo.GetOutputPort("body_velocity"))

    sensor = add_camera(builder, scene_graph, scenario.camera) if camera else None
    return PushScene(
        plant=plant,
        scene_graph=scene_graph,
        object_instance=obj.model_instance,
        object_body=obj.body,
        pusher_instances=tuple(m.model_instance for m in models),
        pusher_bodies=tuple(m.body for m in models),
        drive_servos=tuple(servos),
        wheel_speed_ports=tuple(wheel_ports),
        body_velocity_ports=tuple(velocity_ports),
        camera=sensor,
        footprint=obj.footprint,
        object_layout=obj.layout,
        pusher_layouts=tuple(m.layout for m in models),
    )


def _add_dual_arm_scene(builder, scenario, plant, scene_graph, mu, *, camera: bool, arms: bool):
    """The dual-arm variant of :func:`add_push_scene` (see :mod:`.dual_arm`): the 80 x 200 cm
    table, the object, the torso and the two arms; each arm's ``desired_state`` input is left
    for the caller."""
    from pushviz_drake.scene.dual_arm import (  # noqa: PLC0415
        add_dual_arm,
        filter_arm_collisions,
        home_positions,
        marker_height,
    )
    from pushviz_drake.scene.table import DUAL_ARM_TABLE_SIZE  # noqa: PLC0415

    add_table(plant, friction=mu.table, size=DUAL_ARM_TABLE_SIZE)
    obj = add_object(plant, scenario.object, friction=mu.object)
    model = None
    if arms:
        model = add_dual_arm(
            plant, scenario.arms, object_height=scenario.object.height, friction=mu.pusher
        )
    plant.Finalize()
    if model is not None:
        filter_arm_collisions(plant, scene_graph, model)
    sensor = add_camera(builder, scene_graph, scenario.camera) if camera else None
    arm_models = model.arms if model is not None else ()
    return PushScene(
        plant=plant,
        scene_graph=scene_graph,
        object_instance=obj.model_instance,
        object_body=obj.body,
        pusher_instances=tuple(a.model_instance for a in arm_models),
        pusher_bodies=tuple(a.tool for a in arm_models),
        camera=sensor,
        footprint=obj.footprint,
        object_layout=obj.layout,
        pusher_layouts=tuple(a.layout for a in arm_models),
        arm_instances=tuple(a.model_instance for a in arm_models),
        arm_homes=tuple(home_positions(scenario.arms, a.index) for a in arm_models),
        pusher_marker_height=marker_height(scenario.arms, scenario.object.height),
    )


def _check_joint_layout(plant, model) -> None:
    """The servo assumes q = [x, y, yaw] and actuators in that order: verify it."""
    names = [j.name() for j in model.joints]
    positions = [j.position_start() for j in model.joints]
    actuated = [plant.get_joint_actuator(i).joint().name()
                for i in plant.GetJointActuatorIndices(model.model_instance)]
    if positions != sorted(positions) or actuated != names:
        raise RuntimeError(
            f"pusher joint layout {names} at {positions}, actuators {actuated}: expected "
            "x, y, yaw in that order"
        )


def _pose_xy_yaw(pose: Pose2d) -> tuple[float, float, float]:
    return float(pose.x), float(pose.y), math.radians(float(pose.yaw_deg))


def set_initial_state(plant, plant_context, scenario: Scenario) -> None:
    """Object at ``object.initial_pose`` resting on the table (bottom at z = 0, at rest);
    pushers (if present) at ``pushers.left_start`` / ``right_start``, at rest; arms (``robots:
    dual_arm``) at their home positions."""
    x, y, yaw = _pose_xy_yaw(scenario.object.initial_pose)
    set_object_pose(plant, plant_context, x=x, y=y, yaw=yaw)
    if scenario.robots == "dual_arm":
        from pushviz_drake.scene.dual_arm import ARM_SIDES, home_positions  # noqa: PLC0415

        for index, side in enumerate(ARM_SIDES):
            if plant.HasModelInstanceNamed(f"arm_{side}"):
                instance = plant.GetModelInstanceByName(f"arm_{side}")
                plant.SetPositions(plant_context, instance, home_positions(scenario.arms, index))
                plant.SetVelocities(plant_context, instance, np.zeros(7))
        return
    for side, start in (("left", scenario.pushers.left_start),
                        ("right", scenario.pushers.right_start)):
        if not plant.HasModelInstanceNamed(f"pusher_{side}"):
            continue
        set_pusher_pose(plant, plant_context, side=side, pose=start)


def set_object_pose(plant, plant_context, *, x: float, y: float, yaw: float) -> None:
    """Place the object's frame O at (x, y, 0) with yaw (rad), at rest: resting on the table."""
    from pydrake.math import RigidTransform, RollPitchYaw  # noqa: PLC0415
    from pydrake.multibody.math import SpatialVelocity  # noqa: PLC0415

    body = plant.GetBodyByName("object")
    plant.SetFreeBodyPose(
        context=plant_context,
        body=body,
        X_JpJc=RigidTransform(rpy=RollPitchYaw(0.0, 0.0, yaw), p=[x, y, 0.0]),
    )
    plant.SetFreeBodySpatialVelocity(
        context=plant_context, body=body, V_JpJc=SpatialVelocity(w=np.zeros(3), v=np.zeros(3))
    )


def set_pusher_pose(plant, plant_context, *, side: str, pose: Pose2d) -> None:
    """Set pusher ``side`` ("left"/"right") to ``pose``, at rest."""
    instance = plant.GetModelInstanceByName(f"pusher_{side}")
    x, y, yaw = _pose_xy_yaw(pose)
    plant.SetPositions(plant_context, instance, [x, y, yaw])
    plant.SetVelocities(plant_context, instance, np.zeros(3))


def _wrap(angle: float) -> float:
    """Wrap to (-pi, pi]."""
    a = math.remainder(angle, 2.0 * math.pi)
    return math.pi if a == -math.pi else a


def planar_pose(X) -> tuple[float, float, float]:
    """(x, y, yaw) of a pydrake RigidTransform (yaw about +z, wrapped to (-pi, pi])."""
    R = X.rotation().matrix()
    return float(X.translation()[0]), float(X.translation()[1]), _wrap(
        math.atan2(R[1, 0], R[0, 0])
    )


def object_pose_2d(plant, plant_context) -> tuple[float, float, float]:
    """Ground truth (x, y, yaw) of the object (m, m, rad in (-pi, pi]). Evaluation only."""
    X_WO = plant.EvalBodyPoseInWorld(plant_context, plant.GetBodyByName("object"))
    return planar_pose(X_WO)


def pusher_poses_2d(plant, plant_context) -> tuple[tuple[float, float, float], ...]:
    """Ground truth ((x, y, yaw) left, (x, y, yaw) right) of the pushers. Evaluation only."""
    poses = []
    for side in ("left", "right"):
        body = plant.GetBodyByName(f"pusher_{side}")
        poses.append(planar_pose(plant.EvalBodyPoseInWorld(plant_context, body)))
    return tuple(poses)


def render_image(scenario: Scenario, *, object_pose: Pose2d, pushers: bool) -> np.ndarray:
    """One RGB frame (H, W, 3) uint8 of the scenario's camera, object at ``object_pose``.

    ``pushers=False`` leaves the pushers out of the scene (the target image); with
    ``pushers=True`` they stand at their start poses. Builds a small diagram, no simulation.
    """
    from pydrake.systems.framework import DiagramBuilder  # noqa: PLC0415

    builder = DiagramBuilder()
    scene = add_push_scene(builder, scenario, camera=True, pushers=pushers)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = scene.plant.GetMyMutableContextFromRoot(context)
    set_initial_state(scene.plant, plant_context, scenario)
    x, y, yaw = _pose_xy_yaw(object_pose)
    set_object_pose(scene.plant, plant_context, x=x, y=y, yaw=yaw)
    sensor_context = scene.camera.GetMyContextFromRoot(context)
    image = scene.camera.color_image_output_port().Eval(sensor_context)
    return np.array(image.data[:, :, :3], dtype=np.uint8, copy=True)
