"""The whole system from a Scenario: plant, camera, feature source, controller side, loggers.

``build_diagram`` wires::

    plant/SceneGraph -> RgbdSensor -> CameraFeatureExtractor      (mode: rendered)
    plant body poses  -> ProjectedFeatureSource                    (mode: projected)
    features -> DirectionAndPointSelector -> VisualServoController -> KheperaPusherAdapter
             -> DifferentialDriveServo (plant side) -> plant

and logs the controller's and adapter's telemetry and the ground truth once per frame.
``run_scenario`` simulates it and returns a :class:`RunResult`.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import LogVectorOutput

from pushviz_drake.core.approach import Phase
from pushviz_drake.core.camera_model import PinholeCamera
from pushviz_drake.core.control_law import Gains
from pushviz_drake.perception.extract import MarkerDetector, extract_features
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.scenario import Scenario, ScenarioError, pushing_mu
from pushviz_drake.scene.builder import PushScene, add_push_scene, render_image, set_initial_state
from pushviz_drake.scene.camera import camera_pose, intrinsics
from pushviz_drake.systems.controller import (
    CONTROLLER_TELEMETRY,
    DirectionAndPointSelector,
    VisualServoController,
)
from pushviz_drake.systems.features import CameraFeatureExtractor, ProjectedFeatureSource
from pushviz_drake.systems.khepera import (
    KHEPERA_TELEMETRY,
    KheperaAdapterParams,
    KheperaPusherAdapter,
)
from pushviz_drake.systems.probe import ArmContactProbe, GroundTruthProbe

#: Simulated time the run goes on after the servo has converged or the robots were halted
#: (robots stopped, settling; the logs show them at rest).
SETTLE_TIME = 1.0


class TargetImageError(ValueError):
    """The target image (rendered or given) has no detectable object."""


def pinhole_camera(scenario: Scenario) -> PinholeCamera:
    """The scenario's camera as a pure-NumPy pinhole (projected mode and evaluation only)."""
    fx, fy, cx, cy = intrinsics(scenario.camera)
    return PinholeCamera(
        width=scenario.camera.width,
        height=scenario.camera.height,
        fx=fx,
        fy=fy,
        cx=cx,
        cy=cy,
        X_WC=camera_pose(scenario.camera).GetAsMatrix4(),
    )


def load_rgb(path: str | Path) -> np.ndarray:
    """An RGB uint8 image from a PNG/JPEG file. Raises TargetImageError (naming
    ``object.target_image``) when the file cannot be read or decoded."""
    import cv2  # noqa: PLC0415

    try:
        data = np.fromfile(str(path), dtype=np.uint8)
    except OSError as e:
        raise TargetImageError(f"object.target_image: cannot read {path} ({e.strerror})") from None
    # imdecode, unlike imread, fails without printing an OpenCV warning.
    bgr = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    if bgr is None:
        raise TargetImageError(f"object.target_image: {path} is not a readable image file")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def target_image(scenario: Scenario) -> np.ndarray:
    """The task as the paper defines it: an image of the object at its target pose.

    Read from ``object.target_image`` when given (it must have the camera's width and height),
    else rendered from ``object.target_pose`` with the pushers out of the scene.
    """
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
    return render_image(scenario, object_pose=scenario.object.target_pose, pushers=False)


def initial_image(scenario: Scenario) -> np.ndarray:
    """The camera's first image: object at its initial pose, pushers at their starts."""
    return render_image(scenario, object_pose=scenario.object.initial_pose, pushers=True)


def target_features(
    scenario: Scenario, scene: PushScene
) -> tuple[ImageFeatures, np.ndarray | None]:
    """Target features through the same code as the run's features, and the target image.

    Rendered mode (or any mode with a target PNG): the image goes through the extractor.
    Projected mode without a PNG: the exact projection of the object at the target pose.
    """
    layouts = dict(
        object_layout=scene.object_layout,
        footprint=scene.footprint,
        pusher_layouts=scene.pusher_layouts,
    )
    if scenario.mode == "rendered" or scenario.object.target_image:
        image = target_image(scenario)
        features = extract_features(image, detector=MarkerDetector(), **layouts)
    else:
        from pushviz_drake.perception.projected import projected_features  # noqa: PLC0415

        pose = scenario.object.target_pose
        image = None
        # The target scene has no pushers (as the rendered target image).
        features = projected_features(
            pinhole_camera(scenario),
            object_pose_W=(pose.x, pose.y, math.radians(pose.yaw_deg)),
            object_height=scenario.object.height,
            object_layout=scene.object_layout,
            footprint=scene.footprint,
        )
    if not features.valid:
        if scenario.object.target_image:
            raise TargetImageError(
                f"object.target_image: no object detected in {scenario.object.target_image} "
                "(its top-face markers must be visible)"
            )
        raise TargetImageError(
            "object.target_pose: no object detected in the rendered target image (are its "
            "markers in view?)"
        )
    return features, image


