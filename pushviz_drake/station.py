"""The station: everything on the ground-truth side of the uncalibrated boundary.

:func:`MakePushStation` builds one Diagram (as Drake's ``MakeHardwareStation`` does) holding
the MultibodyPlant and SceneGraph, the camera (rendered: the ``RgbdSensor`` and the image
faults; projected: the exact marker projection), the robots' drivers with their physical
faults, and a ground-truth probe. Its exported ports:

- ``camera.rgb_image`` (rendered mode, ``ImageRgba8U``) or ``camera.marker_corners``
  (projected mode: marker id -> (4, 2) pixel corners): what the controller may see;
- one command input per robot, named by the robot kind (``wheel_speeds_i``, ``tip_command_i``),
  and the kind's robot-internal feedback outputs (``arm_status_i``);
- ``ground_truth.planar_poses`` and the kind's ``evaluation.*`` outputs: for logs, plots and
  tests only; the controller never connects to them.

:func:`target_observation` is the station's camera looking at the target pose (or the PNG the
user gave): the task as the paper states it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from pushviz_drake.perception.images import TargetImageError, load_rgb
from pushviz_drake.robots import robot_kind
from pushviz_drake.robots.base import Drivers
from pushviz_drake.scenario import Scenario, ScenarioError
from pushviz_drake.scene.builder import PushScene, add_push_scene, render_image, set_initial_state
from pushviz_drake.scene.camera import pinhole_camera
from pushviz_drake.systems.probe import GroundTruthProbe


@dataclass
class PushStation:
    """The station Diagram and handles into it."""

    diagram: object
    scene: PushScene
    drivers: Drivers
    #: The exported camera output's name: ``camera.rgb_image`` or ``camera.marker_corners``.
    camera_port: str
    visualizer: object | None = None

    def set_initial_state(self, root_context, scenario: Scenario) -> None:
        """Pose the object and the robots at the scenario's start in ``root_context``."""
        plant = self.scene.plant
        set_initial_state(plant, plant.GetMyMutableContextFromRoot(root_context), scenario)


def camera_port_name(scenario: Scenario) -> str:
    """The station's camera output (and the controller's camera input) for the mode."""
    return "camera.rgb_image" if scenario.mode == "rendered" else "camera.marker_corners"


def MakePushStation(scenario: Scenario, *, meshcat=None) -> PushStation:  # noqa: N802
    """Build the station for ``scenario`` (``rendered`` or ``projected`` mode). ``meshcat``:
    a Meshcat instance to visualise into (the visualizer is part of the station). Raises
    ScenarioError for a start layout that cannot run (:func:`check_layout`)."""
    if scenario.mode not in ("rendered", "projected"):
        raise ValueError(f"mode: a station simulates rendered or projected mode, not "
                         f"{scenario.mode!r}")
    builder = DiagramBuilder()
    rendered = scenario.mode == "rendered"
    kind = robot_kind(scenario)
    scene = add_push_scene(builder, scenario, camera=rendered)
    check_layout(scenario, scene.footprint)
    plant = scene.plant
    name = camera_port_name(scenario)
    if rendered:
        frames = scene.camera.color_image_output_port()
        if scenario.faults.image_faults:
            image_faults = builder.AddSystem(_image_faults(scenario))
            builder.Connect(frames, image_faults.get_input_port())
            frames = image_faults.get_output_port()
        builder.ExportOutput(frames, name)
    else:
        from pushviz_drake.systems.projected_camera import ProjectedMarkerCamera  # noqa: PLC0415

        camera = builder.AddSystem(
            ProjectedMarkerCamera(
                period=1.0 / scenario.camera.rate_hz,
                camera=pinhole_camera(scenario),
                object_body_index=scene.object_body.index(),
                pusher_body_indices=tuple(b.index() for b in scene.pusher_bodies),
                object_height=scenario.object.height,
                pusher_height=scene.pusher_marker_height,
                object_layout=scene.object_layout,
                pusher_layouts=scene.pusher_layouts,
            )
        )
        camera.set_name("projected_camera")
        builder.Connect(plant.get_body_poses_output_port(), camera.GetInputPort("body_poses"))
        builder.ExportOutput(camera.GetOutputPort("marker_corners"), name)

    drivers = kind.add_drivers(builder, scene, scenario)
    for port_name, port in drivers.inputs.items():
        builder.ExportInput(port, port_name)
    for port_name, port in drivers.feedback.items():
        builder.ExportOutput(port, port_name)
    for port_name, port in drivers.evaluation.items():
        builder.ExportOutput(port, f"evaluation.{port_name}")

    probe = builder.AddSystem(
        GroundTruthProbe(
            object_body_index=scene.object_body.index(),
            pusher_body_indices=tuple(b.index() for b in scene.pusher_bodies),
        )
    )
    probe.set_name("ground_truth")
    builder.Connect(plant.get_body_poses_output_port(), probe.GetInputPort("body_poses"))
    builder.ExportOutput(probe.GetOutputPort("planar_poses"), "ground_truth.planar_poses")

    visualizer = None
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams  # noqa: PLC0415

        visualizer = MeshcatVisualizer.AddToBuilder(
            builder=builder,
            scene_graph=scene.scene_graph,
            meshcat=meshcat,
            params=MeshcatVisualizerParams(publish_period=1.0 / 30.0),
        )
    diagram = builder.Build()
    diagram.set_name("station")
    return PushStation(diagram=diagram, scene=scene, drivers=drivers, camera_port=name,
                       visualizer=visualizer)


