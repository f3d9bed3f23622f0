"""Faults end to end (issue: robustness): each fault gives its documented outcome — the box is
parked within the scenario's tolerances, or the robots stop safely with the right status."""

import copy
from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.core.approach import Phase
from pushviz_drake.run import SETTLE_TIME, run_scenario
from pushviz_drake.scenario_io import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: Rendered runs take about 1 s of wall time per simulated second on a quiet 2-core machine;
#: the timeouts only catch a hung run, with room for a machine several times slower.
RENDERED_TIMEOUT = 1200
PROJECTED_TIMEOUT = 600
#: The leg logic whose stall recovery the re-selection tests count: the paper's one leg,
#: re-chosen from the current image after each stall.
SINGLE_LEG = "paper"
#: Dropped frames (20 %) the feature filter bridges: at most this long unseen in a run (s);
#: without the filter the Fig. 12 run is unseen for more than 1 s.
MAX_UNSEEN_WITH_FILTER = 0.5
#: How far (m) a robot may move once it is held still (the contact's give as it stops).
HELD_STILL = 0.01
#: Fig. 12 with the robot knocked off runs this long (s): the end game after the knock
#: parks the box at about 100 s.
KNOCKED_DURATION = 150.0
#: The box that cannot be moved is given up on within this (s): 10 s of pushing, and the
#: trips round it between the replans.
MAX_CANNOT_MOVE_TIME = 120.0


def _fig12(mode="projected", **faults):
    scenario = copy.deepcopy(load_scenario(EXAMPLES / "khepera_fig12.yaml"))
    scenario.mode = mode
    for name, value in faults.items():
        setattr(scenario.faults, name, value)
    return scenario


def _heavy_fig12(mass: float):
    """Fig. 12 with a box of ``mass`` (kg) and time enough for the replans (300 s)."""
    scenario = _fig12()
    scenario.object.mass = mass
    scenario.duration = 300.0
    return scenario


def _assert_parks(result):
    m, tol = result.metrics, result.scenario.success
    assert m["final_position_error_m"] < tol.position_tolerance, m
    assert m["final_yaw_error_deg"] < tol.yaw_tolerance_deg, m
    assert m["success"]


def _assert_halted(result, reason):
    m = result.metrics
    assert m["termination"] == "stopped" and m["stop_reason"] == reason, m
    # Robots stopped: no wheel command in the last frame.
    assert result.column("v_0")[-1] == 0.0 and result.column("v_1")[-1] == 0.0
    return m


@pytest.mark.slow
@pytest.mark.timeout(PROJECTED_TIMEOUT)
@pytest.mark.parametrize(
    "faults",
    [
        dict(pixel_noise_px=0.5),
        dict(drop_rate=0.2),
        dict(latency=0.3),
        # A 150 px bar crossing the whole image at 100 px/s while the robots push.
        dict(occluder_width_px=150.0, occluder_start_px=0.0, occluder_speed_px_s=100.0,
             occluder_start_time=20.0),
    ],
    ids=["pixel_noise", "dropped_frames", "latency", "passing_occluder"],
)
def test_image_point_and_frame_faults_still_park_the_box(faults):
    result = run_scenario(_fig12(**faults))
    _assert_parks(result)
    assert result.metrics["termination"] == "converged"
    if "occluder_width_px" in faults:
        assert result.metrics["unseen_s"] > 1.0  # the fault did hide things
    if "drop_rate" in faults:
        # The feature filter (controller.feature_filter, on by default) predicts through the
        # dropped frames: the robots never go without the object and each other.
        assert result.metrics["unseen_s"] < MAX_UNSEEN_WITH_FILTER


@pytest.mark.slow
@pytest.mark.timeout(PROJECTED_TIMEOUT)
def test_a_robot_hidden_for_longer_than_lost_timeout_halts_the_robots():
    # A slow bar that keeps covering the left robot as it drives along.
    scenario = _fig12(occluder_width_px=150.0, occluder_start_px=200.0,
                      occluder_speed_px_s=40.0, occluder_start_time=10.0)
    result = run_scenario(scenario)
    m = _assert_halted(result, "lost sight")
    lost_from = result.times[np.flatnonzero(result.column("seen") < 0.5)[0]]
    halted_at = result.times[np.flatnonzero(result.column("phase") == Phase.STOPPED)[0]]
    assert halted_at == pytest.approx(lost_from + scenario.controller.lost_timeout, abs=0.2)
    assert m["sim_time_s"] == pytest.approx(halted_at + SETTLE_TIME, abs=0.2)


