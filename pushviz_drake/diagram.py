"""The whole system for a Scenario: the station and the controller, wired, with loggers.

``build_diagram`` wires::

    station (plant, camera, drivers, faults) --camera.rgb_image / camera.marker_corners-->
        controller (features -> selector -> servo -> adapter) --robot commands--> station

by port name (the robot kind names the command and feedback ports), and logs the
controller's and adapter's telemetry and the ground truth once per frame, and the robot kind's
evaluation outputs every plant step. With ``on_frame`` (rendered mode), a
:class:`~pushviz_drake.systems.frame_recorder.CameraFrameRecorder` beside the controller hands
on each camera frame the controller reads. ``pushviz_drake.run.run_scenario`` simulates it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from pushviz_drake.controller import MakePushController, PushController, target_features
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario import Scenario
from pushviz_drake.station import (
    MakePushStation,
    PushStation,
    table_outline_px,
    target_observation,
)


@dataclass
class BuiltDiagram:
    """The diagram, its two halves and the loggers."""

    diagram: object
    station: PushStation
    controller: PushController
    target_features: ImageFeatures
    #: The target RGB image (None in projected mode without a target PNG).
    target_image: np.ndarray | None
    loggers: dict
    #: The CameraFrameRecorder (None without ``on_frame``).
    frame_recorder: object | None = None


def build_diagram(scenario: Scenario, *, meshcat=None, on_frame=None) -> BuiltDiagram:
    """Build the station and the controller for ``scenario`` and connect them. ``meshcat``:
    a Meshcat instance to visualise into, or None for a headless run. ``on_frame(t, rgb)``:
    called with each camera frame the controller reads (rendered mode only; ValueError
    otherwise). Raises ScenarioError for a start layout that cannot run and TargetImageError
    for a target image without the object."""
    if on_frame is not None and scenario.mode != "rendered":
        raise ValueError(f"on_frame: {scenario.mode} mode renders no camera images")
    kind = robot_kind(scenario)
    builder = DiagramBuilder()
    station = MakePushStation(scenario, meshcat=meshcat)
    observation = target_observation(scenario)
    target = target_features(scenario, observation)
    # The usable region: the scenario's polygon, else the table's outline in the image.
    workspace = scenario.controller.workspace_px or table_outline_px(scenario)
    controller = MakePushController(scenario, target=target, workspace_px=workspace)
    builder.AddSystem(station.diagram)
    builder.AddSystem(controller.diagram)
    builder.Connect(
        station.diagram.GetOutputPort(station.camera_port),
        controller.diagram.GetInputPort(station.camera_port),
    )
    for name in kind.command_ports:
        builder.Connect(controller.diagram.GetOutputPort(name),
                        station.diagram.GetInputPort(name))
    for name in kind.feedback_ports:
        builder.Connect(station.diagram.GetOutputPort(name),
                        controller.diagram.GetInputPort(name))
    period = 1.0 / scenario.camera.rate_hz
    loggers = {
        "ground_truth": LogVectorOutput(
            station.diagram.GetOutputPort("ground_truth.planar_poses"), builder, period
        ),
        "controller": LogVectorOutput(
            controller.diagram.GetOutputPort("controller_telemetry"), builder, period
        ),
        "adapter": LogVectorOutput(
            controller.diagram.GetOutputPort("adapter_telemetry"), builder, period
        ),
    }
    for name in station.drivers.evaluation:
        loggers[name] = LogVectorOutput(
            station.diagram.GetOutputPort(f"evaluation.{name}"), builder,
            scenario.plant.time_step,
        )
    recorder = None
    if on_frame is not None:
        from pushviz_drake.systems.frame_recorder import CameraFrameRecorder  # noqa: PLC0415

        recorder = builder.AddSystem(CameraFrameRecorder(period=period, on_frame=on_frame))
        recorder.set_name("frame_recorder")
        builder.Connect(station.diagram.GetOutputPort(station.camera_port),
                        recorder.get_input_port())
    diagram = builder.Build()
    diagram.set_name(f"pushviz_{scenario.robots}_{scenario.mode}")
    return BuiltDiagram(
        diagram=diagram,
        station=station,
        controller=controller,
        target_features=target,
        target_image=observation if isinstance(observation, np.ndarray) else None,
        loggers=loggers,
        frame_recorder=recorder,
    )
