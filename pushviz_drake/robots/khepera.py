"""Two Khepera-like differential-drive bases (the paper's Secs. 6.2 and 7.1)."""

from __future__ import annotations

import math

import numpy as np

from pushviz_drake.robots.base import Drivers, RobotKind, RobotParts
from pushviz_drake.scenario import Scenario, ScenarioError
from pushviz_drake.scene.table import TABLE_SIZE

SIDES = ("left", "right")


class Khepera(RobotKind):
    """Each robot a cylinder on PD-servoed planar joints, driven through its two wheels'
    speeds (``wheel_speeds_i``, rad/s [left, right]) by a :class:`DifferentialDriveServo`."""

    name = "khepera"
    table_size = TABLE_SIZE
    command_ports = ("wheel_speeds_0", "wheel_speeds_1")
    supports_contact_loss = True

    @property
    def telemetry_columns(self) -> tuple[str, ...]:
        from pushviz_drake.systems.khepera import KHEPERA_TELEMETRY  # noqa: PLC0415

        return KHEPERA_TELEMETRY

    def pusher_radius(self, scenario: Scenario) -> float:
        return float(scenario.pushers.radius)

    def pusher_layouts(self, scenario: Scenario) -> tuple:
        from pushviz_drake.perception.markers import pusher_marker_layout  # noqa: PLC0415

        return tuple(pusher_marker_layout(i, float(scenario.pushers.radius)) for i in (0, 1))

    def pusher_marker_height(self, scenario: Scenario) -> float:
        return float(scenario.pushers.height)

    def start_poses(self, scenario: Scenario) -> tuple:
        return (scenario.pushers.left_start, scenario.pushers.right_start)

    def with_start_poses(self, scenario: Scenario, poses) -> None:
        """Set the robots' start poses (suite generators)."""
        scenario.pushers.left_start, scenario.pushers.right_start = poses

    # -- station ----------------------------------------------------------------------------
    def add_to_plant(self, plant, scenario: Scenario, *, friction: float) -> RobotParts:
        from pushviz_drake.scene.pusher import add_pusher  # noqa: PLC0415

        models = [add_pusher(plant, scenario.pushers, i, friction=friction) for i in (0, 1)]
        return RobotParts(
            bodies=tuple(m.body for m in models),
            instances=tuple(m.model_instance for m in models),
            extra={"models": models},
        )

    def finalize(self, plant, scene_graph, parts: RobotParts, *, table) -> None:
        from pushviz_drake.scene.contact import exclude_collisions  # noqa: PLC0415

        exclude_collisions(plant, scene_graph, [table], list(parts.bodies))

    def add_drivers(self, builder, scene, scenario: Scenario) -> Drivers:
        """A drive servo per robot and, with ``faults.contact_loss_*``, the wheel fault in
        front of them; exports ``wheel_speeds_i``."""
        from pushviz_drake.scene.drive_servo import DifferentialDriveServo  # noqa: PLC0415

        plant, p = scene.plant, scenario.pushers
        drivers = Drivers()
        inputs = []
        for model in scene.robots.extra["models"]:
            _check_joint_layout(plant, model)
            servo = builder.AddSystem(
                DifferentialDriveServo(
                    wheel_radius=p.wheel_radius,
                    axle_length=p.axle_length,
                    max_wheel_speed=p.max_wheel_speed,
                    time_step=scenario.plant.time_step,
                    saturation_error=model.gains.saturation_error(),
                )
            )
            servo.set_name(f"drive_servo_{SIDES[model.index]}")
            builder.Connect(
                plant.get_state_output_port(model.model_instance),
                servo.GetInputPort("robot_state"),
            )
            builder.Connect(
                servo.GetOutputPort("desired_state"),
                plant.get_desired_state_input_port(model.model_instance),
            )
            drivers.systems[servo.get_name()] = servo
            inputs.append(servo.GetInputPort("wheel_speeds"))
        f = scenario.faults
        if f.contact_loss_robot >= 0 and f.contact_loss_duration > 0:
            from pushviz_drake.systems.faults import WheelFaults  # noqa: PLC0415

            faults = builder.AddSystem(WheelFaults(
                robot=f.contact_loss_robot, start=f.contact_loss_start,
                duration=f.contact_loss_duration, speed=f.contact_loss_speed,
                wheel_radius=p.wheel_radius,
            ))
            faults.set_name("wheel_faults")
            for i, servo_input in enumerate(inputs):
                builder.Connect(faults.GetOutputPort(f"wheel_speeds_{i}"), servo_input)
            inputs = [faults.GetInputPort(f"wheel_speeds_in_{i}") for i in (0, 1)]
            drivers.systems["wheel_faults"] = faults
        drivers.inputs = dict(zip(self.command_ports, inputs, strict=True))
        return drivers

    def set_initial_state(self, plant, plant_context, scenario: Scenario) -> None:
        from pushviz_drake.scene.pusher import set_pusher_pose  # noqa: PLC0415

        for side, start in zip(SIDES, self.start_poses(scenario), strict=True):
            if plant.HasModelInstanceNamed(f"pusher_{side}"):
                set_pusher_pose(plant, plant_context, side=side, pose=start)

    def check_start(self, scenario: Scenario, footprint: np.ndarray, camera) -> None:
        """Each robot fully in the image at its start and not overlapping the object's
        initial pose (with 1 cm to spare)."""
        from pushviz_drake.core.polygon import edge_distances, point_in_polygon  # noqa: PLC0415
        from pushviz_drake.core.unicycle import pose_matrix  # noqa: PLC0415

        o, p = scenario.object, scenario.pushers
        ring = p.radius * np.array(
            [[math.cos(a), math.sin(a)] for a in np.linspace(0, 2 * math.pi, 12, endpoint=False)]
        )
        pose = o.initial_pose
        X_OW = np.linalg.inv(pose_matrix((pose.x, pose.y, math.radians(pose.yaw_deg))))
        for name, start in zip(("left_start", "right_start"), self.start_poses(scenario),
                               strict=True):
            points = ring + (start.x, start.y)
            points = np.column_stack([points, np.full(len(points), p.height)])
            if not np.all(camera.in_view(points)):
                raise ScenarioError(f"pushers.{name}: not entirely inside the camera's image")
            local = (X_OW @ np.array([start.x, start.y, 1.0]))[:2]
            gap = float(edge_distances(footprint, local).min())
            if point_in_polygon(local, footprint) or gap < p.radius + 0.01:
                raise ScenarioError(f"pushers.{name}: overlaps the object at its initial pose")

    # -- controller -------------------------------------------------------------------------
    def make_adapter(self, scenario: Scenario, *, footprint: np.ndarray):
        from pushviz_drake.systems.khepera import KheperaAdapterParams, KheperaPusherAdapter  # noqa: PLC0415

        params = KheperaAdapterParams.from_scenario(scenario)
        return KheperaPusherAdapter(params=params, footprint=footprint)

    def plot_commands(self, fig, grid, result) -> None:
        from pushviz_drake.viz.command_plots import plot_wheel_commands  # noqa: PLC0415

        plot_wheel_commands(fig, grid, result)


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
