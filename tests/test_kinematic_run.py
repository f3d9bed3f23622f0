"""mode: kinematic — the controller math on the unicycle (7): the paper's experiments park,
the path is close to the Dubins bound, and a run repeats bit for bit."""

import json
from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.run import run_scenario
from pushviz_drake.scenario_io import load_scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: The reference point's path may exceed the shortest forward-only path by this factor.
PATH_RATIO_LIMIT = 1.2


def _kinematic(name):
    scenario = load_scenario(EXAMPLES / f"{name}.yaml")
    scenario.mode = "kinematic"
    # One forward leg, as the paper: the path is judged against the forward-only (Dubins) bound.
    scenario.controller.planner = "paper"
    return run_scenario(scenario)


@pytest.mark.parametrize("name", ["khepera_fig12", "khepera_fig13", "khepera_fig14"])
def test_paper_experiments_park_in_kinematic_mode(name):
    result = _kinematic(name)
    m, tol = result.metrics, result.scenario.success
    assert m["mode"] == "kinematic" and m["termination"] == "converged"
    assert m["final_position_error_m"] < tol.position_tolerance
    assert m["final_yaw_error_deg"] < tol.yaw_tolerance_deg
    # No shorter than the shortest forward-only path (up to the path's sampling), and not
    # much longer.
    assert 1.0 - 1e-3 < m["path_ratio"] < PATH_RATIO_LIMIT
    assert m["contact_loss_s"] == 0.0
    # No robots are simulated: both are drawn at their contacts, carried rigidly with the
    # object, outside its footprint.
    gaps = np.linalg.norm(result.pusher_poses[:, :, :2] - result.object_poses[:, None, :2], axis=2)
    assert np.ptp(gaps, axis=0).max() < 1e-9
    assert gaps.min() > 0.5 * min(result.scenario.object.size) + result.scenario.pushers.radius


def test_kinematic_runs_repeat_bit_for_bit():
    first, second = (_kinematic("khepera_fig13").metrics for _ in range(2))
    for m in (first, second):
        m.pop("wall_time_s")
    assert json.dumps(first, sort_keys=True) == json.dumps(second, sort_keys=True)


def test_stacked_pose_compositions_equal_the_per_pose_ones_bit_for_bit():
    from pushviz_drake.kinematic_run import _compose, _compose_all, _pose_matrices

    rng = np.random.default_rng(3)
    poses = np.column_stack(
        [rng.uniform(-1.0, 1.0, (400, 2)), rng.uniform(-np.pi, np.pi, 400)]
    )
    point = np.array([0.137, -0.291])
    expected = np.array([_compose(pose, point) for pose in poses])
    assert np.array_equal(_compose_all(_pose_matrices(poses), point), expected)
