"""Closed loop with the Khepera pushers (projected mode: exact image points, real physics).

What is asserted is what the pipeline does today: the approach brings both pushers to their
pushing points around the object without driving into it, and the servo then pushes the box
most of the way to its target with the right final heading. Parking within the paper's 2 cm is
not reached yet (the law (24)-(25) stalls with the goal beside the object once (43) binds).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.core.approach import Phase, point_in_polygon
from pushviz_drake.diagram import run_scenario
from pushviz_drake.scenario import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: The approach must be over (pushing started) within this simulated time (s).
APPROACH_TIME_LIMIT = 10.0
#: Object distance to its target at the end, and its yaw error (measured: 0.096 m, 0.06 deg).
FINAL_DISTANCE_LIMIT = 0.12
FINAL_YAW_LIMIT_DEG = 2.0


@pytest.fixture(scope="module")
def fig12_projected():
    scenario = load_scenario(EXAMPLES / "khepera_fig12.yaml")
    scenario.mode = "projected"
    scenario.duration = 45.0
    return run_scenario(scenario)


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_approach_reaches_the_pushing_points_without_entering_the_object(fig12_projected):
    r = fig12_projected
    phase = r.column("phase")
    pushing = np.flatnonzero(phase >= Phase.PUSH)
    assert len(pushing) > 0, "the approach never finished"
    assert r.times[pushing[0]] < APPROACH_TIME_LIMIT
    footprint = r.footprint
    radius = r.scenario.pushers.radius
    for k in range(pushing[0]):
        x, y, yaw = r.object_poses[k]
        c, s = math.cos(yaw), math.sin(yaw)
        for i in range(2):
            d = r.pusher_poses[k, i, :2] - (x, y)
            local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
            # The pusher's centre stays out of the footprint grown by its radius (less 5 mm
            # of hydroelastic compliance while it touches).
            grown = footprint * (1.0 + (radius - 0.005) / np.abs(footprint).max(axis=0))
            assert not point_in_polygon(local, grown), f"pusher {i} inside the object at {k}"


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_pushing_brings_the_box_towards_the_target(fig12_projected):
    r = fig12_projected
    target = r.scenario.object.target_pose
    start_distance = math.dist(r.object_poses[0, :2], (target.x, target.y))
    m = r.metrics
    assert start_distance > 0.6
    assert m["final_position_error_m"] < FINAL_DISTANCE_LIMIT
    assert m["final_yaw_error_deg"] < FINAL_YAW_LIMIT_DEG
    # Forward-only pushing: the object's path is not much longer than the straight line.
    assert m["object_path_length_m"] < 1.5 * start_distance
