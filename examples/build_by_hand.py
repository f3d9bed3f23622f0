"""Compose the pushing diagram yourself: the station as one block, the controller system by system.

    python examples/build_by_hand.py [SCENARIO.yaml] [--mode rendered|projected]
                                     [--duration SECONDS]

The station (plant with hydroelastic contact, table, box, the robots and their drivers, the
camera) comes from ``MakePushStation``; every controller system is created from its typed
parameters (``from_scenario``) and connected here, by the same port names the station and
``build_diagram`` use, so this is the place to start when you want to swap one of them for
your own. With a scenario the CLI runs, this builds exactly the system ``pushviz run`` builds
(``tests/test_examples.py`` compares the two runs to the end); the perception faults of a
scenario's ``faults`` section are left out (``build_diagram`` adds them). The controller systems
get image features and the object's own geometry, never the camera model or a pose.

It prints, once per simulated second, the servo's image state, and at the end the true final
pose error (ground truth, from the station's ground-truth port, only for this report).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from pushviz_drake.controller import AddFeatureFilter, ObjectGeometry, target_features
from pushviz_drake.evaluation.metrics import pose_errors
from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario import without_ground_truth
from pushviz_drake.scenario_io import load_scenario
from pushviz_drake.station import MakePushStation, target_observation
from pushviz_drake.systems.controller import (
    CONTROLLER_TELEMETRY,
    DirectionAndPointSelector,
    SelectorParams,
    ServoParams,
    VisualServoController,
)
from pushviz_drake.systems.features import CameraFeatureExtractor, MarkerCornerReader

HERE = Path(__file__).resolve().parent


def build(scenario, *, log_period: float):
    """The diagram, the station, and loggers of the servo's telemetry and the ground truth
    (every ``log_period`` seconds)."""
    f = scenario.faults
    if f.feature_faults or f.occluder_width_px > 0:
        raise SystemExit("build_by_hand.py leaves the perception faults out: use build_diagram")
    builder = DiagramBuilder()
    station = MakePushStation(scenario)
    builder.AddSystem(station.diagram)
    # The task: the target image, through the same feature code as the live images.
    target = target_features(scenario, target_observation(scenario))

    # The controller side knows the object's and robots' own geometry, not the camera.
    seen = without_ground_truth(scenario)
    kind = robot_kind(seen)
    geometry = ObjectGeometry.from_scenario(seen)
    layouts = dict(object_layout=geometry.object_layout, footprint=geometry.footprint,
                   pusher_layouts=geometry.pusher_layouts)
    if seen.mode == "rendered":
        source = builder.AddSystem(
            CameraFeatureExtractor(period=1.0 / seen.camera.rate_hz, **layouts)
        )
        source_input = source.GetInputPort("color_image")
    else:  # projected: the station's exact marker corners, read by the same feature code
        source = builder.AddSystem(MarkerCornerReader(**layouts))
        source_input = source.GetInputPort("marker_corners")
    builder.Connect(station.diagram.GetOutputPort(station.camera_port), source_input)
    selector = builder.AddSystem(DirectionAndPointSelector(
        params=SelectorParams.from_scenario(seen, pusher_radius=kind.pusher_radius(seen)),
        target_features=target, footprint=geometry.footprint,
    ))
    servo = builder.AddSystem(
        VisualServoController(params=ServoParams.from_scenario(seen), target_features=target)
    )
    adapter = builder.AddSystem(kind.make_adapter(seen, footprint=geometry.footprint))

    # The feature filter and latency compensation (docs/feature_filter.md), as the scenario's
    # controller section asks: the features' users read its output.
    features = AddFeatureFilter(builder, seen, footprint=geometry.footprint,
                                features=source.GetOutputPort("features"), adapter=adapter)
    for system in (selector, servo, adapter):
        builder.Connect(features, system.GetInputPort("features"))
    builder.Connect(selector.GetOutputPort("selection"), servo.GetInputPort("selection"))
    builder.Connect(selector.GetOutputPort("selection"), adapter.GetInputPort("selection"))
    builder.Connect(servo.GetOutputPort("servo"), adapter.GetInputPort("servo"))
    # Stall recovery: the adapter asks the selector for a new direction after a stall.
    builder.Connect(adapter.GetOutputPort("reselect"), selector.GetInputPort("reselect"))
    # The robots: commands to the station's drivers, and (arms) their own IK status back.
    for name in kind.command_ports:
        builder.Connect(adapter.GetOutputPort(name), station.diagram.GetInputPort(name))
    for name in kind.feedback_ports:
        builder.Connect(station.diagram.GetOutputPort(name), adapter.GetInputPort(name))
    logs = {
        "servo": LogVectorOutput(servo.GetOutputPort("telemetry"), builder, log_period),
        "truth": LogVectorOutput(
            station.diagram.GetOutputPort("ground_truth.planar_poses"), builder, log_period
        ),
    }
    return builder.Build(), station, logs


def simulate(scenario, *, duration: float, log_period: float = 1.0):
    """Build and simulate for ``duration`` s; returns the servo's and the ground truth's logs
    (``VectorLog``s)."""
    diagram, station, logs = build(scenario, log_period=log_period)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    station.set_initial_state(context, scenario)
    simulator.AdvanceTo(duration)
    return {name: log.FindLog(context) for name, log in logs.items()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(HERE / "khepera_fig12.yaml"))
    parser.add_argument("--mode", choices=("rendered", "projected"), default=None,
                        help="override the scenario's mode")
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    if args.mode:
        scenario.mode = args.mode
    duration = args.duration if args.duration is not None else scenario.duration

    logs = simulate(scenario, duration=duration)
    servo = logs["servo"]
    columns = CONTROLLER_TELEMETRY
    for t, row in zip(servo.sample_times(), servo.data().T, strict=True):
        rho, phi = row[columns.index("rho_bar")], row[columns.index("phi_bar")]
        print(f"t = {t:5.1f} s  rho_bar = {rho:7.1f} px  phi_bar = {math.degrees(phi):6.2f} deg")
    final = logs["truth"].data()[:3, -1]
    t = scenario.object.target_pose
    position, yaw = pose_errors(final, (t.x, t.y, math.radians(t.yaw_deg)))
    print(f"final error: {position * 100:.1f} cm, {math.degrees(yaw):.2f} deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