def check_layout(scenario: Scenario, footprint: np.ndarray, camera=None) -> None:
    """Reject start layouts the system cannot run: raises ScenarioError naming the field.

    The object (initial and target pose) must be fully in the camera's image, and the robot
    kind's start checks must pass (:meth:`~pushviz_drake.robots.base.RobotKind.check_start`).
    ``camera``: the scenario's :func:`pinhole_camera`, when the caller has it already.
    """
    o = scenario.object
    camera = pinhole_camera(scenario) if camera is None else camera
    require_in_view(scenario, footprint, "object.initial_pose", camera)
    if not o.target_image:
        require_in_view(scenario, footprint, "object.target_pose", camera)
    robot_kind(scenario).check_start(scenario, footprint, camera)


def require_in_view(
    scenario: Scenario, footprint: np.ndarray, field_name: str, camera=None
) -> None:
    """Raise ScenarioError naming ``field_name`` (``object.initial_pose`` or
    ``object.target_pose``) unless the object's top face at that pose is entirely inside the
    camera's image (``camera``: the scenario's :func:`pinhole_camera`, built when None)."""
    from pushviz_drake.core.unicycle import pose_matrix  # noqa: PLC0415

    o = scenario.object
    pose = getattr(o, field_name.removeprefix("object."))
    X = pose_matrix((pose.x, pose.y, math.radians(pose.yaw_deg)))
    points = (X[:2, :2] @ np.asarray(footprint, dtype=float).T).T + X[:2, 2]
    points = np.column_stack([points, np.full(len(points), o.height)])
    camera = pinhole_camera(scenario) if camera is None else camera
    if not np.all(camera.in_view(points)):
        raise ScenarioError(f"{field_name}: not entirely inside the camera's image")


def target_observation(scenario: Scenario):
    """What the camera shows of the task: the RGB target image (``object.target_image`` when
    given, which must have the camera's size; else rendered from ``object.target_pose`` with
    the robots out of the scene) in rendered mode or with a given PNG, and in projected mode
    the marker corners of the object at the target pose."""
    if scenario.object.target_image:
        image = load_rgb(scenario.object.target_image)
        c = scenario.camera
        if image.shape[:2] != (c.height, c.width):
            raise TargetImageError(
                f"object.target_image: {scenario.object.target_image} is "
                f"{image.shape[1]} x {image.shape[0]} px, the camera's images are "
                f"{c.width} x {c.height} px"
            )
        return image
    if scenario.mode == "rendered":
        return render_image(scenario, object_pose=scenario.object.target_pose, pushers=False)
    from pushviz_drake.perception.projected import project_corners  # noqa: PLC0415
    from pushviz_drake.scene.object_model import object_layout  # noqa: PLC0415

    pose = scenario.object.target_pose
    return project_corners(
        pinhole_camera(scenario),
        object_pose_W=(pose.x, pose.y, math.radians(pose.yaw_deg)),
        object_height=scenario.object.height,
        object_layout=object_layout(scenario.object),
    )


def table_outline_px(scenario: Scenario) -> list[list[float]]:
    """The table top as the camera shows it, at the height of the object's top face (the
    plane the controller's homographies map): its four corners in pixels (u, v), what a user
    clicking the table's corners in the image would give ``controller.workspace_px``. The
    station hands it to the controller like the target image; the controller clips it to the
    image. Corners behind the camera are pulled in along the table's edges until in front."""
    from pushviz_drake.robots import robot_kind  # noqa: PLC0415

    lx, ly, _ = robot_kind(scenario).table_size
    camera = pinhole_camera(scenario)
    h = scenario.object.height
    corners = []
    for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        for shrink in np.linspace(1.0, 0.05, 20):
            uv = camera.project(np.array([sx * lx / 2 * shrink, sy * ly / 2, h]))
            if np.all(np.isfinite(uv)) and camera.points_in_camera(
                    np.array([sx * lx / 2 * shrink, sy * ly / 2, h]))[2] > 0.05:
                corners.append([float(uv[0]), float(uv[1])])
                break
    return corners


def initial_image(scenario: Scenario) -> np.ndarray:
    """The camera's first image: object at its initial pose, robots at their starts."""
    return render_image(scenario, object_pose=scenario.object.initial_pose, pushers=True)


def _image_faults(scenario: Scenario):
    from pushviz_drake.perception.faults import Occluder  # noqa: PLC0415
    from pushviz_drake.systems.faults import ImageFaults  # noqa: PLC0415

    f = scenario.faults
    system = ImageFaults(period=1.0 / scenario.camera.rate_hz, seed=scenario.random_seed,
                         brightness=f.brightness, blur_px=f.blur_px, noise=f.image_noise,
                         occluder=Occluder.from_faults(f))
    system.set_name("image_faults")
    return system