@dataclass
class BuiltDiagram:
    """The diagram and handles to its parts."""

    diagram: object
    scene: PushScene
    feature_source: object
    selector: DirectionAndPointSelector
    controller: VisualServoController
    adapter: KheperaPusherAdapter  # or ArmPusherAdapter (robots: dual_arm)
    target_features: ImageFeatures
    target_image: np.ndarray | None
    loggers: dict
    visualizer: object | None = None
    #: robots: dual_arm: the arms' differential IK systems (left, right).
    arm_iks: tuple = ()


def check_layout(scenario: Scenario, footprint: np.ndarray) -> None:
    """Reject start layouts the system cannot run: raises ScenarioError naming the field.

    The object (initial and target pose) and each robot's start must be fully in the camera's
    image, and no robot may start overlapping the object (with 1 cm to spare).
    """
    from pushviz_drake.core.approach import edge_distances, point_in_polygon  # noqa: PLC0415
    from pushviz_drake.core.kinematic_loop import pose_matrix  # noqa: PLC0415

    camera = pinhole_camera(scenario)
    o, p = scenario.object, scenario.pushers

    def world(pose, points):
        X = pose_matrix((pose.x, pose.y, math.radians(pose.yaw_deg)))
        return (X[:2, :2] @ np.asarray(points, dtype=float).T).T + X[:2, 2]

    def require_in_view(field_name, points_xy, z):
        points = np.column_stack([points_xy, np.full(len(points_xy), z)])
        if not np.all(camera.in_view(points)):
            raise ScenarioError(f"{field_name}: not entirely inside the camera's image")

    require_in_view("object.initial_pose", world(o.initial_pose, footprint), o.height)
    if not o.target_image:
        require_in_view("object.target_pose", world(o.target_pose, footprint), o.height)
    if scenario.robots == "dual_arm":
        return  # the arms start at their home pose, above the table
    ring = p.radius * np.array(
        [[math.cos(a), math.sin(a)] for a in np.linspace(0, 2 * math.pi, 12, endpoint=False)]
    )
    X_WO = pose_matrix((o.initial_pose.x, o.initial_pose.y, math.radians(o.initial_pose.yaw_deg)))
    X_OW = np.linalg.inv(X_WO)
    for name in ("left_start", "right_start"):
        start = getattr(p, name)
        require_in_view(f"pushers.{name}", ring + (start.x, start.y), p.height)
        local = (X_OW @ np.array([start.x, start.y, 1.0]))[:2]
        gap = float(edge_distances(footprint, local).min())
        if point_in_polygon(local, footprint) or gap < p.radius + 0.01:
            raise ScenarioError(f"pushers.{name}: overlaps the object at its initial pose")


def selection_settings(scenario: Scenario) -> dict:
    """The keyword arguments of ``select_task`` (and of the DirectionAndPointSelector) from
    the scenario's controller and pusher settings: gains, mu, delta_gamma, margin, directions,
    pusher_radius."""
    k = scenario.controller
    return dict(
        gains=Gains(k_rho=k.k_rho, k_alpha=k.k_alpha, k_phi=k.k_phi),
        mu=pushing_mu(scenario),
        delta_gamma=math.radians(k.delta_gamma_deg),
        margin=math.radians(k.direction_margin_deg),
        directions=k.directions,
        pusher_radius=(
            scenario.arms.tip_radius if scenario.robots == "dual_arm" else scenario.pushers.radius
        ),
    )


