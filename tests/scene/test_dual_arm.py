"""The dual-arm model: iiwa kinematics and limits, holding the home pose under PD control, and
the differential IK moving the tip along a commanded planar velocity."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from pushviz_drake.scenario import Pose2d, Scenario
from pushviz_drake.scene.builder import add_push_scene, set_initial_state
from pushviz_drake.scene.dual_arm import (
    FLANGE_OFFSET,
    JOINT_OFFSETS,
    TORQUE_LIMITS,
    arm_base_poses,
    arm_kinematics_plant,
    home_positions,
)
from pushviz_drake.systems.arm_ik import ArmDifferentialIK

#: Home pose held for 2 s: the tip moves less than this (m).
HOLD_TOLERANCE = 0.002
#: Diff IK tracking: tip position error against the integrated command (m), height and finger
#: tilt errors (m, deg), after 2 s of a 4 cm/s planar command.
TRACK_TOLERANCE = 0.004
HEIGHT_TOLERANCE = 0.003
TILT_TOLERANCE_DEG = 1.0


def _scenario() -> Scenario:
    scenario = Scenario(robots="dual_arm", mode="projected")
    scenario.object.size = [0.6, 0.4]
    scenario.object.height = 0.1
    scenario.object.initial_pose = Pose2d(0.0, 0.2, 0.0)
    return scenario


def test_kinematics_follow_the_iiwa_numbers():
    scenario = _scenario()
    plant, frame = arm_kinematics_plant(scenario.arms, object_height=0.1)
    context = plant.CreateDefaultContext()
    X = plant.CalcRelativeTransform(context, plant.world_frame(), frame)
    # Straight up: 0.36 + 0.42 + 0.40 + 0.126 m to the flange, then the tool.
    assert sum(JOINT_OFFSETS) + FLANGE_OFFSET == pytest.approx(1.306)
    np.testing.assert_allclose(X.translation(), [0, 0, 1.306 + scenario.arms.tool_length],
                               atol=1e-12)
    np.testing.assert_allclose(
        np.degrees(plant.GetPositionUpperLimits()), [170, 120, 170, 120, 170, 120, 175]
    )
    np.testing.assert_allclose(
        np.degrees(plant.GetVelocityUpperLimits()), [85, 85, 100, 75, 130, 135, 135]
    )
    efforts = [plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()]
    np.testing.assert_allclose(efforts, TORQUE_LIMITS)


def test_home_pose_tips_point_down_behind_the_table_edge():
    scenario = _scenario()
    builder = DiagramBuilder()
    scene = add_push_scene(builder, scenario, camera=False)
    plant = scene.plant
    context = plant.CreateDefaultContext()
    set_initial_state(plant, context, scenario)
    bases = arm_base_poses(scenario.arms)
    for side, tool in enumerate(scene.pusher_bodies):
        X = plant.EvalBodyPoseInWorld(context, tool)
        R = X.rotation().matrix()
        np.testing.assert_allclose(R[:, 2], [0, 0, 1], atol=3e-3)  # finger vertical
        np.testing.assert_allclose(R[:, 0], [0, 1, 0], atol=3e-3)  # x_F away from the torso
        assert X.translation()[2] == pytest.approx(0.18, abs=2e-3)
        assert abs(X.translation()[0]) == pytest.approx(0.2, abs=2e-3)
        assert np.sign(X.translation()[0]) == np.sign(bases[side][0])


def _arm_diagram(commands):
    scenario = _scenario()
    builder = DiagramBuilder()
    scene = add_push_scene(builder, scenario, camera=False)
    plant = scene.plant
    iks = []
    for side, instance in enumerate(scene.pusher_instances):
        model, frame = arm_kinematics_plant(scenario.arms, object_height=0.1)
        ik = builder.AddSystem(
            ArmDifferentialIK(
                plant=model,
                tool_frame=frame,
                home=home_positions(scenario.arms, side),
                base_height=scenario.arms.mount_z,
                period=0.01,
            )
        )
        source = builder.AddSystem(ConstantVectorSource(np.asarray(commands[side], float)))
        builder.Connect(source.get_output_port(), ik.GetInputPort("tip_command"))
        builder.Connect(plant.get_state_output_port(instance), ik.GetInputPort("arm_state"))
        builder.Connect(
            ik.GetOutputPort("desired_state"), plant.get_desired_state_input_port(instance)
        )
        iks.append(ik)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    set_initial_state(plant, plant.GetMyMutableContextFromRoot(context), scenario)
    return scenario, scene, diagram, simulator, iks


def _tool_poses(scene, simulator):
    plant = scene.plant
    context = plant.GetMyContextFromRoot(simulator.get_context())
    return [plant.EvalBodyPoseInWorld(context, tool) for tool in scene.pusher_bodies]


def test_pd_holds_the_home_pose():
    _, scene, _, simulator, _ = _arm_diagram([[0.0, 0.0, 0.18], [0.0, 0.0, 0.18]])
    start = _tool_poses(scene, simulator)
    simulator.AdvanceTo(2.0)
    for a, b in zip(start, _tool_poses(scene, simulator), strict=True):
        assert np.linalg.norm(a.translation() - b.translation()) < HOLD_TOLERANCE


@pytest.mark.timeout(120)
def test_diff_ik_tracks_a_planar_tip_velocity():
    # Left tip: 4 cm/s along x_F (world +y); right tip: 3 cm/s along y_F (world -x, inwards
    # for the right arm) and 2 cm/s along x_F. Both at a constant 16 cm height.
    commands = [[0.04, 0.0, 0.16], [0.02, 0.03, 0.16]]
    _, scene, _, simulator, iks = _arm_diagram(commands)
    start = _tool_poses(scene, simulator)
    simulator.AdvanceTo(0.5)  # settle at the new height
    middle = _tool_poses(scene, simulator)
    simulator.AdvanceTo(2.5)
    end = _tool_poses(scene, simulator)
    for side in (0, 1):
        x_F = start[side].rotation().matrix()[:, 0]
        y_F = start[side].rotation().matrix()[:, 1]
        v_W = commands[side][0] * x_F + commands[side][1] * y_F
        moved = end[side].translation() - middle[side].translation()
        assert np.linalg.norm(moved[:2] - 2.0 * v_W[:2]) < TRACK_TOLERANCE, (side, moved)
        assert abs(end[side].translation()[2] - 0.16) < HEIGHT_TOLERANCE
        tilt = math.degrees(math.acos(min(1.0, end[side].rotation().matrix()[2, 2])))
        assert tilt < TILT_TOLERANCE_DEG
        status = iks[side].GetOutputPort("status").Eval(
            iks[side].GetMyContextFromRoot(simulator.get_context())
        )
        assert status[1] > 0.99 and status[2] == 0.0  # fully achieved, in reach


def _tip_at(scenario, p_W):
    """Left-arm joint positions (rad) putting its tool frame at ``p_W``, finger vertical."""
    from pydrake.math import RotationMatrix
    from pydrake.multibody.inverse_kinematics import InverseKinematics
    from pydrake.solvers import Solve

    plant, frame = arm_kinematics_plant(scenario.arms, object_height=0.1)
    context = plant.CreateDefaultContext()
    home = home_positions(scenario.arms, 0)
    plant.SetPositions(context, home)
    R_home = plant.CalcRelativeTransform(context, plant.world_frame(), frame).rotation()
    p = np.asarray(p_W, float) - arm_base_poses(scenario.arms)[0]
    ik = InverseKinematics(plant)
    ik.AddPositionConstraint(frame, np.zeros(3), plant.world_frame(), p - 1e-4, p + 1e-4)
    ik.AddOrientationConstraint(plant.world_frame(), R_home, frame, RotationMatrix(), 1e-3)
    ik.get_mutable_prog().AddQuadraticErrorCost(np.eye(7), home, ik.q())
    ik.get_mutable_prog().SetInitialGuess(ik.q(), home)
    result = Solve(ik.prog())
    assert result.is_success()
    return result.GetSolution(ik.q())


def test_contact_probe_sees_an_arm_on_the_table_and_the_arms_crossing():
    """The probe behind the closed-loop tests' "no arm contact" assertion does see them."""
    from pushviz_drake.scene.dual_arm import geometry_categories
    from pushviz_drake.systems.probe import ArmContactProbe

    scenario = _scenario()
    builder = DiagramBuilder()
    scene = add_push_scene(builder, scenario, camera=False)
    plant = scene.plant
    probe = builder.AddSystem(
        ArmContactProbe(categories=geometry_categories(plant, scene.scene_graph))
    )
    builder.Connect(plant.get_contact_results_output_port(), probe.GetInputPort("contact_results"))
    for instance in scene.pusher_instances:
        builder.ExportInput(plant.get_desired_state_input_port(instance))
    diagram = builder.Build()
    # The plant's contact results are sampled at its steps: pose the arms, take one step
    # (the arms' PD holds the posed joints) and read the probe.

    def contacts_with(q_left):
        simulator = Simulator(diagram)
        context = simulator.get_mutable_context()
        plant_context = plant.GetMyMutableContextFromRoot(context)
        set_initial_state(plant, plant_context, scenario)
        if q_left is not None:
            plant.SetPositions(plant_context, scene.pusher_instances[0], q_left)
        for i, instance in enumerate(scene.pusher_instances):
            q = plant.GetPositions(plant_context, instance)
            diagram.get_input_port(i).FixValue(context, np.concatenate([q, np.zeros(7)]))
        simulator.AdvanceTo(scenario.plant.time_step)
        return probe.GetOutputPort("contacts").Eval(probe.GetMyContextFromRoot(context))

    assert list(contacts_with(None)) == [0, 0, 0]
    # The left finger's tip 1 cm into the table top.
    assert contacts_with(_tip_at(scenario, [-0.2, -0.2, scenario.arms.tip_length / 2 - 0.01]))[1]
    # The left finger over at the right one's place: the two tools collide.
    assert contacts_with(_tip_at(scenario, [0.2, -0.26, 0.18]))[0] >= 1
