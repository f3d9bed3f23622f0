"""The push scene builds, and its state setters / ground-truth readers agree."""

import math

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario import Pose2d, Scenario
from pushviz_drake.scene.builder import (
    add_push_scene,
    object_pose_2d,
    pusher_poses_2d,
    set_initial_state,
)

POSE_TOLERANCE = 1e-12


def _scenario():
    s = Scenario()
    s.object.initial_pose = Pose2d(0.1, -0.05, 170.0)
    s.pushers.left_start = Pose2d(-0.3, -0.5, 80.0)
    s.pushers.right_start = Pose2d(0.3, -0.55, -200.0)
    return s


def test_scene_builds_with_expected_structure():
    builder = DiagramBuilder()
    scene = add_push_scene(builder, _scenario(), camera=True)
    plant = scene.plant
    assert plant.is_finalized()
    assert len(scene.pusher_instances) == 2 and len(scene.pusher_bodies) == 2
    assert scene.camera is not None and scene.object_layout.ids() == (0, 1, 2, 3)
    assert [layout.ids() for layout in scene.pusher_layouts] == [(10,), (11,)]
    for instance in scene.pusher_instances:
        assert plant.num_positions(instance) == 3 and plant.num_actuated_dofs(instance) == 3
        assert plant.get_desired_state_input_port(instance).size() == 6
    assert plant.num_positions(scene.object_instance) == 7  # free body
    assert scene.footprint.shape == (4, 2)
    drivers = robot_kind("khepera").add_drivers(builder, scene, _scenario())
    assert [port.size() for port in drivers.inputs.values()] == [2, 2]  # wheel speeds
    builder.Build()


def test_initial_state_and_readers():
    s = _scenario()
    builder = DiagramBuilder()
    scene = add_push_scene(builder, s, camera=False)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = scene.plant.GetMyMutableContextFromRoot(context)
    set_initial_state(scene.plant, plant_context, s)
    x, y, yaw = object_pose_2d(scene.plant, plant_context)
    assert (x, y, yaw) == pytest.approx((0.1, -0.05, math.radians(170.0)), abs=POSE_TOLERANCE)
    z = scene.plant.EvalBodyPoseInWorld(plant_context, scene.object_body).translation()[2]
    assert z == pytest.approx(0.0, abs=POSE_TOLERANCE)  # bottom face on the table top
    left, right = pusher_poses_2d(scene.plant, plant_context)
    assert left == pytest.approx((-0.3, -0.5, math.radians(80.0)), abs=POSE_TOLERANCE)
    assert right == pytest.approx((0.3, -0.55, math.radians(160.0)), abs=POSE_TOLERANCE)  # wrapped


def test_polygon_object_rests_on_table():
    from pydrake.systems.analysis import Simulator

    s = Scenario()
    s.object.shape = "polygon"
    s.object.vertices = [[0.3 * math.cos(a), 0.2 * math.sin(a)]
                         for a in np.linspace(0, 2 * math.pi, 6, endpoint=False)]
    builder = DiagramBuilder()
    scene = add_push_scene(builder, s, camera=False, pushers=False)
    assert scene.pusher_instances == () and scene.footprint.shape == (6, 2)
    simulator = Simulator(builder.Build())
    plant_context = scene.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    set_initial_state(scene.plant, plant_context, s)
    simulator.AdvanceTo(0.5)
    z = scene.plant.EvalBodyPoseInWorld(plant_context, scene.object_body).translation()[2]
    assert abs(z) < 1e-4
    assert object_pose_2d(scene.plant, plant_context) == pytest.approx((0, 0, 0), abs=1e-6)