def controller_side(
    scenario: Scenario, *, target: ImageFeatures, footprint: np.ndarray
) -> tuple[DirectionAndPointSelector, VisualServoController, KheperaPusherAdapter]:
    """The scenario's selector, servo and Khepera adapter, configured from its controller
    and pusher settings (unconnected). ``target``: the target image's features;
    ``footprint``: the object's footprint in its own frame (m)."""
    k = scenario.controller
    period = 1.0 / scenario.camera.rate_hz
    settings = selection_settings(scenario)
    gains = settings["gains"]
    arms = scenario.robots == "dual_arm"
    selector = DirectionAndPointSelector(
        period=period, target_features=target, footprint=footprint, **settings
    )
    servo = VisualServoController(
        period=period,
        target_features=target,
        gains=gains,
        speed_scale=k.speed_scale,
        max_speed=k.max_speed,
        rho_tolerance=k.rho_tolerance_px,
        phi_tolerance=math.radians(k.phi_tolerance_deg),
        terminal_radius=k.terminal_radius_px,
    )
    if arms:
        return selector, servo, arm_adapter(scenario, footprint=footprint)
    adapter = KheperaPusherAdapter(
        params=KheperaAdapterParams.from_scenario(scenario), footprint=footprint
    )
    return selector, servo, adapter


def arm_adapter(scenario: Scenario, *, footprint: np.ndarray):
    """The ArmPusherAdapter for ``robots: dual_arm``, from the controller and arms settings."""
    from pushviz_drake.systems.arm import ArmAdapterParams, ArmPusherAdapter  # noqa: PLC0415

    return ArmPusherAdapter(params=ArmAdapterParams.from_scenario(scenario), footprint=footprint)


def add_arm_iks(builder, scenario: Scenario, scene: PushScene, adapter) -> tuple:
    """One ArmDifferentialIK per arm (the robot's own kinematics and joint state), wired
    between the adapter's tip commands and the plant's desired-state inputs."""
    from pushviz_drake.scene.dual_arm import ARM_SIDES, arm_kinematics_plant  # noqa: PLC0415
    from pushviz_drake.systems.arm_ik import ArmDifferentialIK  # noqa: PLC0415

    plant = scene.plant
    iks = []
    for i, instance in enumerate(scene.arm_instances):
        model, frame = arm_kinematics_plant(scenario.arms, object_height=scenario.object.height)
        ik = builder.AddSystem(
            ArmDifferentialIK(
                plant=model,
                tool_frame=frame,
                home=scene.arm_homes[i],
                base_height=scenario.arms.mount_z,
                period=1.0 / scenario.arms.ik_rate_hz,
                name=f"arm {ARM_SIDES[i]}",
            )
        )
        ik.set_name(f"arm_ik_{ARM_SIDES[i]}")
        builder.Connect(plant.get_state_output_port(instance), ik.GetInputPort("arm_state"))
        builder.Connect(
            ik.GetOutputPort("desired_state"), plant.get_desired_state_input_port(instance)
        )
        builder.Connect(adapter.GetOutputPort(f"tip_command_{i}"), ik.GetInputPort("tip_command"))
        builder.Connect(ik.GetOutputPort("status"), adapter.GetInputPort(f"arm_status_{i}"))
        iks.append(ik)
    return tuple(iks)


