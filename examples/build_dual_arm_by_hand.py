"""Compose the dual-arm pushing diagram yourself, system by system, with a DiagramBuilder.

    python examples/build_dual_arm_by_hand.py [SCENARIO.yaml] [--duration SECONDS]

The scenario file (default: examples/dual_arm_fig15.yaml) supplies the scene (object, arms,
camera) and the gains; every controller-side system is created and connected here. The
selector and the servo are the Khepera ones; only the pushers change: the ArmPusherAdapter
turns the servo's (v, omega) into finger-tip velocities with (5) and (65)-(67), and one
ArmDifferentialIK per arm turns those into joint commands with the arm's own kinematics.
Nothing on the controller side sees the camera model or a pose.

It prints, once per simulated second, the servo's image state and the tip velocities, and at
the end the true final pose error (ground truth, read from the plant only for this report).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from pushviz_drake.core.control_law import Gains
from pushviz_drake.diagram import pinhole_camera, target_features
from pushviz_drake.evaluation.metrics import pose_errors
from pushviz_drake.scenario import load_scenario, pushing_mu
from pushviz_drake.scene.builder import add_push_scene, object_pose_2d, set_initial_state
from pushviz_drake.scene.dual_arm import arm_kinematics_plant
from pushviz_drake.systems.arm import ARM_TELEMETRY, ArmAdapterParams, ArmPusherAdapter
from pushviz_drake.systems.arm_ik import ArmDifferentialIK
from pushviz_drake.systems.controller import (
    CONTROLLER_TELEMETRY,
    DirectionAndPointSelector,
    VisualServoController,
)
from pushviz_drake.systems.features import CameraFeatureExtractor, ProjectedFeatureSource

HERE = Path(__file__).resolve().parent


def build(scenario):
    builder = DiagramBuilder()
    # Plant (hydroelastic), table, box, torso, two PD-controlled arms (and, rendered, the
    # RgbdSensor).
    scene = add_push_scene(builder, scenario, camera=scenario.mode == "rendered")
    period = 1.0 / scenario.camera.rate_hz
    # The task: the target image, through the same extractor as the live images.
    target, _ = target_features(scenario, scene)

    layouts = dict(
        object_layout=scene.object_layout,
        footprint=scene.footprint,
        pusher_layouts=scene.pusher_layouts,  # the tools' marker plates
    )
    if scenario.mode == "rendered":
        extractor = builder.AddSystem(CameraFeatureExtractor(period=period, **layouts))
        builder.Connect(
            scene.camera.color_image_output_port(), extractor.GetInputPort("color_image")
        )
    else:  # projected: the camera's exact image points (plant side, stands for the camera)
        extractor = builder.AddSystem(
            ProjectedFeatureSource(
                period=period,
                camera=pinhole_camera(scenario),
                object_body_index=scene.object_body.index(),
                pusher_body_indices=tuple(b.index() for b in scene.pusher_bodies),
                object_height=scenario.object.height,
                pusher_height=scene.pusher_marker_height,
                **layouts,
            )
        )
        builder.Connect(
            scene.plant.get_body_poses_output_port(), extractor.GetInputPort("body_poses")
        )
    k, a = scenario.controller, scenario.arms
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
            pusher_radius=a.tip_radius,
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
            terminal_radius=k.terminal_radius_px,
        )
    )
    adapter = builder.AddSystem(
        ArmPusherAdapter(params=ArmAdapterParams.from_scenario(scenario), footprint=scene.footprint)
    )

    features = extractor.GetOutputPort("features")
    for system in (selector, servo, adapter):
        builder.Connect(features, system.GetInputPort("features"))
    builder.Connect(selector.GetOutputPort("selection"), servo.GetInputPort("selection"))
    builder.Connect(selector.GetOutputPort("selection"), adapter.GetInputPort("selection"))
    builder.Connect(servo.GetOutputPort("servo"), adapter.GetInputPort("servo"))
    builder.Connect(adapter.GetOutputPort("reselect"), selector.GetInputPort("reselect"))

    # Robot side: per arm, its own kinematic model and joint state -> differential IK.
    plant = scene.plant
    for i, instance in enumerate(scene.arm_instances):
        model, tool_frame = arm_kinematics_plant(a, object_height=scenario.object.height)
        ik = builder.AddSystem(
            ArmDifferentialIK(
                plant=model,
                tool_frame=tool_frame,
                home=scene.arm_homes[i],
                base_height=a.mount_z,
                period=1.0 / a.ik_rate_hz,
                name=("left arm", "right arm")[i],
            )
        )
        builder.Connect(adapter.GetOutputPort(f"tip_command_{i}"), ik.GetInputPort("tip_command"))
        builder.Connect(plant.get_state_output_port(instance), ik.GetInputPort("arm_state"))
        builder.Connect(
            ik.GetOutputPort("desired_state"), plant.get_desired_state_input_port(instance)
        )
        builder.Connect(ik.GetOutputPort("status"), adapter.GetInputPort(f"arm_status_{i}"))
    logs = (
        LogVectorOutput(servo.GetOutputPort("telemetry"), builder, 1.0),
        LogVectorOutput(adapter.GetOutputPort("telemetry"), builder, 1.0),
    )
    return builder.Build(), scene, logs


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(HERE / "dual_arm_fig15.yaml"))
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    duration = args.duration if args.duration is not None else scenario.duration

    diagram, scene, (servo_log, adapter_log) = build(scenario)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = scene.plant.GetMyMutableContextFromRoot(context)
    set_initial_state(scene.plant, plant_context, scenario)
    simulator.AdvanceTo(duration)

    servo_rows = servo_log.FindLog(context)
    adapter_rows = adapter_log.FindLog(context).data().T
    c, a = CONTROLLER_TELEMETRY, ARM_TELEMETRY
    for t, row, tips in zip(
        servo_rows.sample_times(), servo_rows.data().T, adapter_rows, strict=True
    ):
        rho, phi = row[c.index("rho_bar")], row[c.index("phi_bar")]
        velocities = "  ".join(
            f"{tips[a.index(f'vx_{i}')] * 100:5.2f} {tips[a.index(f'vy_{i}')] * 100:5.2f}"
            for i in (0, 1)
        )
        print(
            f"t = {t:5.1f} s  rho_bar = {rho:7.1f} px  phi_bar = {math.degrees(phi):6.2f} deg  "
            f"tips (cm/s) {velocities}"
        )
    final = object_pose_2d(scene.plant, plant_context)
    t = scenario.object.target_pose
    position, yaw = pose_errors(final, (t.x, t.y, math.radians(t.yaw_deg)))
    print(f"final error: {position * 100:.1f} cm, {math.degrees(yaw):.2f} deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
