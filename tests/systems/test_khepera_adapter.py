"""The Khepera adapter on its own, with hand-made inputs: halting when a robot is unseen, the
roles, and a turn in place."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from pushviz_drake.core.approach import Phase
from pushviz_drake.core.control_law import Gains, ObjectCommand
from pushviz_drake.core.push_phases import PhaseState
from pushviz_drake.core.selection import select_task
from pushviz_drake.core.turning import turn_pusher_command, turn_selection
from pushviz_drake.core.unicycle import pose_matrix
from pushviz_drake.perception.features import ImageFeatures, PusherFeatures
from pushviz_drake.systems.controller import SelectionStatus, ServoOutput
from pushviz_drake.systems.khepera import (
    SEARCH_TURN_RATE,
    KheperaAdapterParams,
    KheperaPusherAdapter,
)
from pushviz_drake.systems.push_phases import PushPhaseParams

BOX = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
SCALE = np.diag([500.0, 500.0, 1.0])  # a top-down camera, 500 px/m (it makes the inputs)
LOST_TIMEOUT = 2.0


PARAMS = KheperaAdapterParams(
    phases=PushPhaseParams(
        period=0.1,
        standoff=0.12,
        speed_scale=0.001,
        stall_window=4.0,
        stall_decrease=0.05,
        max_reselections=3,
        lost_timeout=LOST_TIMEOUT,
    ),
    radius=0.065,
    wheel_radius=0.02,
    axle_length=0.105,
    k_omega=2.0,
    k_contact=0.5,
    max_speed=0.1,
    approach_speed=0.1,
    aim_ahead=5.0,
)


def _select(H, H_target):
    """The Khepera task (face normals, the paper's gains) from the object's current and
    target homographies."""
    return select_task(
        H,
        H_target,
        BOX,
        gains=Gains(k_rho=0.2, k_alpha=1.0, k_phi=0.4),
        mu=0.5,
        delta_gamma=math.radians(10.0),
        margin=math.radians(5.0),
        directions="face_normal",
        pusher_radius=0.065,
    )


def _adapter():
    return KheperaPusherAdapter(params=PARAMS, footprint=BOX)


def _inputs(second_robot_seen: bool):
    H = SCALE @ pose_matrix((-0.5, 0.0, 0.0))
    H_target = SCALE @ pose_matrix((0.4, 0.0, 0.0))
    selection = _select(H, H_target)
    robots = (
        PusherFeatures(valid=True, position=SCALE[:2, :2] @ (-1.2, 0.3), heading=(1.0, 0.0)),
        PusherFeatures(
            valid=second_robot_seen, position=SCALE[:2, :2] @ (-1.2, -0.3), heading=(1.0, 0.0)
        ),
    )
    features = ImageFeatures(valid=True, object_homography=H, pushers=robots)
    return features, SelectionStatus(selection=selection, message="selected", count=1)


def _run(second_robot_seen: bool, seconds: float):
    adapter = _adapter()
    simulator = Simulator(adapter)
    context = simulator.get_mutable_context()
    features, status = _inputs(second_robot_seen)
    adapter.GetInputPort("features").FixValue(context, features)
    adapter.GetInputPort("selection").FixValue(context, status)
    adapter.GetInputPort("servo").FixValue(context, ServoOutput())
    simulator.AdvanceTo(seconds)
    phase = adapter.phase(context)
    return phase, adapter.GetOutputPort("pusher_commands").Eval(context)


def test_a_robot_seen_throughout_keeps_travelling():
    phase, commands = _run(second_robot_seen=True, seconds=LOST_TIMEOUT + 1.0)
    assert phase == Phase.TRAVEL
    assert max(commands.v) > 0.0


@pytest.mark.parametrize("seconds", [LOST_TIMEOUT - 0.5])
def test_a_robot_unseen_for_less_than_the_timeout_is_not_driven_and_turns_to_search(seconds):
    phase, commands = _run(second_robot_seen=False, seconds=seconds)
    assert phase == Phase.TRAVEL
    assert commands.v[1] == 0.0 and commands.omega[1] == SEARCH_TURN_RATE


def test_a_robot_unseen_for_longer_than_the_timeout_halts_both():
    phase, commands = _run(second_robot_seen=False, seconds=LOST_TIMEOUT + 0.5)
    assert phase == Phase.STOPPED
    assert commands.v == (0.0, 0.0) and commands.omega == (0.0, 0.0)


def _role_after(first_frames_robot_1_seen: bool) -> tuple:
    """The role in the state after 0.55 s with robot 1 seen or not (then 0.3 s seen).

    The object at (-0.5, -0.3), the target 0.9 m along +x; robot 0 at (-1.2, -0.4), robot 1
    at (-1.2, -0.7) in W, both behind the box's -x face, 0 the nearer to P_L (left of +x).
    Unseen, robot 1 reads at the image origin, W (0, 0): behind the box's far face, on P_L's
    side."""
    H = SCALE @ pose_matrix((-0.5, -0.3, 0.0))
    selection = _select(H, SCALE @ pose_matrix((0.4, -0.3, 0.0)))
    robot_0 = PusherFeatures(valid=True, position=SCALE[:2, :2] @ (-1.2, -0.4), heading=(1.0, 0))
    robot_1 = PusherFeatures(valid=True, position=SCALE[:2, :2] @ (-1.2, -0.7), heading=(1.0, 0))
    adapter = _adapter()
    simulator = Simulator(adapter)
    context = simulator.get_mutable_context()
    features = ImageFeatures(valid=True, object_homography=H, pushers=(robot_0, robot_1))
    unseen = ImageFeatures(valid=True, object_homography=H, pushers=(robot_0, PusherFeatures()))
    adapter.GetInputPort("features").FixValue(
        context, features if first_frames_robot_1_seen else unseen
    )
    adapter.GetInputPort("selection").FixValue(
        context, SelectionStatus(selection=selection, message="selected", count=1)
    )
    adapter.GetInputPort("servo").FixValue(context, ServoOutput())
    simulator.AdvanceTo(0.55)
    early = adapter.phase_state(context).role
    adapter.GetInputPort("features").FixValue(context, features)
    simulator.AdvanceTo(0.85)
    return early, adapter.phase_state(context).role


def test_the_roles_wait_until_both_robots_are_seen():
    # Seen from the start: robot 0, the nearer to P_L, takes it.
    assert _role_after(first_frames_robot_1_seen=True) == (0, 0)
    # Robot 1 unseen at first: its reading (the image origin, behind the box on P_L's side)
    # would send robot 0 round to P_R; no role is given until robot 1 is seen, and then the
    # same as above.
    assert _role_after(first_frames_robot_1_seen=False) == (None, 0)


def test_a_turn_selection_drives_each_robot_round_g_at_the_servos_rate():
    # The box at (0.1, 0) turned 20 deg, a turn selection (P_L, P_R on opposite long faces),
    # each robot at its contact position heading along the body point's velocity there; the
    # servo asks for 0.2 rad/s. Each robot gets the turn law's command, and both drive at the
    # body point's speed |omega| |contact|.
    pose = (0.1, 0.0, math.radians(20.0))
    H = SCALE @ pose_matrix(pose)
    selection = turn_selection(H, SCALE @ pose_matrix((0.1, 0.0, math.radians(110.0))), BOX, 1,
                               pusher_radius=PARAMS.radius)
    X = pose_matrix(pose)
    robots, expected = [], []
    for point, normal in ((selection.push.P_L, selection.normal_L),
                          (selection.push.P_R, selection.normal_R)):
        contact = point - PARAMS.radius * normal
        way = np.array([-contact[1], contact[0]]) / np.linalg.norm(contact)  # CCW tangent
        world = (X @ [*contact, 1.0])[:2]
        robots.append(PusherFeatures(valid=True, position=SCALE[:2, :2] @ world,
                                     heading=X[:2, :2] @ way))
        expected.append(turn_pusher_command(contact, way, contact, normal, 0.2,
                                            k_omega=PARAMS.k_omega, max_speed=PARAMS.max_speed))
    adapter = _adapter()
    context = adapter.CreateDefaultContext()
    adapter.set_phase_state(context, PhaseState(Phase.PUSH, 0, 1, None, 0.0, ""))
    adapter.GetInputPort("features").FixValue(
        context, ImageFeatures(valid=True, object_homography=H, pushers=tuple(robots)))
    adapter.GetInputPort("selection").FixValue(
        context, SelectionStatus(selection=selection, message="turn", count=1))
    adapter.GetInputPort("servo").FixValue(context, ServoOutput(
        active=True, command=ObjectCommand(0.0, 0.2, 0.0, 0.2, False, 1.0)))
    commands = adapter.GetOutputPort("pusher_commands").Eval(context)
    for robot in (0, 1):
        assert commands.v[robot] == pytest.approx(expected[robot][0], abs=1e-9)
        assert commands.omega[robot] == pytest.approx(expected[robot][1], abs=1e-9)
        speed = 0.2 * np.linalg.norm(selection.push.P_L - PARAMS.radius * selection.normal_L)
        assert commands.v[robot] == pytest.approx(speed, rel=1e-6)
        assert commands.omega[robot] == pytest.approx(0.2, abs=1e-6)