@pytest.mark.slow
@pytest.mark.timeout(PROJECTED_TIMEOUT)
def test_the_object_out_of_sight_while_pushed_halts_the_robots_where_they_are():
    # From 20 s, while the robots push, a bar as wide as the image hides the object (and
    # them) for good: they hold still, and lost_timeout later they are halted.
    scenario = _fig12(occluder_width_px=4000.0, occluder_start_px=-1000.0,
                      occluder_speed_px_s=0.0, occluder_start_time=20.0)
    result = run_scenario(scenario)
    _assert_halted(result, "lost sight")
    phase = result.column("phase")
    assert phase[np.searchsorted(result.times, 19.9)] == Phase.PUSH
    halted_at = result.times[np.flatnonzero(phase == Phase.STOPPED)[0]]
    # The filter predicts the features through filter_timeout; lost_timeout counts from there.
    k = scenario.controller
    assert halted_at == pytest.approx(20.0 + k.filter_timeout + k.lost_timeout, abs=0.3)
    # Held still from the moment the features ran out.
    after = result.times >= 20.0 + k.filter_timeout + 0.2
    moved = np.ptp(result.pusher_poses[after][:, :, :2], axis=0).max()
    assert moved < HELD_STILL


@pytest.mark.slow
@pytest.mark.timeout(PROJECTED_TIMEOUT)
def test_no_frame_at_all_halts_the_robots_before_they_move():
    result = run_scenario(_fig12(drop_rate=1.0))
    _assert_halted(result, "lost sight")
    moved = np.abs(result.pusher_poses[-1, :, :2] - result.pusher_poses[0, :, :2]).max()
    assert moved < 1e-3


@pytest.mark.slow
@pytest.mark.timeout(PROJECTED_TIMEOUT)
def test_a_robot_knocked_off_the_box_gets_back_and_the_box_is_parked():
    # The robot closes the gap it was pushed back by (k_contact); the yaw the knock left is
    # more than the last leg's law takes out, its stall close to the target is replanned
    # into the end game (a turn in place, a short straight leg), counted in the result.
    scenario = _fig12(contact_loss_robot=0, contact_loss_start=20.0, contact_loss_duration=2.0)
    scenario.duration = KNOCKED_DURATION
    result = run_scenario(scenario)
    _assert_parks(result)
    m = result.metrics
    assert m["termination"] == "converged"
    assert m["contact_loss_s"] >= 2.0 and m["replans"] >= 1
    assert any(leg.turn for leg in result.manoeuvre.legs)


@pytest.mark.slow
@pytest.mark.timeout(PROJECTED_TIMEOUT)
def test_lower_pusher_friction_than_planned_for_is_recovered_by_reselection():
    scenario = _fig12(pusher_friction=0.4)  # the controller plans with 0.6
    scenario.controller.planner = SINGLE_LEG
    scenario.duration = 150.0
    result = run_scenario(scenario)
    _assert_parks(result)
    assert result.metrics["reselections"] >= 1


@pytest.mark.slow
@pytest.mark.timeout(PROJECTED_TIMEOUT)
def test_a_box_heavier_than_planned_is_parked():
    # 5 kg on mu = 0.3: 15 N of the robots' 16 N. The legs stall where the weaker robot's
    # share no longer moves it; the replans, and the end game close to the target, park it.
    result = run_scenario(_heavy_fig12(5.0))
    _assert_parks(result)
    m = result.metrics
    assert m["termination"] == "converged" and m["replans"] >= 1


@pytest.mark.slow
@pytest.mark.timeout(PROJECTED_TIMEOUT)
def test_a_box_too_heavy_to_push_ends_in_a_safe_stop():
    # 7 kg on mu = 0.3 needs 21 N to slide; the two robots give at most 16 N (they pivot it
    # a little at first). Once it has not moved 5 mm over 10 s of pushing, summed over the
    # replans, the robots halt with "cannot move".
    result = run_scenario(_heavy_fig12(7.0))
    m = _assert_halted(result, "cannot move")
    assert m["sim_time_s"] < MAX_CANNOT_MOVE_TIME
    pushing = result.column("phase") == Phase.PUSH
    pushed = np.count_nonzero(pushing) / result.scenario.camera.rate_hz
    assert pushed >= result.scenario.controller.cannot_move_time


@pytest.mark.slow
@pytest.mark.long  # rendered; the image faults themselves: tests/perception/test_sensor_faults.py
@pytest.mark.timeout(RENDERED_TIMEOUT)
def test_a_dark_blurred_noisy_image_still_parks_the_box_rendered():
    result = run_scenario(_fig12("rendered", brightness=0.6, blur_px=1.0, image_noise=6.0))
    _assert_parks(result)