def build_diagram(scenario: Scenario, *, meshcat=None) -> BuiltDiagram:
    """Build the full diagram for ``scenario`` (Khepera pushers). ``meshcat``: a Meshcat
    instance to visualise into, or None for a headless run. Raises ScenarioError for a start
    layout that cannot run (see :func:`check_layout`)."""
    builder = DiagramBuilder()
    rendered = scenario.mode == "rendered"
    scene = add_push_scene(builder, scenario, camera=rendered)
    check_layout(scenario, scene.footprint)
    plant = scene.plant
    period = 1.0 / scenario.camera.rate_hz
    target, image = target_features(scenario, scene)

    if rendered:
        source = builder.AddSystem(
            CameraFeatureExtractor(
                period=period,
                object_layout=scene.object_layout,
                footprint=scene.footprint,
                pusher_layouts=scene.pusher_layouts,
            )
        )
        frames = scene.camera.color_image_output_port()
        if scenario.faults.image_faults:
            image_faults = builder.AddSystem(_image_faults(scenario))
            builder.Connect(frames, image_faults.get_input_port())
            frames = image_faults.get_output_port()
        builder.Connect(frames, source.GetInputPort("color_image"))
    else:
        source = builder.AddSystem(
            ProjectedFeatureSource(
                period=period,
                camera=pinhole_camera(scenario),
                object_body_index=scene.object_body.index(),
                pusher_body_indices=tuple(b.index() for b in scene.pusher_bodies),
                object_height=scenario.object.height,
                pusher_height=(
                    scenario.pushers.height
                    if scene.pusher_marker_height is None
                    else scene.pusher_marker_height
                ),
                object_layout=scene.object_layout,
                footprint=scene.footprint,
                pusher_layouts=scene.pusher_layouts,
            )
        )
        builder.Connect(plant.get_body_poses_output_port(), source.GetInputPort("body_poses"))
    source.set_name("feature_source")

    selector, controller, adapter = (
        builder.AddSystem(system)
        for system in controller_side(scenario, target=target, footprint=scene.footprint)
    )
    features = source.GetOutputPort("features")
    f = scenario.faults
    if f.feature_faults or (f.occluder_width_px > 0 and not rendered):
        feature_faults = builder.AddSystem(_feature_faults(scenario, scene, rendered))
        builder.Connect(features, feature_faults.get_input_port())
        features = feature_faults.get_output_port()
    builder.Connect(features, selector.GetInputPort("features"))
    builder.Connect(features, controller.GetInputPort("features"))
    builder.Connect(selector.GetOutputPort("selection"), controller.GetInputPort("selection"))
    builder.Connect(features, adapter.GetInputPort("features"))
    builder.Connect(selector.GetOutputPort("selection"), adapter.GetInputPort("selection"))
    builder.Connect(controller.GetOutputPort("servo"), adapter.GetInputPort("servo"))
    builder.Connect(adapter.GetOutputPort("reselect"), selector.GetInputPort("reselect"))
    if scene.wheel_speed_ports:  # Khepera: wheel commands, through the wheel faults if any
        wheels = [adapter.GetOutputPort(f"wheel_speeds_{i}") for i in (0, 1)]
        if f.contact_loss_robot >= 0 and f.contact_loss_duration > 0:
            from pushviz_drake.systems.faults import WheelFaults  # noqa: PLC0415

            wheel_faults = builder.AddSystem(WheelFaults(
                robot=f.contact_loss_robot, start=f.contact_loss_start,
                duration=f.contact_loss_duration, speed=f.contact_loss_speed,
                wheel_radius=scenario.pushers.wheel_radius,
            ))
            for i in (0, 1):
                builder.Connect(wheels[i], wheel_faults.GetInputPort(f"wheel_speeds_in_{i}"))
            wheels = [wheel_faults.GetOutputPort(f"wheel_speeds_{i}") for i in (0, 1)]
        for port, command in zip(scene.wheel_speed_ports, wheels, strict=True):
            builder.Connect(command, port)
    arm_iks = add_arm_iks(builder, scenario, scene, adapter) if scene.arm_instances else ()

    probe = builder.AddSystem(
        GroundTruthProbe(
            object_body_index=scene.object_body.index(),
            pusher_body_indices=tuple(b.index() for b in scene.pusher_bodies),
        )
    )
    builder.Connect(plant.get_body_poses_output_port(), probe.GetInputPort("body_poses"))
    loggers = {
        "ground_truth": LogVectorOutput(probe.GetOutputPort("planar_poses"), builder, period),
        "controller": LogVectorOutput(controller.GetOutputPort("telemetry"), builder, period),
        "adapter": LogVectorOutput(adapter.GetOutputPort("telemetry"), builder, period),
    }
    if arm_iks:
        from pushviz_drake.scene.dual_arm import geometry_categories  # noqa: PLC0415

        contacts = builder.AddSystem(
            ArmContactProbe(categories=geometry_categories(plant, scene.scene_graph))
        )
        builder.Connect(
            plant.get_contact_results_output_port(), contacts.GetInputPort("contact_results")
        )
        loggers["arm_contacts"] = LogVectorOutput(
            contacts.GetOutputPort("contacts"), builder, scenario.time_step
        )
        for i, instance in enumerate(scene.arm_instances):
            loggers[f"arm_state_{i}"] = LogVectorOutput(
                plant.get_state_output_port(instance), builder, scenario.time_step
            )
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
    diagram.set_name(f"pushviz_{scenario.robots}_{scenario.mode}")
    return BuiltDiagram(
        diagram=diagram,
        scene=scene,
        feature_source=source,
        selector=selector,
        controller=controller,
        adapter=adapter,
        target_features=target,
        target_image=image,
        loggers=loggers,
        visualizer=visualizer,
        arm_iks=arm_iks,
    )


def _occluder(scenario: Scenario):
    from pushviz_drake.perception.faults import Occluder  # noqa: PLC0415

    f = scenario.faults
    return Occluder(width_px=f.occluder_width_px, start_px=f.occluder_start_px,
                    speed_px_s=f.occluder_speed_px_s, start_time=f.occluder_start_time)


