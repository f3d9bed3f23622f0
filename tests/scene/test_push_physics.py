"""Physics of the push scene: a straight two-robot push, and rest without drift. (Its speed is
measured by ``tools/benchmark.py``.)"""

import math

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario import Pose2d, Scenario
from pushviz_drake.scene.builder import (
    add_push_scene,
    object_pose_2d,
    pusher_poses_2d,
    set_initial_state,
)

#: Robot speed (m/s) of the straight push: the paper's 10 cm/s limit.
PUSH_SPEED = 0.1
#: Initial gap (m) between the pushers' fronts and the box's rear face.
GAP = 0.01
PUSH_DURATION = 3.0
#: Accepted shortfall/excess (m) of the box's forward travel against v T - gap (the contact
#: compression and the start transient account for ~1 mm).
FORWARD_TOLERANCE = 0.005
#: Accepted sideways drift (m) and yaw (rad) of the box in the straight push.
LATERAL_TOLERANCE = 0.001
YAW_TOLERANCE = math.radians(0.2)
#: Accepted drift of bodies at rest (m, rad) over REST_DURATION.
REST_DURATION = 2.0
REST_TOLERANCE = 1e-5


def _simulate(scenario, wheel_speeds, duration):
    builder = DiagramBuilder()
    scene = add_push_scene(builder, scenario, camera=False)
    source = builder.AddSystem(ConstantVectorSource(np.asarray(wheel_speeds, dtype=float)))
    for port in robot_kind(scenario).add_drivers(builder, scene, scenario).inputs.values():
        builder.Connect(source.get_output_port(), port)
    simulator = Simulator(builder.Build())
    plant_context = scene.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    set_initial_state(scene.plant, plant_context, scenario)
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    return scene, plant_context


def test_two_pushers_push_the_box_straight():
    s = Scenario()  # box 0.8 x 0.4 at the origin, yaw 0: its rear face is y = -0.2
    y0 = -0.5 * s.object.size[1] - s.pushers.radius - GAP
    s.pushers.left_start = Pose2d(-0.25, y0, 90.0)
    s.pushers.right_start = Pose2d(0.25, y0, 90.0)
    w = PUSH_SPEED / s.pushers.wheel_radius
    scene, plant_context = _simulate(s, [w, w], PUSH_DURATION)
    x, y, yaw = object_pose_2d(scene.plant, plant_context)
    expected = PUSH_SPEED * PUSH_DURATION - GAP
    assert abs(y - expected) < FORWARD_TOLERANCE
    assert abs(x) < LATERAL_TOLERANCE
    assert abs(yaw) < YAW_TOLERANCE
    for pusher in pusher_poses_2d(scene.plant, plant_context):
        # Still in contact with the rear face, still heading +y.
        assert abs(pusher[1] + s.pushers.radius - (y - 0.5 * s.object.size[1])) < 0.002
        assert abs(pusher[2] - math.pi / 2) < YAW_TOLERANCE


def test_bodies_at_rest_stay_at_rest():
    s = Scenario()
    s.object.initial_pose = Pose2d(0.1, 0.05, 30.0)
    scene, plant_context = _simulate(s, [0.0, 0.0], REST_DURATION)
    x, y, yaw = object_pose_2d(scene.plant, plant_context)
    assert np.allclose([x, y, yaw], [0.1, 0.05, math.radians(30.0)], atol=REST_TOLERANCE)
    z = scene.plant.EvalBodyPoseInWorld(plant_context, scene.object_body).translation()[2]
    assert abs(z) < 1e-4  # settled into the compliant contact by microns only
    for pusher, start in zip(pusher_poses_2d(scene.plant, plant_context),
                             (s.pushers.left_start, s.pushers.right_start), strict=True):
        assert np.allclose(pusher, [start.x, start.y, math.radians(start.yaw_deg)],
                           atol=REST_TOLERANCE)
