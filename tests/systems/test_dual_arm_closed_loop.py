"""The dual-arm system end to end: the paper's experiment (Sec. 6.3.2) and more starts, real
contact physics, the same controller settings; judged against ground truth, with the arms'
contacts and joint positions checked from the plant."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.core.approach import Phase
from pushviz_drake.run import run_scenario
from pushviz_drake.scenario import Pose2d
from pushviz_drake.scenario_io import load_scenario
from pushviz_drake.scene.dual_arm import joint_limits, velocity_limits

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: The approach (home -> standoff -> contact height -> contact) is over within this time (s).
APPROACH_TIME_LIMIT = 10.0

def _paper(mode: str):
    scenario = load_scenario(EXAMPLES / "dual_arm_fig15.yaml")
    scenario.mode = mode
    return scenario


def _assert_parks(result):
    m, tol = result.metrics, result.scenario.success
    assert m["final_position_error_m"] < tol.position_tolerance, m
    assert m["final_yaw_error_deg"] < tol.yaw_tolerance_deg, m


def _assert_arms_clean(result):
    """No arm touched itself, the other arm, the torso, the table, or the object other than
    with a finger tip, and no joint left its position or velocity limits, at any plant step."""
    assert result.arm_contacts is not None and len(result.arm_contacts) > 100
    assert result.arm_contacts.max() == 0, result.arm_contacts.max(axis=0)
    lower, upper = joint_limits()
    q = result.arm_states[:, :, :7]
    assert np.all(q >= lower) and np.all(q <= upper)
    speeds = np.abs(result.arm_states[:, :, 7:])
    assert np.all(speeds <= velocity_limits()), np.degrees(speeds.max(axis=(0, 1)))
    pushing = np.flatnonzero(result.column("phase") >= Phase.PUSH)
    assert len(pushing) > 0 and result.times[pushing[0]] < APPROACH_TIME_LIMIT


#: More starts (initial pose, target pose) with their first image state for this camera
#: (rho_bar px, alpha_bar deg, phi_bar deg). ``turn_left_45`` needs the box turned by 45 deg:
#: the limit (43) lets it turn no tighter than the lever arm |r_L| = 0.29 m, so the start
#: sits on a 0.30 m arc through the target, tangent to the target's motion direction, 45 deg
#: before it (then alpha_bar ~ phi_bar / 2, which the law follows). A shorter path (0.165 m
#: from start to target for 45 deg) leaves several degrees of yaw; the box's near corner at
#: the start is 4 mm from the table's edge, and the left tip 0.71 m from its arm's base.
STARTS = {
    "straight": ((0.0, -0.07, 0.0), (0.0, 0.14, 0.0)),  # 121.5 px, 0, 0
    "s_curve": ((0.05, -0.07, -10.0), (-0.03, 0.14, 5.0)),  # 131.7 px, -32.5, -14.9
    "turn_left_20": ((-0.04, -0.07, -12.0), (0.02, 0.14, 8.0)),  # 127.4 px, 4.1, -22.6
    "turn_left_45": ((-0.068, -0.042, -45.0), (0.02, 0.17, 0.0)),  # 133.2 px, -22.6, -47.7
}
#: The first image's |phi_bar| of ``turn_left_45`` is at least this (deg).
LARGE_PHI_DEG = 45.0
#: The paper's initial image state (Sec. 6.3.2): rho_bar (px), alpha_bar, phi_bar (deg), and
#: how closely the first image (rendered or projected) must give it.
PAPER_STATE = (127.0, -10.0, 10.0)
PAPER_STATE_TOLERANCE = (2.0, 0.5, 0.5)


def _start(name, mode):
    scenario = _paper(mode)
    if name != "paper":
        initial, target = STARTS[name]
        scenario.name = name
        scenario.object.initial_pose = Pose2d(*initial)
        scenario.object.target_pose = Pose2d(*target)
    return scenario


def _assert_paper_state(result):
    """The first image gives the paper's initial state (Sec. 6.3.2)."""
    off = np.abs(np.subtract(_first_state(result), PAPER_STATE))
    assert np.all(off <= PAPER_STATE_TOLERANCE), _first_state(result)


def _first_state(result):
    first = np.flatnonzero(result.column("active") > 0)[0]
    return (
        result.column("rho_bar")[first],
        np.degrees(result.column("alpha_bar")[first]),
        np.degrees(result.column("phi_bar")[first]),
    )


