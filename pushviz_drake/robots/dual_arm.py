"""The dual-arm manipulator with finger tips (the paper's Secs. 6.3 and 7.2)."""

from __future__ import annotations

import numpy as np

from pushviz_drake.robots.base import Drivers, RobotKind, RobotParts
from pushviz_drake.scenario import Scenario
from pushviz_drake.scene.table import DUAL_ARM_TABLE_SIZE


class DualArm(RobotKind):
    """Two 7-DOF arms on a torso (:mod:`pushviz_drake.scene.dual_arm`), each driven by its
    own differential IK (``tip_command_i``: [v_Fx, v_Fy, z_target]), which reports the tip's
    height and reach from the arm's own joint state (``arm_status_i``)."""

    name = "dual_arm"
    table_size = DUAL_ARM_TABLE_SIZE
    #: The head camera looks over the torso, between the arms: a view from there shows the
    #: arms' upper links over the table; from the front the arms reach towards the viewer.
    view_azimuth_offset_deg = 180.0
    command_ports = ("tip_command_0", "tip_command_1")
    feedback_ports = ("arm_status_0", "arm_status_1")

    @property
    def telemetry_columns(self) -> tuple[str, ...]:
        from pushviz_drake.systems.arm import ARM_TELEMETRY  # noqa: PLC0415

        return ARM_TELEMETRY

    def pusher_radius(self, scenario: Scenario) -> float:
        return float(scenario.arms.tip_radius)

    def pusher_layouts(self, scenario: Scenario) -> tuple:
        from pushviz_drake.scene.dual_arm import tool_marker_layout  # noqa: PLC0415

        return tuple(tool_marker_layout(scenario.arms, side) for side in (0, 1))

    def pusher_marker_height(self, scenario: Scenario) -> float:
        from pushviz_drake.scene.dual_arm import marker_height  # noqa: PLC0415

        return float(marker_height(scenario.arms, scenario.object.height))

    # -- station ----------------------------------------------------------------------------
    def add_to_plant(self, plant, scenario: Scenario, *, friction: float) -> RobotParts:
        from pushviz_drake.scene.dual_arm import add_dual_arm  # noqa: PLC0415

        model = add_dual_arm(
            plant, scenario.arms, object_height=scenario.object.height, friction=friction
        )
        return RobotParts(
            bodies=tuple(a.tool for a in model.arms),
            instances=tuple(a.model_instance for a in model.arms),
            extra={"model": model},
        )

    def finalize(self, plant, scene_graph, parts: RobotParts, *, table) -> None:
        from pushviz_drake.scene.dual_arm import filter_arm_collisions  # noqa: PLC0415

        filter_arm_collisions(plant, scene_graph, parts.extra["model"])

    def add_drivers(self, builder, scene, scenario: Scenario) -> Drivers:
        """One ArmDifferentialIK per arm (its own kinematics and joint state) on the plant's
        desired-state input; the forbidden-contact probe and the joint states for
        evaluation."""
        from pushviz_drake.scene.dual_arm import (  # noqa: PLC0415
            ARM_SIDES,
            arm_kinematics_plant,
            geometry_categories,
            home_positions,
        )
        from pushviz_drake.systems.arm_ik import ArmDifferentialIK  # noqa: PLC0415
        from pushviz_drake.systems.probe import ArmContactProbe  # noqa: PLC0415

        plant, a = scene.plant, scenario.arms
        drivers = Drivers()
        for i, instance in enumerate(scene.robots.instances):
            model, frame = arm_kinematics_plant(a, object_height=scenario.object.height)
            ik = builder.AddSystem(
                ArmDifferentialIK(
                    plant=model,
                    tool_frame=frame,
                    home=home_positions(a, i),
                    base_height=a.mount_z,
                    period=1.0 / a.ik_rate_hz,
                    name=f"arm {ARM_SIDES[i]}",
                )
            )
            ik.set_name(f"arm_ik_{ARM_SIDES[i]}")
            builder.Connect(plant.get_state_output_port(instance), ik.GetInputPort("arm_state"))
            builder.Connect(
                ik.GetOutputPort("desired_state"), plant.get_desired_state_input_port(instance)
            )
            drivers.systems[ik.get_name()] = ik
            drivers.inputs[self.command_ports[i]] = ik.GetInputPort("tip_command")
            drivers.feedback[self.feedback_ports[i]] = ik.GetOutputPort("status")
            drivers.evaluation[f"arm_state_{i}"] = plant.get_state_output_port(instance)
        contacts = builder.AddSystem(
            ArmContactProbe(categories=geometry_categories(plant, scene.scene_graph))
        )
        contacts.set_name("arm_contact_probe")
        builder.Connect(
            plant.get_contact_results_output_port(), contacts.GetInputPort("contact_results")
        )
        drivers.evaluation["arm_contacts"] = contacts.GetOutputPort("contacts")
        return drivers

    def set_initial_state(self, plant, plant_context, scenario: Scenario) -> None:
        from pushviz_drake.scene.dual_arm import ARM_SIDES, home_positions  # noqa: PLC0415

        for index, side in enumerate(ARM_SIDES):
            if plant.HasModelInstanceNamed(f"arm_{side}"):
                instance = plant.GetModelInstanceByName(f"arm_{side}")
                plant.SetPositions(plant_context, instance, home_positions(scenario.arms, index))
                plant.SetVelocities(plant_context, instance, np.zeros(7))

    def check_start(self, scenario: Scenario, footprint: np.ndarray, camera) -> None:
        """Nothing to check: the arms start at their home pose, above the table."""

    # -- controller -------------------------------------------------------------------------
    def make_adapter(self, scenario: Scenario, *, footprint: np.ndarray):
        from pushviz_drake.systems.arm import ArmAdapterParams, ArmPusherAdapter  # noqa: PLC0415

        params = ArmAdapterParams.from_scenario(scenario)
        return ArmPusherAdapter(params=params, footprint=footprint)

    def plot_commands(self, fig, grid, result) -> None:
        from pushviz_drake.viz.command_plots import plot_tip_velocities  # noqa: PLC0415

        plot_tip_velocities(fig, grid, result)
