"""The ``auto`` planner in the closed loop (projected: contact physics, exact image points):
the paper's own task stays one leg, a half turn parks by a turn in place, so does a hexagon,
a task no plan reaches ends before the robots move, and a task beyond one forward leg parks
through face switches."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.core.planning import TURN_ARC
from pushviz_drake.run import run_scenario
from pushviz_drake.scenario import Pose2d
from pushviz_drake.scenario_io import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: ``auto`` on the paper's Fig. 12 task ends this close (m, deg) to the ``paper`` run.
SAME_AS_PAPER_M, SAME_AS_PAPER_DEG = 1e-3, 0.1
#: An infeasible task: the robots may not have moved more than this (m) when it ends.
NOT_MOVED_M = 1e-3
#: The planned task below parks within the scenario's success tolerances by this time (s;
#: measured: 167 s).
PLANNED_DURATION = 300.0
#: The half turn in place parks by this time (s; measured: 50 s), G staying this near (m) to
#: its start while the object turns, which ends this near (deg) to the target's heading
#: (the servo's stop in a turn: |phi_bar| below 0.05 deg), a turn planned by at least this
#: much (deg) of the half turn.
HALF_TURN_DURATION = 200.0
TURN_DRIFT_M = 0.01
TURN_END_DEG = 0.1
TURN_SHARE_DEG = 120.0


def _fig12(mode="projected"):
    scenario = load_scenario(EXAMPLES / "khepera_fig12.yaml")
    scenario.mode = mode
    return scenario


@pytest.mark.slow
def test_the_paper_task_under_auto_is_the_paper_single_leg():
    results = {}
    for planner in ("paper", "auto"):
        scenario = _fig12()
        scenario.controller.planner = planner
        results[planner] = run_scenario(scenario)
    paper, auto = results["paper"], results["auto"]
    assert auto.metrics["success"] and paper.metrics["success"]
    assert auto.selection_message == "selected (one leg)"
    assert auto.metrics["legs"] == 1 and auto.metrics["face_switches"] == 0
    d = auto.object_poses[-1] - paper.object_poses[-1]
    assert math.hypot(d[0], d[1]) < SAME_AS_PAPER_M
    assert abs(math.degrees(d[2])) < SAME_AS_PAPER_DEG


@pytest.mark.slow
def test_a_target_half_a_turn_behind_parks_by_a_turn_in_place():
    # The box at the table's centre, its target the same place turned 180 deg: the robots on
    # opposite faces turn it about G, holding G on the pivot, and the servo stops in the
    # turn, on the target. The turn is the whole plan.
    scenario = _fig12()
    scenario.controller.planner = "auto"
    scenario.duration = HALF_TURN_DURATION
    scenario.object.initial_pose = Pose2d(0.0, 0.0, 0.0)
    scenario.object.target_pose = Pose2d(0.0, 0.0, 180.0)
    result = run_scenario(scenario)
    m = result.metrics
    assert m["success"], (m["termination"], m["final_position_error_m"], m["final_yaw_error_deg"])
    assert m["termination"] == "converged"
    records = result.manoeuvre.legs
    assert len(records) == 1 and records[0].turn
    assert math.degrees(records[0].length / TURN_ARC) > TURN_SHARE_DEG
    # G stays near the pivot all the while; the yaw ends as the servo's stop in a turn asks.
    drift = np.hypot(*(result.object_poses[:, :2] - result.object_poses[0, :2]).T)
    assert np.max(drift) < TURN_DRIFT_M
    assert m["final_yaw_error_deg"] < TURN_END_DEG


@pytest.mark.slow
@pytest.mark.parametrize("mode", [
    "projected",
    # The camera's rendered images through the ArUco extractor: minutes at 0.5x real time.
    pytest.param("rendered", marks=[pytest.mark.long, pytest.mark.timeout(1800)]),
])
def test_a_hexagon_turned_150_deg_parks_through_a_turn_and_face_switches(mode):
    # A polygon object: a hexagon of 0.3 m circumradius (three pairs of parallel faces, so it
    # can turn in place), its target 150 deg round and 0.2 m away.
    scenario = _fig12(mode)
    scenario.controller.planner = "auto"
    scenario.duration = PLANNED_DURATION
    scenario.object.shape = "polygon"
    scenario.object.vertices = [[0.3 * math.cos(a), 0.3 * math.sin(a)]
                                for a in np.radians(np.arange(0.0, 360.0, 60.0))]
    scenario.object.initial_pose = Pose2d(0.0, 0.1, 0.0)
    scenario.object.target_pose = Pose2d(0.1, -0.1, 150.0)
    result = run_scenario(scenario)
    m = result.metrics
    assert m["success"], (m["termination"], m["final_position_error_m"], m["final_yaw_error_deg"])
    assert any(r.turn for r in result.manoeuvre.legs)
    assert m["face_switches"] >= 1


@pytest.mark.slow
def test_a_start_5_cm_from_the_table_edge_parks():
    # The box stands on end with its short face 5 cm from the table's far edge (y = 0.75):
    # no pusher fits behind that face; the plan pushes the long faces first.
    scenario = _fig12()
    scenario.controller.planner = "auto"
    scenario.duration = PLANNED_DURATION
    scenario.object.initial_pose = Pose2d(0.3, 0.75 - 0.4 - 0.05, 90.0)
    scenario.object.target_pose = Pose2d(-0.2, 0.2, 180.0)
    result = run_scenario(scenario)
    m = result.metrics
    assert m["success"], (m["termination"], m["final_position_error_m"], m["final_yaw_error_deg"])
    assert m["face_switches"] >= 1
    # The first leg does not push the face at the edge (the box's +x face there: motion
    # along -x of the box).
    first = result.manoeuvre.legs[0]
    assert first.turn or first.direction[0] > -0.5


@pytest.mark.slow
def test_a_half_turn_in_a_narrow_workspace_is_infeasible_and_nothing_moves(workspace_pixels):
    # A 180 deg turn of the 0.8 x 0.4 m box on the spot, the workspace (clicked in the image)
    # a 1.1 x 0.75 m rectangle about it: the box fits with its pushers' room, but neither the
    # turn's 0.94 m disc nor any sequence of single-face pushes does.
    scenario = _fig12()
    scenario.controller.planner = "auto"
    scenario.controller.workspace_px = workspace_pixels(scenario, 0.55, 0.375)
    scenario.object.initial_pose = Pose2d(0.0, 0.0, 0.0)
    scenario.object.target_pose = Pose2d(0.0, 0.0, 180.0)
    result = run_scenario(scenario)
    assert result.termination == "infeasible"
    assert result.stop_reason == "infeasible"
    assert result.selection_message.startswith("infeasible: ")
    moved = np.linalg.norm(result.pusher_poses[-1, :, :2] - result.pusher_poses[0, :, :2], axis=1)
    assert np.max(moved) < NOT_MOVED_M
    assert result.sim_time < 2.0


@pytest.mark.slow
def test_a_task_beyond_one_forward_leg_parks_through_face_switches():
    # A target 0.25 m to the side with 90 deg of turn: well inside the turning circle of one
    # forward push (0.54 m), so the paper's single leg cannot park it.
    scenario = _fig12()
    scenario.duration = PLANNED_DURATION
    scenario.object.initial_pose = Pose2d(0.0, 0.15, 0.0)
    scenario.object.target_pose = Pose2d(0.0, -0.1, 90.0)
    paper = copy.deepcopy(scenario)
    scenario.controller.planner = "auto"
    result = run_scenario(scenario)
    m = result.metrics
    assert m["success"], (m["termination"], m["final_position_error_m"], m["final_yaw_error_deg"])
    assert m["face_switches"] >= 1
    assert m["planning_time_s"] is not None and m["planning_time_s"] < 10.0
    paper.controller.planner = "paper"
    paper.duration = 90.0
    assert not run_scenario(paper).metrics["success"]  # the paper's single leg does not park it