#: Each start in each mode. A rendered run renders 2600 to 2800 frames of 1024 x 768 at 25 Hz
#: in software: about 10 minutes of wall time beside the default suite's other worker, a
#: projected one about 2. The default suite runs the paper's experiment and the large turn
#: projected, and the first seconds of the paper's experiment rendered
#: (:func:`test_rendered_features_push_the_box_as_the_exact_projection_does`); every other start
#: and mode, and the second camera, are ``long`` tests (``pytest -m long``).
DEFAULT_RUNS = {("paper", "projected"), ("turn_left_45", "projected")}
RUNS = [
    pytest.param(name, mode, marks=() if (name, mode) in DEFAULT_RUNS else pytest.mark.long,
                 id=f"{name}-{mode}")
    for name in ("paper", *sorted(STARTS)) for mode in ("rendered", "projected")
]


@pytest.mark.slow
@pytest.mark.timeout(2400)
@pytest.mark.parametrize(("name", "mode"), RUNS)
def test_each_start_parks_the_box(name, mode):
    """The paper's experiment and more starts; rendered, the OpenCV extractor works while the
    arms hide part of the box."""
    result = run_scenario(_start(name, mode))
    assert result.scenario.mode == mode
    if name == "paper":
        _assert_paper_state(result)
    if name == "turn_left_45":
        assert abs(_first_state(result)[2]) >= LARGE_PHI_DEG
    _assert_parks(result)
    _assert_arms_clean(result)


#: A second camera: fx != fy and an off-centre principal point, same pose.
SECOND_CAMERA = dict(fx=1000.0, fy=880.0, cx=540.0, cy=370.0)


@pytest.mark.slow
@pytest.mark.timeout(2400)
@pytest.mark.long  # the paper's camera parks it in the default suite
@pytest.mark.parametrize("mode", ["projected", "rendered"])
def test_the_same_settings_park_the_box_under_a_camera_with_fx_not_fy(mode):
    scenario = _paper(mode)
    scenario.name = "dual_arm_fig15_anisotropic"
    scenario.camera.fx, scenario.camera.fy = SECOND_CAMERA["fx"], SECOND_CAMERA["fy"]
    scenario.camera.cx, scenario.camera.cy = SECOND_CAMERA["cx"], SECOND_CAMERA["cy"]
    result = run_scenario(scenario)
    _assert_parks(result)
    _assert_arms_clean(result)


#: The rendered check's length (s): the approach (about 5 s) and 10 s of pushing with the arms
#: over the box's near markers.
RENDERED_CHECK_DURATION = 15.0
#: Over it the box must move at least this far (m) in the projected run, and the rendered
#: run's box stay this close (m, deg) to the projected run's at every logged step (measured
#: over 30 s: 0.15 mm and 0.09 deg apart, 0.12 m pushed).
RENDERED_CHECK_MIN_TRAVEL = 0.04
RENDERED_POSITION_TOLERANCE = 0.002
RENDERED_YAW_TOLERANCE_DEG = 0.5


@pytest.mark.slow
@pytest.mark.timeout(1800)
def test_rendered_features_push_the_box_as_the_exact_projection_does():
    """The OpenCV extractor on the rendered images, with the arms hiding part of the box,
    drives the arms as the exact image points do: the paper's first image state, all
    features seen while pushing, and the same box poses (the whole rendered run is
    ``test_each_start_parks_the_box[paper-rendered]``, a ``long`` test)."""
    results = {}
    for mode in ("projected", "rendered"):
        scenario = _paper(mode)
        scenario.duration = RENDERED_CHECK_DURATION
        results[mode] = run_scenario(scenario)
    projected, rendered = results["projected"], results["rendered"]
    _assert_paper_state(rendered)
    _assert_arms_clean(rendered)
    pushing = np.flatnonzero(rendered.column("phase") >= Phase.PUSH)
    assert np.all(rendered.column("seen")[pushing] > 0.5), "a feature was lost while pushing"
    travel = np.linalg.norm(projected.object_poses[-1, :2] - projected.object_poses[0, :2])
    assert travel >= RENDERED_CHECK_MIN_TRAVEL, travel
    n = min(len(projected.times), len(rendered.times))
    np.testing.assert_allclose(rendered.times[:n], projected.times[:n])
    apart = np.linalg.norm(rendered.object_poses[:n, :2] - projected.object_poses[:n, :2], axis=1)
    turned = np.degrees(np.abs(rendered.object_poses[:n, 2] - projected.object_poses[:n, 2]))
    assert apart.max() < RENDERED_POSITION_TOLERANCE, apart.max()
    assert turned.max() < RENDERED_YAW_TOLERANCE_DEG, turned.max()
