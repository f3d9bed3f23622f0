"""The Khepera system end to end: the paper's three experiments and three cameras rendered
(RGB images through the OpenCV extractor), more starts projected (exact image points), all
with real contact physics and the same controller settings; judged against ground truth.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.core.approach import Phase
from pushviz_drake.core.polygon import point_in_polygon
from pushviz_drake.run import run_scenario
from pushviz_drake.scenario import Pose2d
from pushviz_drake.scenario_io import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: The approach must be over (pushing started) within this simulated time (s).
APPROACH_TIME_LIMIT = 12.0
#: Forward-only pushing: the object's path stays close to the straight line.
PATH_RATIO_LIMIT = 1.3
#: Rendered runs take about 1.4 s of wall time per simulated second on a quiet 2-core machine;
#: the timeouts only catch a hung run, with room for a machine several times slower.
RENDERED_TIMEOUT = 1200
PROJECTED_TIMEOUT = 600
#: The leg logic the starts below were measured with: the paper's one leg (direction and points
#: chosen once, re-chosen only after a stall). Their expected outcomes (a path within
#: PATH_RATIO_LIMIT of the straight line, the >= 90 deg turns crossing the table, the plain
#: law's stall) are that mode's, so they name it rather than take the default.
SINGLE_LEG = "paper"

_CACHE: dict = {}


def _run(key, scenario):
    if key not in _CACHE:
        _CACHE[key] = run_scenario(scenario)
    return _CACHE[key]


def _paper(name: str):
    return load_scenario(EXAMPLES / f"{name}.yaml")


def _with_camera(name: str):
    scenario = _paper("khepera_fig12")
    scenario.name = f"khepera_fig12_{name}"
    scenario.camera = dataclasses.replace(scenario.camera, **CAMERAS[name])
    return scenario


#: Cameras other than the examples' one (fx = fy from a 55 deg field of view, centred).
CAMERAS = {
    # fx != fy and a principal point 30 px right and 40 px below the centre.
    "anisotropic_offcentre": dict(fx=900.0, fy=800.0, cx=610.0, cy=520.0),
    # Strongly oblique: 30 deg above the table plane, from the front right corner.
    "oblique": dict(position=[1.1, -1.1, 0.9]),
}

#: A camera that sees the whole 2 x 1.5 m table, for the starts that need all of it.
WHOLE_TABLE = dict(position=[0.0, -0.5, 1.7], fov_y_deg=65.0)

#: More starts (projected mode): (initial pose, target pose, left and right robot start).
STARTS = {
    "far_left": ((-0.45, 0.10, 108), (0.3, 0.1, 90), (-0.9, 0.35), (-0.9, -0.1)),
    "rotated_minus_28": ((-0.17, 0.07, 62), (0.3, 0.1, 90), (-0.75, 0.3), (-0.7, -0.2)),
    "short_push": ((-0.08, 0.13, 83), (0.3, 0.1, 90), (-0.6, 0.35), (-0.6, -0.15)),
    "straight": ((-0.28, 0.15, 84), (0.3, 0.1, 90), (-0.8, 0.35), (-0.8, -0.1)),
    # The target lies behind the object as the examples push it: the other long face.
    "target_behind": ((0.4, 0.1, 95), (-0.3, 0.1, 90), (0.8, 0.3), (0.75, -0.2)),
    "target_behind_2": ((0.35, 0.25, 80), (-0.3, 0.1, 90), (0.85, 0.45), (0.8, 0.05)),
    # |phi| >= 90 deg: a forward-only push turns at least depth / mu (0.54 m here, see
    # core.selection), so these cross the table diagonally, under the whole-table camera.
    "phi_minus_92": ((-0.56, 0.35, 1), (0.67, -0.26, 93), (-0.1, 0.68), (0.0, 0.45)),
    "phi_plus_92": ((-0.56, -0.35, -1), (0.67, 0.26, -93), (0.0, -0.45), (-0.1, -0.68)),
}
#: The starts that need the whole table in view.
WHOLE_TABLE_STARTS = {"phi_minus_92", "phi_plus_92", "phi_minus_95"}


def _start(name: str, initial=None, target=None, left=None, right=None, mode="projected"):
    if initial is None:
        initial, target, left, right = STARTS[name]
    scenario = copy.deepcopy(_paper("khepera_fig12"))
    scenario.name = name
    scenario.mode = mode
    scenario.controller.planner = SINGLE_LEG
    if name in WHOLE_TABLE_STARTS:
        scenario.camera = dataclasses.replace(scenario.camera, **WHOLE_TABLE)
    scenario.object.initial_pose = Pose2d(*initial)
    scenario.object.target_pose = Pose2d(*target)
    scenario.pushers.left_start = Pose2d(*left, 0.0)
    scenario.pushers.right_start = Pose2d(*right, 0.0)
    return scenario


def _assert_parks(result):
    m, tol = result.metrics, result.scenario.success
    assert m["converged"], f"{m['name']}: the servo never reported convergence"
    assert m["final_position_error_m"] < tol.position_tolerance, m
    assert m["final_yaw_error_deg"] < tol.yaw_tolerance_deg, m
    target = result.scenario.object.target_pose
    straight = math.dist(result.object_poses[0, :2], (target.x, target.y))
    assert m["object_path_length_m"] < PATH_RATIO_LIMIT * straight, m


def _assert_clean_approach(result):
    phase = result.column("phase")
    pushing = np.flatnonzero(phase >= Phase.PUSH)
    assert len(pushing) > 0, "the approach never finished"
    assert result.times[pushing[0]] < APPROACH_TIME_LIMIT
    footprint, radius = result.footprint, result.scenario.pushers.radius
    for k in np.flatnonzero(phase != Phase.PUSH):
        x, y, yaw = result.object_poses[k]
        c, s = math.cos(yaw), math.sin(yaw)
        for i in range(2):
            d = result.pusher_poses[k, i, :2] - (x, y)
            local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
            # The robot's centre stays out of the footprint grown by its radius (less 5 mm of
            # hydroelastic compliance while it touches).
            grown = footprint * (1.0 + (radius - 0.005) / np.abs(footprint).max(axis=0))
            assert not point_in_polygon(local, grown), f"robot {i} inside the object at {k}"


@pytest.mark.slow
@pytest.mark.timeout(RENDERED_TIMEOUT)
@pytest.mark.parametrize("name", [
    "khepera_fig12",  # the default suite's one rendered Khepera run
    pytest.param("khepera_fig13", marks=pytest.mark.long),
    pytest.param("khepera_fig14", marks=pytest.mark.long),
])
def test_paper_experiment_parks_the_box_rendered(name):
    result = _run(name, _paper(name))
    assert result.scenario.mode == "rendered"
    _assert_parks(result)
    _assert_clean_approach(result)


@pytest.mark.slow
@pytest.mark.timeout(RENDERED_TIMEOUT)
@pytest.mark.parametrize("mode", ["projected", pytest.param("rendered", marks=pytest.mark.long)])
@pytest.mark.parametrize("camera", sorted(CAMERAS))
def test_other_cameras_park_the_box(camera, mode):
    scenario = _with_camera(camera)
    scenario.mode = mode
    result = _run(f"{camera}-{mode}", scenario)
    assert result.scenario.mode == mode
    _assert_parks(result)


@pytest.mark.slow
@pytest.mark.timeout(PROJECTED_TIMEOUT)
@pytest.mark.parametrize("name", sorted(STARTS))
def test_more_starts_park_the_box_projected(name):
    result = _run(name, _start(name))
    _assert_parks(result)
    _assert_clean_approach(result)


@pytest.mark.slow
@pytest.mark.long  # the 92 deg starts run projected in the default suite
@pytest.mark.timeout(RENDERED_TIMEOUT)
def test_a_start_95_deg_off_parks_the_box_rendered():
    scenario = _start(
        "phi_minus_95", (-0.6, 0.33, 5), (0.6, -0.3, 100), (-0.2, 0.68), (0.0, 0.45), "rendered"
    )
    result = _run("phi_minus_95", scenario)
    _assert_parks(result)
    _assert_clean_approach(result)


def _stalling_start(max_reselections: int):
    """A short-face push from 20 deg to 0 deg: (43) binds and the law stalls 7 cm beside the
    goal (measured), alpha_bar running to 90 deg."""
    scenario = copy.deepcopy(_paper("khepera_fig12"))
    scenario.name = f"stalling_start_{max_reselections}"
    scenario.mode = "projected"
    scenario.duration = 160.0
    scenario.object.initial_pose = Pose2d(-0.35, 0.2, 20.0)
    scenario.object.target_pose = Pose2d(0.3, 0.1, 0.0)
    scenario.pushers.left_start = Pose2d(-0.85, 0.35, 0.0)
    scenario.pushers.right_start = Pose2d(-0.85, 0.0, 0.0)
    scenario.controller.max_reselections = max_reselections
    scenario.controller.planner = SINGLE_LEG
    return scenario


@pytest.mark.slow
@pytest.mark.timeout(PROJECTED_TIMEOUT)
def test_the_plain_law_stalls_and_the_recovered_run_parks_the_box():
    plain = _run("plain", _stalling_start(0))
    assert plain.metrics["termination"] == "stopped"
    assert plain.metrics["reselections"] == 0
    assert plain.metrics["final_position_error_m"] > 0.04
    recovered = _run("recovered", _stalling_start(3))
    assert recovered.metrics["reselections"] >= 1
    _assert_parks(recovered)
    _assert_clean_approach(recovered)
