"""The controller on footage gives the closed loop's commands, frame for frame.

The frames are those of a short rendered closed-loop run of examples/khepera_fig12.yaml,
recorded as the closed loop's feature extractor read them (``build_diagram(on_frame=...)``),
written as numbered PNGs (lossless) and fed to ``pushviz servo``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from pushviz_drake import cli
from pushviz_drake.core.approach import Phase
from pushviz_drake.diagram import build_diagram
from pushviz_drake.perception.footage import open_footage
from pushviz_drake.perception.images import load_rgb, write_png
from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario_io import load_scenario
from pushviz_drake.servo import read_servo_csv, servo_footage
from pushviz_drake.viz.video import write_frames

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: Simulated seconds: the selection is made at t = 0 and the approach drives the robots.
DURATION = 8.0
#: Commands of the footage run vs the closed loop's (the same floating-point operations).
COMMAND_ATOL = 1e-9
COMMANDS = ("phase", "v_0", "omega_0", "v_1", "omega_1")


def closed_loop_frames(scenario):
    """Run the rendered closed loop frame by frame; return the images its feature extractor
    read (one per frame, from ``build_diagram(on_frame=...)``'s CameraFrameRecorder) and the
    adapter telemetry it then held, one row per frame.

    Timing. The extractor (and the recorder, on the same events) reads the camera at its
    initialization event (frame 0) and at its periodic events t_k = k * period (offset one
    period, k >= 1); the selector, the servo and the adapter update at t_k (offset 0) and
    the commands then hold until t_{k+1}. So the telemetry is read at (k + 1/2) * period,
    after every event of t_k: the same instants at which the servo on footage reads it.
    (The run's adapter log, sampled at t_k itself, is not this: it sees the adapter before
    its update at t_k, and the features before or after the extractor's, as the rounding of
    the two event times falls.)
    """
    read = []
    built = build_diagram(scenario, on_frame=lambda t, rgb: read.append((t, rgb)))
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    built.station.set_initial_state(context, scenario)
    controller = built.controller.diagram
    controller_context = controller.GetMyContextFromRoot(context)
    telemetry = controller.GetOutputPort("adapter_telemetry")
    period = 1.0 / scenario.camera.rate_hz
    frames = int(round(scenario.duration * scenario.camera.rate_hz))
    simulator.Initialize()
    rows = []
    for k in range(frames):
        simulator.AdvanceTo((k + 0.5) * period)
        rows.append(np.array(telemetry.Eval(controller_context)))
    assert len(read) == frames
    times = np.array([t for t, _ in read])
    np.testing.assert_allclose(times, np.arange(frames) * period, atol=1e-9)
    return built.target_image, [image for _, image in read], times, np.array(rows)


@pytest.fixture(scope="module")
def fig12_footage(tmp_path_factory):
    scenario = load_scenario(EXAMPLES / "khepera_fig12.yaml")
    scenario.duration = DURATION
    target, images, times, telemetry = closed_loop_frames(scenario)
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
