"""Compose the Khepera pushing diagram yourself, system by system, with a DiagramBuilder.

    python examples/build_by_hand.py [SCENARIO.yaml] [--duration SECONDS]

The scenario file only supplies the scene (object, robots, camera) and the gains; every
controller-side system is created and connected here, so this is the place to start when you
want to swap one of them for your own. The controller side (selector, servo, adapter) gets
image features and the object's own footprint, never the camera model or a pose.

It prints, once per simulated second, the servo's image state, and at the end the true final
pose error (ground truth, read from the plant only for this report).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from pushviz_drake.controller import target_features
from pushviz_drake.core.control_law import Gains
from pushviz_drake.evaluation.metrics import pose_errors
from pushviz_drake.scenario import pushing_mu
from pushviz_drake.scenario_io import load_scenario
from pushviz_drake.scene.builder import add_push_scene, object_pose_2d, set_initial_state
from pushviz_drake.systems.controller import (
    CONTROLLER_TELEMETRY,
    DirectionAndPointSelector,
    VisualServoController,
)
from pushviz_drake.systems.features import CameraFeatureExtractor
from pushviz_drake.systems.khepera import KheperaAdapterParams, KheperaPusherAdapter

HERE = Path(__file__).resolve().parent


def build(scenario):
    builder = DiagramBuilder()
    # Plant (hydroelastic), table, box, two drive-servoed Kheperas and the RgbdSensor.
    scene = add_push_scene(builder, scenario, camera=True)
    period = 1.0 / scenario.camera.rate_hz
    # The task: the target image, through the same extractor as the live images.
    target, _ = target_features(scenario, scene)

    layouts = dict(
        object_layout=scene.object_layout,
        footprint=scene.footprint,
        pusher_layouts=scene.pusher_layouts,
    )
    extractor = builder.AddSystem(CameraFeatureExtractor(period=period, **layouts))
    k = scenario.controller
    gains = Gains(k_rho=k.k_rho, k_alpha=k.k_alpha, k_phi=k.k_phi)
    selector = builder.AddSystem(
        DirectionAndPointSelector(
            period=period,
            target_features=target,
            footprint=scene.footprint,
            gains=gains,
            mu=pushing_mu(scenario),
            delta_gamma=math.radians(k.delta_gamma_deg),
            margin=math.radians(k.direction_margin_deg),
            directions=k.directions,
            pusher_radius=scenario.pushers.radius,
        )
    )
    servo = builder.AddSystem(
        VisualServoController(
            period=period,
            target_features=target,
            gains=gains,
            speed_scale=k.speed_scale,
            max_speed=k.max_speed,
            rho_tolerance=k.rho_tolerance_px,
            phi_tolerance=math.radians(k.phi_tolerance_deg),
        )
    )
    adapter = builder.AddSystem(
        KheperaPusherAdapter(
            params=KheperaAdapterParams.from_scenario(scenario), footprint=scene.footprint
        )
    )

    builder.Connect(scene.camera.color_image_output_port(), extractor.GetInputPort("color_image"))
    features = extractor.GetOutputPort("features")
    for system in (selector, servo, adapter):
        builder.Connect(features, system.GetInputPort("features"))
    builder.Connect(selector.GetOutputPort("selection"), servo.GetInputPort("selection"))
    builder.Connect(selector.GetOutputPort("selection"), adapter.GetInputPort("selection"))
    builder.Connect(servo.GetOutputPort("servo"), adapter.GetInputPort("servo"))
    # Stall recovery: the adapter asks the selector for a new direction after a stall.
    builder.Connect(adapter.GetOutputPort("reselect"), selector.GetInputPort("reselect"))
    for i, port in enumerate(scene.wheel_speed_ports):
        builder.Connect(adapter.GetOutputPort(f"wheel_speeds_{i}"), port)
    log = LogVectorOutput(servo.GetOutputPort("telemetry"), builder, 1.0)
    return builder.Build(), scene, log


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(HERE / "khepera_fig12.yaml"))
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    duration = args.duration if args.duration is not None else scenario.duration

    diagram, scene, log = build(scenario)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = scene.plant.GetMyMutableContextFromRoot(context)
    set_initial_state(scene.plant, plant_context, scenario)
    simulator.AdvanceTo(duration)

    rows = log.FindLog(context)
    columns = CONTROLLER_TELEMETRY
    for t, row in zip(rows.sample_times(), rows.data().T, strict=True):
        rho, phi = row[columns.index("rho_bar")], row[columns.index("phi_bar")]
        print(f"t = {t:5.1f} s  rho_bar = {rho:7.1f} px  phi_bar = {math.degrees(phi):6.2f} deg")
    final = object_pose_2d(scene.plant, plant_context)
    t = scenario.object.target_pose
    position, yaw = pose_errors(final, (t.x, t.y, math.radians(t.yaw_deg)))
    print(f"final error: {position * 100:.1f} cm, {math.degrees(yaw):.2f} deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
