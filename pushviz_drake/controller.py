"""The controller: images in, robot commands out; nothing else.

:func:`MakePushController` builds one Diagram from the scenario's controller settings, the
object's own geometry (footprint and marker layout, in its own frame) and the robots' marker
layouts: the feature source (the OpenCV extractor on ``camera.rgb_image``, or the reader of
``camera.marker_corners``), the perception faults when the scenario asks for them (dropped
frames, latency, corner noise: they stand for the detector and the image pipeline, so they act
where those do, between the feature source and its users), the feature filter and latency
compensation when the scenario turns them on (``controller.feature_filter``,
``controller.latency_compensation``: :mod:`pushviz_drake.perception.feature_filter`, after the
faults, in front of every user of the features), the direction and pushing-point
selector (Secs. 4-5; with ``controller.planner: auto`` it also plans and sequences the legs,
:mod:`pushviz_drake.core.manoeuvre`), the visual servo (24)-(25), (42)-(44), and the robot
kind's pusher adapter. It has no access to ground truth, the camera's pose or intrinsics: its
only inputs are the camera port and the robots' own feedback (``arm_status_i``), so the
uncalibrated rule holds by construction. Exported ports:

- input ``camera.rgb_image`` or ``camera.marker_corners`` (as the station's output), and the
  robot kind's feedback inputs;
- outputs: the robot kind's command ports, ``controller_telemetry``
  (``CONTROLLER_TELEMETRY``), ``adapter_telemetry`` (the kind's columns) and ``selection``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from pushviz_drake.core.alpha_beta import AlphaBetaGains
from pushviz_drake.perception.extract import MarkerDetector, extract_features, features_from_corners
from pushviz_drake.perception.feature_filter import FeatureFilterParams
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.perception.images import TargetImageError
from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario import Scenario, without_ground_truth
from pushviz_drake.scene.object_model import footprint_vertices, object_layout
from pushviz_drake.systems.controller import (
    DirectionAndPointSelector,
    SelectorParams,
    ServoParams,
    VisualServoController,
)
from pushviz_drake.systems.feature_filter import FeatureFilter

#: The feature filter's gates: a residual beyond them (a marker found again far from its
#: track) restarts the track (px; rad for a pusher's heading).
FILTER_GATE_PX = 40.0
FILTER_ANGLE_GATE = 1.0


@dataclass
class PushController:
    """The controller Diagram and handles into it."""

    diagram: object
    feature_source: object
    selector: DirectionAndPointSelector
    servo: VisualServoController
    adapter: object
    target_features: ImageFeatures
    #: The FeatureFilter between the features and their users (None with both switches off).
    feature_filter: object = None


@dataclass(frozen=True)
class ObjectGeometry:
    """What the controller knows of the object and the robots: their own geometry."""

    footprint: np.ndarray
    object_layout: object
    pusher_layouts: tuple

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> ObjectGeometry:
        return cls(
            footprint=footprint_vertices(scenario.object),
            object_layout=object_layout(scenario.object),
            pusher_layouts=robot_kind(scenario).pusher_layouts(scenario),
        )


def target_features(scenario: Scenario, observation) -> ImageFeatures:
    """The target's features through the same code as the run's: the extractor for an RGB
    image, ``features_from_corners`` for marker corners (projected mode). Raises
    TargetImageError when no object is found."""
    geometry = ObjectGeometry.from_scenario(scenario)
    if isinstance(observation, np.ndarray):
        features = extract_features(
            observation,
            detector=MarkerDetector(),
            object_layout=geometry.object_layout,
            footprint=geometry.footprint,
            pusher_layouts=geometry.pusher_layouts,
        )
    else:  # the target scene has no robots
        features = features_from_corners(
            observation,
            object_layout=geometry.object_layout,
            footprint=geometry.footprint,
            pusher_layouts=(),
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
    return features


def MakePushController(  # noqa: N802
    scenario: Scenario, *, target: ImageFeatures, workspace_px=None
) -> PushController:
    """Build the controller for ``scenario`` steering towards ``target`` (the target image's
    features, :func:`target_features`). ``workspace_px``: the region of the image the object
    must stay in (pixel polygon; None: ``controller.workspace_px``, empty: the whole image),
    for the ``auto`` planner. Built from ``without_ground_truth(scenario)``: the poses and the
    camera model are NaN here."""
    scenario = without_ground_truth(scenario)
    if workspace_px is not None:
        scenario.controller.workspace_px = [list(map(float, p)) for p in workspace_px]
    kind = robot_kind(scenario)
    geometry = ObjectGeometry.from_scenario(scenario)
    builder = DiagramBuilder()
    period = 1.0 / scenario.camera.rate_hz
    if scenario.mode == "rendered":
        from pushviz_drake.systems.features import CameraFeatureExtractor  # noqa: PLC0415

        source = builder.AddSystem(CameraFeatureExtractor(
            period=period, object_layout=geometry.object_layout, footprint=geometry.footprint,
            pusher_layouts=geometry.pusher_layouts,
        ))
        builder.ExportInput(source.GetInputPort("color_image"), "camera.rgb_image")
    else:
        from pushviz_drake.systems.features import MarkerCornerReader  # noqa: PLC0415

        source = builder.AddSystem(MarkerCornerReader(
            object_layout=geometry.object_layout, footprint=geometry.footprint,
            pusher_layouts=geometry.pusher_layouts,
        ))
        builder.ExportInput(source.GetInputPort("marker_corners"), "camera.marker_corners")
    source.set_name("feature_source")
    features = source.GetOutputPort("features")
    faults = _perception_faults(scenario, geometry)
    if faults is not None:
        builder.AddSystem(faults)
        builder.Connect(features, faults.get_input_port())
        features = faults.get_output_port()
    adapter = builder.AddSystem(kind.make_adapter(scenario, footprint=geometry.footprint))
    adapter.set_name("adapter")
    features = AddFeatureFilter(builder, scenario, footprint=geometry.footprint,
                                features=features, adapter=adapter)

    selector = builder.AddSystem(DirectionAndPointSelector(
        params=SelectorParams.from_scenario(scenario, pusher_radius=kind.pusher_radius(scenario)),
        target_features=target, footprint=geometry.footprint,
    ))
    selector.set_name("selector")
    servo = builder.AddSystem(
        VisualServoController(params=ServoParams.from_scenario(scenario), target_features=target)
    )
    servo.set_name("servo")
    for system in (selector, servo, adapter):
        builder.Connect(features, system.GetInputPort("features"))
    builder.Connect(selector.GetOutputPort("selection"), servo.GetInputPort("selection"))
    builder.Connect(selector.GetOutputPort("selection"), adapter.GetInputPort("selection"))
    builder.Connect(servo.GetOutputPort("servo"), adapter.GetInputPort("servo"))
    builder.Connect(adapter.GetOutputPort("reselect"), selector.GetInputPort("reselect"))
    for name in kind.command_ports:
        builder.ExportOutput(adapter.GetOutputPort(name), name)
    for name in kind.feedback_ports:
        builder.ExportInput(adapter.GetInputPort(name), name)
    builder.ExportOutput(servo.GetOutputPort("telemetry"), "controller_telemetry")
    builder.ExportOutput(adapter.GetOutputPort("telemetry"), "adapter_telemetry")
    builder.ExportOutput(selector.GetOutputPort("selection"), "selection")
    diagram = builder.Build()
    diagram.set_name("controller")
    feature_filter = features.get_system()
    return PushController(diagram=diagram, feature_source=source, selector=selector,
                          servo=servo, adapter=adapter, target_features=target,
                          feature_filter=feature_filter
                          if isinstance(feature_filter, FeatureFilter) else None)


def AddFeatureFilter(builder, scenario: Scenario, *, footprint, features, adapter):  # noqa: N802
    """Add the feature filter (``controller.feature_filter``) and/or latency compensation
    (``controller.latency_compensation``) to ``builder``, fed by the ``features`` output
    port and, for compensation, by the ``adapter``'s unicycle commands (the Kheperas'
    ``pusher_commands``: those robots are carried forward by them); returns the output port
    the features' users read: the filter's, or ``features`` itself with both switches off.
    Compensation alone keeps the features as measured (alpha = beta = 1: the rate is the last
    finite difference) and predicts nothing through a missing frame (timeout 0)."""
    k = scenario.controller
    if not (k.feature_filter or k.latency_compensation):
        return features
    if k.feature_filter:
        gains, timeout = AlphaBetaGains(
            alpha=k.filter_alpha, beta=k.filter_beta, gate=FILTER_GATE_PX,
            angle_gate=FILTER_ANGLE_GATE,
        ), k.filter_timeout
    else:
        gains, timeout = AlphaBetaGains(alpha=1.0, beta=1.0), 0.0
    commands = (adapter.GetOutputPort("pusher_commands")
                if k.latency_compensation and adapter.HasOutputPort("pusher_commands") else None)
    period = 1.0 / scenario.camera.rate_hz
    system = builder.AddSystem(FeatureFilter(
        period=period, footprint=footprint,
        commands_model=None if commands is None else commands.Allocate().get_value(),
        params=FeatureFilterParams(gains=gains, timeout=timeout,
                                   compensate=k.latency_compensation, period=period),
    ))
    system.set_name("feature_filter")
    builder.Connect(features, system.GetInputPort("features"))
    if commands is not None:
        builder.Connect(commands, system.GetInputPort("pusher_commands"))
    return system.GetOutputPort("features")


def _perception_faults(scenario: Scenario, geometry: ObjectGeometry):
    """Dropped frames, latency and corner noise (both modes) and, in projected mode, the
    occluder hiding markers (rendered mode: the station paints it into the image, so the
    extractor finds what is left); None without them."""
    from pushviz_drake.perception.faults import Occluder  # noqa: PLC0415
    from pushviz_drake.systems.faults import FeatureFaults  # noqa: PLC0415

    f = scenario.faults
    rendered = scenario.mode == "rendered"
    if not (f.feature_faults or (f.occluder_width_px > 0 and not rendered)):
        return None
    system = FeatureFaults(
        period=1.0 / scenario.camera.rate_hz, seed=scenario.random_seed,
        object_layout=geometry.object_layout, footprint=geometry.footprint,
        pusher_layouts=geometry.pusher_layouts, drop_rate=f.drop_rate, latency=f.latency,
        pixel_noise_px=f.pixel_noise_px,
        occluder=Occluder() if rendered else Occluder.from_faults(f),
    )
    system.set_name("feature_faults")
    return system
