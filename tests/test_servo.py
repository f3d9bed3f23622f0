"""The controller on footage gives the closed loop's commands, frame for frame.

The frames are those of a short rendered closed-loop run of examples/khepera_fig12.yaml,
recorded as the closed loop's feature extractor read them (``build_diagram(on_frame=...)``),
written as numbered PNGs (lossless) and fed to ``pushviz servo``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pushviz_drake import cli
from pushviz_drake.core.approach import Phase
from pushviz_drake.perception.footage import open_footage
from pushviz_drake.perception.images import load_rgb, write_png
from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario_io import load_scenario
from pushviz_drake.servo import closed_loop_footage, read_servo_csv, servo_footage
from pushviz_drake.viz.video import write_frames

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: Simulated seconds: the selection is made at t = 0 and the approach drives the robots.
DURATION = 8.0
#: Commands of the footage run vs the closed loop's (the same floating-point operations).
COMMAND_ATOL = 1e-9
COMMANDS = ("phase", "v_0", "omega_0", "v_1", "omega_1")


@pytest.fixture(scope="module")
def fig12_footage(tmp_path_factory):
    scenario = load_scenario(EXAMPLES / "khepera_fig12.yaml")
    scenario.duration = DURATION
    target, images, times, telemetry = closed_loop_footage(scenario)
    period = 1.0 / scenario.camera.rate_hz
    assert len(images) == round(DURATION / period)
    np.testing.assert_allclose(times, np.arange(len(images)) * period, atol=1e-9)
    folder = tmp_path_factory.mktemp("fig12_frames")
    write_frames(images, times, folder / "frames")
    write_png(target, folder / "target.png")
    return scenario, folder, images, telemetry


def _columns(scenario, telemetry, names):
    columns = robot_kind(scenario).telemetry_columns
    return telemetry[:, [columns.index(c) for c in names]]


def test_servo_on_rendered_frames_gives_the_closed_loop_commands(fig12_footage, tmp_path):
    scenario, folder, images, telemetry = fig12_footage
    phases = _columns(scenario, telemetry, ["phase"])[:, 0]
    v = _columns(scenario, telemetry, ["v_0", "v_1"])
    # The run is worth comparing: the robots drive, and the phases change.
    assert np.abs(v).max() > 0.02
    assert phases[0] == Phase.TRAVEL and len(set(phases)) >= 2

    out = tmp_path / "out"
    status = cli.main(["servo", str(EXAMPLES / "khepera_fig12.yaml"), "--video",
                       str(folder / "frames"), "--target", str(folder / "target.png"),
                       "--out", str(out), "--quiet"])
    assert status == 0
    names, data = read_servo_csv(out / "servo.csv")
    assert data.shape[0] == len(images)
    np.testing.assert_allclose(data[:, names.index("time_s")], np.arange(len(images)) * 0.1)
    footage = data[:, [names.index(c) for c in COMMANDS]]
    np.testing.assert_allclose(footage, _columns(scenario, telemetry, COMMANDS), rtol=0,
                               atol=COMMAND_ATOL)
    # The wheel-speed command ports agree with the unicycle commands (v, omega) in the CSV.
    p = scenario.pushers
    left = (data[:, names.index("v_0")]
            - 0.5 * p.axle_length * data[:, names.index("omega_0")]) / p.wheel_radius
    np.testing.assert_allclose(data[:, names.index("wheel_speeds_0_0")], left, atol=1e-12)
    assert np.all(data[:, names.index("valid")] == 1)
    assert np.all(np.isfinite(data[:, names.index("rho_bar")]))

    # The annotated video: one frame per input frame, at the footage's rate, and the goal
    # contour (magenta) drawn where the first frame had no magenta.
    annotated = open_footage(out / "servo.mp4")
    assert annotated.rate_hz == pytest.approx(10.0)
    assert annotated.size == (images[0].shape[1], images[0].shape[0])
    first = next(annotated.frames())[2].astype(int)
    magenta = (first[..., 0] > 200) & (first[..., 1] < 80) & (first[..., 2] > 200)
    original = images[0].astype(int)
    was = (original[..., 0] > 200) & (original[..., 1] < 80) & (original[..., 2] > 200)
    assert magenta.sum() > 500 and was.sum() < 50


def test_the_python_api_calls_back_per_frame_and_stops(fig12_footage):
    scenario, folder, images, telemetry = fig12_footage
    seen = []

    def on_frame(frame, image):
        seen.append((frame.index, frame.commands["wheel_speeds_1"].copy()))
        return frame.index == 4  # stop after five frames

    frames = servo_footage(scenario, images,
                           target_image=load_rgb(folder / "target.png"), on_frame=on_frame)
    assert [k for k, _ in seen] == [0, 1, 2, 3, 4] and len(frames) == 5
    np.testing.assert_allclose([f.adapter_telemetry["v_1"] for f in frames],
                               _columns(scenario, telemetry, ["v_1"])[:5, 0], atol=COMMAND_ATOL)
