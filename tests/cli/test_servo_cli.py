"""`pushviz servo` on bad input: one line naming the option, exit status 2, no output; and
on a lossless video of the target image itself (rho_bar zero)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from pushviz_drake import cli
from pushviz_drake.controller import target_features
from pushviz_drake.perception.images import write_png
from pushviz_drake.scenario_io import load_scenario
from pushviz_drake.servo import read_servo_csv
from pushviz_drake.station import target_observation
from pushviz_drake.viz.video import write_frames

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SIZE = (640, 480)


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """A 640 x 480 version of the Fig. 12 scenario and its rendered target image."""
    folder = tmp_path_factory.mktemp("servo_cli")
    text = (EXAMPLES / "khepera_fig12.yaml").read_text(encoding="utf-8")
    text = text.replace("width: 1280", f"width: {SIZE[0]}").replace("height: 960",
                                                                   f"height: {SIZE[1]}")
    scenario_path = folder / "fig12_small.yaml"
    scenario_path.write_text(text, encoding="utf-8")
    target = target_observation(load_scenario(scenario_path))
    assert target.shape == (SIZE[1], SIZE[0], 3)
    target_path = folder / "target_00000.png"
    write_png(target, target_path)
    return folder, scenario_path, target, target_path


def _servo(capsys, scenario, video, target, out):
    status = cli.main(["servo", str(scenario), "--video", str(video), "--target", str(target),
                       "--out", str(out), "--quiet"])
    return status, capsys.readouterr()


def _assert_one_line_error(status, captured, out, expected):
    assert status == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pushviz: error: "), captured.err
    assert expected in lines[0], lines[0]
    assert not out.exists()


def test_an_unreadable_video(setup, tmp_path, capsys):
    folder, scenario, _, target = setup
    bad = tmp_path / "broken.mp4"
    bad.write_bytes(b"\x00garbage" * 1000)
    out = tmp_path / "out"
    _assert_one_line_error(*_servo(capsys, scenario, bad, target, out), out,
                           f"--video: {bad}: cannot read a frame")
    _assert_one_line_error(*_servo(capsys, scenario, tmp_path / "none.mp4", target, out), out,
                           "--video: ")


def test_a_video_whose_frames_differ_in_size_from_the_target(setup, tmp_path, capsys):
    folder, scenario, target_image, target = setup
    small = cv2.resize(target_image, (320, 240))
    video = tmp_path / "small.mp4"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), 10, (320, 240))
    writer.write(cv2.cvtColor(small, cv2.COLOR_RGB2BGR))
    writer.release()
    out = tmp_path / "out"
    _assert_one_line_error(*_servo(capsys, scenario, video, target, out), out,
                           f"--video: {video}: frames are 320 x 240 px, {target} 640 x 480 px")
    # A later frame of another size: nothing written either.
    frames = tmp_path / "frames"
    write_frames([target_image, small], [0.0, 0.1], frames)
    _assert_one_line_error(*_servo(capsys, scenario, frames, target, out), out,
                           "frame 1 is 320 x 240 px, the first frame 640 x 480 px")


def test_a_target_image_with_no_object(setup, tmp_path, capsys):
    folder, scenario, target_image, _ = setup
    blank = np.full_like(target_image, 90)
    target = tmp_path / "blank.png"
    write_png(blank, target)
    frames = tmp_path / "frames"
    write_frames([target_image], [0.0], frames)
    out = tmp_path / "out"
    _assert_one_line_error(*_servo(capsys, scenario, frames, target, out), out,
                           f"--target: {target}: no object detected")
    not_an_image = tmp_path / "target.png"
    not_an_image.write_text("no", encoding="utf-8")
    _assert_one_line_error(*_servo(capsys, scenario, frames, not_an_image, out), out,
                           f"--target: {not_an_image} is not a readable image file")


def test_a_robot_kind_with_feedback_is_refused(setup, tmp_path, capsys):
    folder, _, target_image, target = setup
    out = tmp_path / "out"
    _assert_one_line_error(
        *_servo(capsys, EXAMPLES / "dual_arm_fig15.yaml", folder, target, out), out,
        "robots: dual_arm: the controller on footage needs a robot kind without feedback")


def test_the_target_as_footage_has_zero_image_error(setup, tmp_path, capsys):
    """A lossless (FFV1) video of the target image itself, at its own 5 Hz: every frame's G
    is the target's, and with nothing to do (no robot in view, no motion to choose) no
    robot is driven."""
    _, scenario, target_image, target = setup
    video = tmp_path / "still.mkv"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"FFV1"), 5.0, SIZE)
    for _ in range(3):
        writer.write(cv2.cvtColor(target_image, cv2.COLOR_RGB2BGR))
    writer.release()
    out = tmp_path / "out"
    status, captured = _servo(capsys, scenario, video, target, out)
    assert status == 0, captured.err
    names, data = read_servo_csv(out / "servo.csv")
    np.testing.assert_allclose(data[:, names.index("time_s")], [0.0, 0.2, 0.4])
    assert np.all(data[:, names.index("valid")] == 1)
    G = target_features(load_scenario(scenario), target_image).centre
    np.testing.assert_allclose(data[:, [names.index("G_x"), names.index("G_y")]],
                               np.tile(G, (3, 1)), atol=1e-9)
    commands = [c for c in names if c.startswith("wheel_speeds_")]
    assert len(commands) == 4 and np.all(data[:, [names.index(c) for c in commands]] == 0.0)
    assert "3 frames at 5 Hz" in captured.out


@pytest.mark.parametrize(("option", "value", "expected"), [
    ("--rate-hz", "0", "--rate-hz: must be positive"),
    ("--max-frames", "0", "--max-frames: must be at least 1"),
])
def test_bad_numbers(setup, tmp_path, capsys, option, value, expected):
    folder, scenario, _, target = setup
    out = tmp_path / "out"
    status = cli.main(["servo", str(scenario), "--video", str(folder), "--target", str(target),
                       "--out", str(out), option, value])
    _assert_one_line_error(status, capsys.readouterr(), out, expected)
