"""The push scene: table, object, the robots, camera.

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
from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario import Pose2d, Scenario
from pushviz_drake.scene.camera import add_camera
from pushviz_drake.scene.contact import per_geometry_friction
from pushviz_drake.scene.object_model import add_object
from pushviz_drake.scene.table import add_table
from pushviz_drake.systems.probe import planar_pose


@dataclass
class PushScene:
    """Handles to what :func:`add_push_scene` built (pydrake objects typed loosely)."""

    plant: object
    scene_graph: object
    object_instance: object
    object_body: object
    table: object = None
    #: What the robot kind added (``RobotParts``); None without pushers.
    robots: object | None = None
    #: The world-fixed ``RgbdSensor`` (None with ``camera=False``).
    camera: object | None = None
    #: (N, 2) CCW object footprint in O (m).
    footprint: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    object_layout: MarkerLayout | None = None
    pusher_layouts: tuple = ()
    #: Height (m) of the pushers' markers above their body frames.
    pusher_marker_height: float = 0.0

    @property
    def pusher_bodies(self) -> tuple:
        """The bodies carrying the pushers' markers, in pusher order (empty without)."""
        return self.robots.bodies if self.robots is not None else ()

    @property
    def pusher_instances(self) -> tuple:
        """The pushers' model instances, in pusher order (empty without)."""
        return self.robots.instances if self.robots is not None else ()


def add_push_scene(builder, scenario: Scenario, *, camera: bool = True,
                   pushers: bool = True) -> PushScene:
    """Add plant + SceneGraph (``scenario.plant``), the robot kind's table, the object, the
    robots and (optionally) the camera; calls ``plant.Finalize()``.

    The robots' drivers are not added (see the robot kind's ``add_drivers``): their actuation
    inputs are left for the caller. ``pushers=False`` leaves the robots out altogether (used
    for the target image).
    """
    kind = robot_kind(scenario)
    plant, scene_graph = AddMultibodyPlant(config=scenario.plant, builder=builder)
    mu = per_geometry_friction(
        friction_table=scenario.object.friction_table,
        # The plant's real box-pusher friction (a fault may lower it below what the controller
        # plans with).
        friction_pusher=scenario.faults.pusher_friction or scenario.object.friction_pusher,
    )
    table = add_table(plant, friction=mu.table, size=kind.table_size)
    obj = add_object(plant, scenario.object, friction=mu.object)
    robots = kind.add_to_plant(plant, scenario, friction=mu.pusher) if pushers else None
    plant.Finalize()
    if robots is not None:
        kind.finalize(plant, scene_graph, robots, table=table)
    sensor = add_camera(builder, scene_graph, scenario.camera) if camera else None
    return PushScene(
        plant=plant,
        scene_graph=scene_graph,
        object_instance=obj.model_instance,
        object_body=obj.body,
        table=table,
        robots=robots,
        camera=sensor,
        footprint=obj.footprint,
        object_layout=obj.layout,
        pusher_layouts=kind.pusher_layouts(scenario) if pushers else (),
        pusher_marker_height=kind.pusher_marker_height(scenario),
    )


def _pose_xy_yaw(pose: Pose2d) -> tuple[float, float, float]:
    return float(pose.x), float(pose.y), math.radians(float(pose.yaw_deg))


def set_initial_state(plant, plant_context, scenario: Scenario) -> None:
    """Object at ``object.initial_pose`` resting on the table (bottom at z = 0, at rest); the
    robots (if present) at their start, at rest (the robot kind's ``set_initial_state``)."""
    x, y, yaw = _pose_xy_yaw(scenario.object.initial_pose)
    set_object_pose(plant, plant_context, x=x, y=y, yaw=yaw)
    robot_kind(scenario).set_initial_state(plant, plant_context, scenario)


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
