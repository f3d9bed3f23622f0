"""`pushviz snapshot`: the rendered target image, and a run steering to it."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.cli import main
from pushviz_drake.perception.images import load_rgb
from pushviz_drake.run import run_scenario
from pushviz_drake.scenario_io import load_scenario
from pushviz_drake.station import initial_image, target_observation

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FIG12 = EXAMPLES / "khepera_fig12.yaml"
#: How close the run steering to the snapshot must park to the run steering to target_pose
#: (the issue's 2 mm; measured: 0.04 mm in projected mode).
SAME_PARKING_M = 0.002


def _snapshot(tmp_path, *options) -> np.ndarray:
    out = tmp_path / "snap.png"
    assert main(["snapshot", str(FIG12), "-o", str(out), *options]) == 0
    return load_rgb(out)


def test_default_snapshot_is_the_runs_own_target_image(tmp_path):
    scenario = load_scenario(FIG12)
    target = _snapshot(tmp_path)
    np.testing.assert_array_equal(target, target_observation(scenario))
    first = _snapshot(tmp_path, "--pose", "initial")  # robots shown by default
    np.testing.assert_array_equal(first, initial_image(scenario))
    # The object moved between the two images (the table is the same elsewhere).
    changed = np.abs(target.astype(int) - first.astype(int)).max(axis=-1) > 30
    assert 0.02 < changed.mean() < 0.5
    # The target pose with the robots differs from the plain target image only where the
    # robots stand: two small discs.
    with_robots = _snapshot(tmp_path, "--robots")
    robots = np.abs(with_robots.astype(int) - target.astype(int)).max(axis=-1) > 30
    assert 0.0005 < robots.mean() < 0.02


def _parked(scenario) -> np.ndarray:
    result = run_scenario(scenario)
    assert result.metrics["success"], result.metrics
    return result.object_poses[-1]


def _with_target_image(scenario, path):
    return dataclasses.replace(
        scenario, object=dataclasses.replace(scenario.object, target_image=str(path)))


@pytest.mark.timeout(120)
def test_projected_run_to_the_snapshot_parks_like_the_run_to_target_pose(tmp_path):
    """Projected mode extracts the target from the PNG with OpenCV (the rendered path) and the
    current features by exact projection, so this also checks that the snapshot encodes the
    target pose: the two runs (about 8 s each) park within SAME_PARKING_M."""
    _snapshot(tmp_path)
    scenario = dataclasses.replace(load_scenario(FIG12), mode="projected")
    by_pose = _parked(scenario)
    by_image = _parked(_with_target_image(scenario, tmp_path / "snap.png"))
    assert np.linalg.norm(by_image[:2] - by_pose[:2]) < SAME_PARKING_M
    assert abs(np.degrees(by_image[2] - by_pose[2])) < 0.1


@pytest.mark.long
@pytest.mark.timeout(600)
def test_rendered_run_to_the_snapshot_parks_like_the_run_to_target_pose(tmp_path):
    """The Fig. 12 run, rendered (about 50 s wall each)."""
    _snapshot(tmp_path)
    scenario = load_scenario(FIG12)
    by_pose = _parked(scenario)
    by_image = _parked(_with_target_image(scenario, tmp_path / "snap.png"))
    assert np.linalg.norm(by_image[:2] - by_pose[:2]) < SAME_PARKING_M


@pytest.mark.parametrize(
    ("case", "needle"),
    [
        ("missing-scenario", "no such scenario file"),
        ("not-png", "--output:"),
        ("target-out-of-view", "object.target_pose: not entirely inside the camera's image"),
        ("initial-out-of-view", "object.initial_pose: not entirely inside"),
        ("unwritable", "--output: cannot write"),
    ],
)
def test_bad_input_is_one_line_and_no_file(tmp_path, capfd, case, needle):
    text = FIG12.read_text()
    if case.endswith("out-of-view"):  # a narrow view: neither pose is entirely in it
        text = re.sub(r"fov_y_deg: 55", "fov_y_deg: 20", text)
    scenario = tmp_path / "s.yaml"
    scenario.write_text(text)
    out = tmp_path / "out" / "snap.png"
    argv = ["snapshot", str(scenario), "-o", str(out)]
    if case == "missing-scenario":
        argv[1] = str(tmp_path / "missing.yaml")
    elif case == "not-png":
        argv[-1] = str(tmp_path / "snap.jpg")
    elif case == "initial-out-of-view":
        argv += ["--pose", "initial"]
    elif case == "unwritable":
        (tmp_path / "file").write_text("")
        argv[-1] = str(tmp_path / "file" / "snap.png")
    code = main(argv)
    err = capfd.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("pushviz: error: ") and needle in err[0], err
    assert sorted(p.name for p in tmp_path.rglob("*")) == sorted(
        ["s.yaml"] + (["file"] if case == "unwritable" else []))