def _image_faults(scenario: Scenario):
    from pushviz_drake.systems.faults import ImageFaults  # noqa: PLC0415

    f = scenario.faults
    system = ImageFaults(period=1.0 / scenario.camera.rate_hz, seed=scenario.random_seed,
                         brightness=f.brightness, blur_px=f.blur_px, noise=f.image_noise,
                         occluder=_occluder(scenario))
    system.set_name("image_faults")
    return system


def _feature_faults(scenario: Scenario, scene: PushScene, rendered: bool):
    """Frame and point faults; the occluder here only in projected mode (rendered: painted
    into the image by ImageFaults, so the extractor finds what is left)."""
    from pushviz_drake.perception.faults import Occluder  # noqa: PLC0415
    from pushviz_drake.systems.faults import FeatureFaults  # noqa: PLC0415

    f = scenario.faults
    system = FeatureFaults(
        period=1.0 / scenario.camera.rate_hz, seed=scenario.random_seed,
        object_layout=scene.object_layout, footprint=scene.footprint,
        pusher_layouts=scene.pusher_layouts, drop_rate=f.drop_rate, latency=f.latency,
        pixel_noise_px=f.pixel_noise_px,
        occluder=Occluder() if rendered else _occluder(scenario),
    )
    system.set_name("feature_faults")
    return system


@dataclass
class RunResult:
    """Everything a run produced. Arrays are sampled once per camera frame."""

    scenario: Scenario
    times: np.ndarray
    #: (N, 3) object (x, y, yaw) and (N, 2, 3) pushers, ground truth.
    object_poses: np.ndarray
    pusher_poses: np.ndarray
    #: (N, k) controller / adapter telemetry, columns as named.
    controller: np.ndarray
    adapter: np.ndarray
    controller_columns: tuple = CONTROLLER_TELEMETRY
    adapter_columns: tuple = KHEPERA_TELEMETRY
    #: Simulated and wall-clock time (s), and the number of camera frames processed.
    sim_time: float = 0.0
    wall_time: float = 0.0
    frames: int = 0
    #: Simulated time at which the servo reported convergence (None: never).
    converged_time: float | None = None
    #: How the run ended: "converged" (servo within tolerance), "stopped" (a stall with no
    #: re-selection left: robots halted) or "timeout" (the scenario's duration ran out).
    termination: str = "timeout"
    #: For "stopped": "stalled" or "lost sight" (see core.approach.STOP_REASONS); else "".
    stop_reason: str = ""
    selection_message: str = ""
    selection: object | None = None
    #: Number of selections made (1 + the re-selections after stalls).
    selections: int = 0
    target_image: np.ndarray | None = None
    #: (N, 2) object footprint in its own frame (m).
    footprint: np.ndarray | None = None
    metrics: dict = field(default_factory=dict)
    #: robots: dual_arm: (M, 3) forbidden arm contacts (``ARM_CONTACTS``) and (M, 2, 14) arm
    #: joint states [q, v], sampled every plant step; empty otherwise.
    arm_contacts: np.ndarray | None = None
    arm_states: np.ndarray | None = None

    def column(self, name: str) -> np.ndarray:
        """One telemetry column by name (controller first, then adapter)."""
        if name in self.controller_columns:
            return self.controller[:, self.controller_columns.index(name)]
        return self.adapter[:, self.adapter_columns.index(name)]


class _Progress:
    """A one-line progress report on stderr, at most every ``interval`` wall seconds."""

    def __init__(self, *, duration: float, enabled: bool, interval: float = 2.0):
        self._duration = duration
        self._enabled = enabled
        self._interval = interval
        self._start = time.perf_counter()
        self._last = -math.inf

    def __call__(self, t: float, phase: Phase, rho: float, phi: float) -> None:
        now = time.perf_counter()
        if not self._enabled or now - self._last < self._interval:
            return
        self._last = now
        print(
            f"\r  t = {t:6.1f} / {self._duration:.0f} s  {phase.name:<8} "
            f"rho = {rho:7.1f} px  phi = {math.degrees(phi):7.2f} deg  "
            f"wall {now - self._start:5.1f} s",
            end="",
            file=sys.stderr,
            flush=True,
        )

    def close(self) -> None:
        if self._enabled:
            print(file=sys.stderr)


