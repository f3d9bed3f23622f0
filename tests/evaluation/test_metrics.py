"""Run metrics against hand-computed cases."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from pushviz_drake.core.approach import Phase
from pushviz_drake.evaluation.metrics import (
    CONTACT_GAP,
    body_point_path,
    contact_loss_time,
    dubins_bound,
    path_length,
    pose_errors,
)

SQUARE = np.array([[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]])
RADIUS = 0.05


def test_pose_errors_wrap_the_yaw():
    position, yaw = pose_errors((1.0, 2.0, math.radians(179)), (1.3, 2.4, math.radians(-179)))
    assert position == pytest.approx(0.5)
    assert math.degrees(yaw) == pytest.approx(2.0)


def test_path_length_of_a_polyline():
    assert path_length([[0, 0], [3, 4], [3, 0]]) == pytest.approx(9.0)
    assert path_length([[1, 1]]) == 0.0


def test_body_point_path_turns_with_the_body():
    poses = [(0.0, 0.0, 0.0), (1.0, 0.0, math.pi / 2)]
    np.testing.assert_allclose(body_point_path(poses, (0.0, 0.3)), [[0.0, 0.3], [0.7, 0.0]],
                               atol=1e-12)


def test_contact_loss_counts_push_frames_with_a_robot_off_the_object():
    times = np.arange(5) * 0.1
    phases = [Phase.TRAVEL, Phase.PUSH, Phase.PUSH, Phase.PUSH, Phase.DONE]
    objects = np.zeros((5, 3))
    touching = (0.0, -0.2 - RADIUS, math.pi / 2)  # body touching the bottom face
    away = (0.0, -0.2 - RADIUS - 2 * CONTACT_GAP, math.pi / 2)
    pushers = np.array([
        [away, away],  # travelling: not counted
        [touching, touching],
        [touching, away],  # one robot off: counted once
        [away, away],  # both off: counted once
        [away, away],  # done: not counted
    ])
    lost = contact_loss_time(times, phases, objects, pushers, SQUARE, RADIUS)
    assert lost == pytest.approx(0.2)


def test_contact_loss_follows_the_object_pose():
    # Object turned by 90 deg and moved: the robot touches its (turned) face.
    objects = np.array([[1.0, 1.0, math.pi / 2]] * 2)
    pushers = np.array([[[1.0 + 0.2 + RADIUS, 1.0, math.pi]] * 2] * 2)
    assert contact_loss_time([0, 0.1], [Phase.PUSH] * 2, objects, pushers, SQUARE, RADIUS) == 0


def test_dubins_bound_of_a_straight_push_is_the_distance():
    # Push along body +y from G = (0, 0) to (0, 1.2) with the same yaw: M 0.25 behind G.
    selection = SimpleNamespace(y_O=np.array([0.0, 1.0]), reference=np.array([0.0, -0.25]),
                                sliding_radius=0.5)
    assert dubins_bound((0, 0, 0), (0, 1.2, 0), selection) == pytest.approx(1.2)


def test_dubins_bound_of_a_quarter_turn():
    # M starts at the origin heading +x (body +y, yaw -90 deg) and must end at (R, R) heading
    # +y: a quarter circle of radius R.
    R = 0.5
    selection = SimpleNamespace(y_O=np.array([0.0, 1.0]), reference=np.zeros(2),
                                sliding_radius=R)
    start, goal = (0.0, 0.0, -math.pi / 2), (R, R, 0.0)
    assert dubins_bound(start, goal, selection) == pytest.approx(math.pi * R / 2)


def test_the_dubins_ratio_is_left_out_after_a_reselection():
    """A run that re-selected pushed in several directions: no one Dubins bound applies."""
    import dataclasses
    from pathlib import Path

    from pushviz_drake.evaluation.metrics import run_metrics
    from pushviz_drake.run import run_scenario
    from pushviz_drake.scenario_io import load_scenario

    scenario = load_scenario(Path(__file__).resolve().parents[2] / "examples/khepera_fig12.yaml")
    scenario.mode = "kinematic"
    result = run_scenario(scenario)
    assert result.selections == 1
    m = result.metrics
    assert m["path_ratio"] == pytest.approx(m["reference_path_length_m"] / m["dubins_length_m"])
    assert 1.0 <= m["path_ratio"] < 1.05
    again = run_metrics(dataclasses.replace(result, selections=2))
    assert again["reselections"] == 1
    assert again["path_ratio"] is None and again["dubins_length_m"] is None