def run_scenario(
    scenario: Scenario,
    *,
    meshcat=None,
    record: bool = False,
    progress: bool = False,
    before_simulation=None,
) -> RunResult:
    """Simulate ``scenario`` until convergence (+ ``SETTLE_TIME``) or ``duration``.

    ``meshcat``: visualise into it (``record=True`` also records for a replay). ``progress``:
    print a progress line on stderr. ``before_simulation``: called without arguments once the
    diagram is built (the layout and the target image have passed their checks), before the
    first step. Raises ScenarioError (layout) or TargetImageError (target image) before
    simulating anything. ``mode: kinematic`` scenarios go to
    :func:`pushviz_drake.kinematic_run.run_kinematic` (no diagram; ``meshcat`` unused).
    """
    from pushviz_drake.evaluation.metrics import run_metrics  # noqa: PLC0415

    if scenario.mode == "kinematic":
        from pushviz_drake.kinematic_run import run_kinematic  # noqa: PLC0415

        return run_kinematic(scenario, before_simulation=before_simulation)

    wall_start = time.perf_counter()
    built = build_diagram(scenario, meshcat=meshcat)
    if before_simulation is not None:
        before_simulation()
    diagram = built.diagram
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = built.scene.plant.GetMyMutableContextFromRoot(context)
    set_initial_state(built.scene.plant, plant_context, scenario)
    if meshcat is not None:
        from pushviz_drake.viz.meshcat import add_target_ghost  # noqa: PLC0415

        add_target_ghost(meshcat, scenario, built.scene.footprint)
        if record:
            built.visualizer.StartRecording(set_transforms_while_recording=True)

    adapter_context = built.adapter.GetMyContextFromRoot(context)
    controller = built.controller
    report = _Progress(duration=scenario.duration, enabled=progress)
    done_at: list[float] = []
    stopped_at: list[float] = []

    def monitor(root_context):
        t = root_context.get_time()
        phase = built.adapter.phase(adapter_context)
        if progress:
            row = controller.GetOutputPort("telemetry").Eval(
                controller.GetMyContextFromRoot(root_context)
            )
            report(t, phase, row[2], row[4])
        if phase == Phase.DONE:
            if not done_at:
                done_at.append(t)
            if t - done_at[0] >= SETTLE_TIME:
                return EventStatus.ReachedTermination(diagram, "converged")
        if phase == Phase.STOPPED:
            if not stopped_at:
                stopped_at.append(t)
            if t - stopped_at[0] >= SETTLE_TIME:
                return EventStatus.ReachedTermination(diagram, "stopped")
        return EventStatus.DidNothing()

    simulator.set_monitor(monitor)
    simulator.Initialize()
    simulator.AdvanceTo(scenario.duration)
    report.close()
    if meshcat is not None and record:
        built.visualizer.StopRecording()
        built.visualizer.PublishRecording()

    logs = {name: log.FindLog(context) for name, log in built.loggers.items()}
    truth = logs["ground_truth"].data().T
    selection_status = built.selector.GetOutputPort("selection").Eval(
        built.selector.GetMyContextFromRoot(context)
    )
    result = RunResult(
        scenario=scenario,
        times=logs["ground_truth"].sample_times(),
        object_poses=truth[:, 0:3],
        pusher_poses=truth[:, 3:].reshape(len(truth), -1, 3),
        controller=logs["controller"].data().T,
        adapter=logs["adapter"].data().T,
        adapter_columns=_adapter_columns(scenario),
        sim_time=context.get_time(),
        wall_time=time.perf_counter() - wall_start,
        frames=int(round(context.get_time() * scenario.camera.rate_hz)) + 1,
        converged_time=done_at[0] if done_at else None,
        termination="converged" if done_at else "stopped" if stopped_at else "timeout",
        stop_reason=built.adapter.stop_reason(adapter_context),
        selection_message=selection_status.message,
        selection=selection_status.selection,
        selections=selection_status.count,
        target_image=built.target_image,
        footprint=built.scene.footprint,
    )
    if "arm_contacts" in logs:
        result.arm_contacts = logs["arm_contacts"].data().T
        result.arm_states = np.stack(
            [logs[f"arm_state_{i}"].data().T for i in range(len(built.arm_iks))], axis=1
        )
    result.metrics = run_metrics(result)
    return result


def _adapter_columns(scenario: Scenario) -> tuple:
    if scenario.robots == "dual_arm":
        from pushviz_drake.systems.arm import ARM_TELEMETRY  # noqa: PLC0415

        return ARM_TELEMETRY
    return KHEPERA_TELEMETRY
