"""Camera footage: the video and frames formats, and `pushviz run --video/--frames`."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.cli import main
from pushviz_drake.perception.footage import FootageError, open_footage
from pushviz_drake.viz.video import (
    FRAMES_CSV,
    VideoError,
    VideoWriter,
    read_times,
    times_path,
    write_frames,
    write_video,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FIG12 = EXAMPLES / "khepera_fig12.yaml"
#: mp4v is lossy: the largest mean absolute difference (grey levels per channel) allowed
#: between a decoded frame and the recorded one (measured on the Fig. 12 camera: 1.8).
MP4V_MEAN_ABS_DIFF = 3.0
#: Short rendered runs: the robots approach the box (10 Hz: 20 frames, t = 0 ... 1.9 s).
DURATION, RATE_HZ = 2.0, 10
FRAMES = int(DURATION * RATE_HZ)
#: Image distance (px) between a robot's marker centre found in a frame and its ground-truth
#: position projected through the camera at that frame's time (measured: 0.3 px).
SAME_TIME_PX = 1.0


def _decode(path) -> list[np.ndarray]:
    """Every frame of a video or frames folder, as the controller on footage reads them."""
    return [rgb for _, _, rgb in open_footage(path).frames()]


def _scenes(n: int = 6, size=(96, 128)) -> tuple[list[np.ndarray], np.ndarray]:
    """Smooth frames with a moving square (video-like content), at 10 Hz."""
    v, u = np.mgrid[0:size[0], 0:size[1]]
    frames = []
    for k in range(n):
        rgb = np.stack([u * 2 % 256, v * 2 % 256, np.full_like(u, 40 * k % 256)], axis=-1)
        rgb[20:50, 10 + 8 * k:40 + 8 * k] = (250, 250, 250)
        frames.append(rgb.astype(np.uint8))
    return frames, np.arange(n) / 10.0


@pytest.mark.parametrize("name", ["v.mkv", "v.avi", "frames"])
def test_lossless_formats_give_back_every_pixel_and_time(tmp_path, name):
    frames, times = _scenes()
    path = tmp_path / name
    if name == "frames":
        write_frames(frames, times, path)
        back, back_times = _decode(path), read_times(path / FRAMES_CSV)
    else:
        write_video(frames, times, path)
        back, back_times = _decode(path), read_times(times_path(path))
    assert len(back) == len(frames)
    for a, b in zip(frames, back, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(back_times, times)


def test_mp4_is_close_and_keeps_times(tmp_path):
    frames, times = _scenes()
    write_video(frames, times, tmp_path / "v.mp4")
    back, back_times = _decode(tmp_path / "v.mp4"), read_times(tmp_path / "v.csv")
    assert len(back) == len(frames)
    diffs = [np.abs(a.astype(float) - b).mean() for a, b in zip(frames, back, strict=True)]
    assert max(diffs) < MP4V_MEAN_ABS_DIFF
    np.testing.assert_array_equal(back_times, times)
    # The video's own rate gives the same times: index / fps.
    footage_times = [t for _, t, _ in open_footage(tmp_path / "v.mp4").frames()]
    np.testing.assert_allclose(footage_times, times, atol=1e-9)


def test_unreadable_and_inconsistent_footage_are_errors(tmp_path):
    (tmp_path / "junk.mp4").write_text("not a video")
    with pytest.raises(FootageError, match="cannot read a frame"):
        open_footage(tmp_path / "junk.mp4")
    with pytest.raises(VideoError, match="must end in"):
        VideoWriter(tmp_path / "v.mov", fps=10)
    frames, times = _scenes(3)
    (tmp_path / "v.csv").write_text("time,frame\n0.0,0\n")
    with pytest.raises(VideoError, match="not a frame-times file"):
        read_times(tmp_path / "v.csv")
    (tmp_path / "v.csv").write_text("frame,time_s\n0,zero\n")
    with pytest.raises(VideoError, match="malformed frame-times row"):
        read_times(tmp_path / "v.csv")
    with pytest.raises(VideoError, match="cannot read the frame times"):
        read_times(tmp_path / "missing.csv")
    with VideoWriter(tmp_path / "w.mkv", fps=10) as writer:
        writer.write(0.0, frames[0])
        with pytest.raises(VideoError, match="frame 1 is 64 x 48 px"):
            writer.write(0.1, frames[1][:48, :64])


def _short_scenario(tmp_path, mode="rendered") -> Path:
    text = re.sub(r"(?m)^duration: .*$", f"duration: {DURATION:g}", FIG12.read_text())
    path = tmp_path / "short.yaml"
    path.write_text(text.replace("mode: rendered", f"mode: {mode}"))
    return path


@pytest.mark.timeout(120)
def test_recorded_frames_are_the_cameras_at_their_times(tmp_path):
    """run_scenario's on_frame, streamed into a lossless video: every frame comes back bit for
    bit, at t = k / rate, and shows the robots where ground truth has them at that time (a
    frame late or early would be off by their motion, about 7 px a frame)."""
    from pushviz_drake.controller import ObjectGeometry
    from pushviz_drake.perception.extract import MarkerDetector, extract_features
    from pushviz_drake.robots import robot_kind
    from pushviz_drake.run import run_scenario
    from pushviz_drake.scenario_io import load_scenario
    from pushviz_drake.scene.camera import pinhole_camera

    scenario = load_scenario(_short_scenario(tmp_path))
    seen, times = [], []
    with VideoWriter(tmp_path / "run.mkv", fps=RATE_HZ) as writer:
        def on_frame(t, rgb):
            seen.append(rgb)
            times.append(t)
            writer.write(t, rgb)

        result = run_scenario(scenario, on_frame=on_frame)
    assert len(seen) == FRAMES  # none at the end time: the controller reads no frame there
    np.testing.assert_allclose(times, np.arange(FRAMES) / RATE_HZ, atol=1e-12)
    np.testing.assert_allclose(result.times[:FRAMES], times, atol=1e-12)
    back, back_times = _decode(tmp_path / "run.mkv"), read_times(tmp_path / "run.csv")
    assert len(back) == FRAMES
    for a, b in zip(seen, back, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(back_times, times)

    geometry = ObjectGeometry.from_scenario(scenario)
    camera = pinhole_camera(scenario)
    height = robot_kind(scenario).pusher_marker_height(scenario)
    same, next_frame = [], []
    for k, rgb in enumerate(back[:-1]):
        features = extract_features(rgb, detector=MarkerDetector(),
                                    object_layout=geometry.object_layout,
                                    footprint=geometry.footprint,
                                    pusher_layouts=geometry.pusher_layouts)
        for i, pusher in enumerate(features.pushers):
            assert pusher.valid
            seen_uv = pusher.position * (1.0, -1.0)  # image frame has y up: v = -y
            for poses, errors in ((result.pusher_poses[k], same),
                                  (result.pusher_poses[k + 1], next_frame)):
                x, y, _ = poses[i]
                errors.append(np.linalg.norm(seen_uv - camera.project([x, y, height])))
    assert max(same) < SAME_TIME_PX
    assert np.mean(next_frame) > 3 * np.mean(same)


@pytest.mark.timeout(120)
def test_run_writes_video_frames_and_times(tmp_path):
    from pushviz_drake.scenario_io import load_scenario
    from pushviz_drake.station import initial_image

    scenario = _short_scenario(tmp_path)
    video, folder = tmp_path / "out" / "run.mp4", tmp_path / "frames"
    code = main(["run", str(scenario), "--video", str(video), "--frames", str(folder),
                 "--quiet"])
    assert code == 1  # 2 s does not park the box
    frames, times = _decode(folder), read_times(folder / FRAMES_CSV)
    decoded, video_times = _decode(video), read_times(times_path(video))
    assert len(frames) == len(decoded) == FRAMES
    np.testing.assert_allclose(times, np.arange(FRAMES) / RATE_HZ, atol=1e-12)
    np.testing.assert_array_equal(video_times, times)
    # The first frame is the camera's first image, exactly (PNGs are lossless).
    np.testing.assert_array_equal(frames[0], initial_image(load_scenario(scenario)))
    diffs = [np.abs(a.astype(float) - b).mean() for a, b in zip(frames, decoded, strict=True)]
    assert max(diffs) < MP4V_MEAN_ABS_DIFF
    # The robots drive towards the box: the last frame is not the first.
    moved = np.abs(frames[-1].astype(int) - frames[0]).max(axis=-1) > 30
    assert moved.mean() > 0.001
    assert sorted(p.name for p in video.parent.iterdir()) == ["run.csv", "run.mp4"]


@pytest.mark.parametrize(
    ("case", "needle"),
    [
        ("projected", "--video/--frames: projected mode renders no camera images"),
        ("suffix", "--video: "),
        ("frames-not-empty", "--frames: "),
    ],
)
def test_bad_video_options_are_one_line_and_no_file(tmp_path, capfd, case, needle):
    scenario = _short_scenario(tmp_path, "projected" if case == "projected" else "rendered")
    argv = ["run", str(scenario), "--json", str(tmp_path / "r.json"), "--quiet"]
    if case == "frames-not-empty":
        (tmp_path / "full").mkdir()
        (tmp_path / "full" / "keep.txt").write_text("")
        argv += ["--frames", str(tmp_path / "full")]
    else:
        argv += ["--video", str(tmp_path / ("v.mov" if case == "suffix" else "v.mp4"))]
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    code = main(argv)
    err = capfd.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("pushviz: error: ") and needle in err[0], err
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before


def test_video_of_an_interrupted_run_is_not_left_behind(tmp_path, monkeypatch):
    """A run failing mid-way (here: a frame callback raising) leaves no partial video."""
    from pushviz_drake.viz import video as video_module

    def failing_write(self, t, rgb):
        if t > 0.5:
            raise KeyboardInterrupt
        original(self, t, rgb)

    original = video_module.VideoWriter.write
    monkeypatch.setattr(video_module.VideoWriter, "write", failing_write)
    scenario = _short_scenario(tmp_path)
    with pytest.raises(KeyboardInterrupt):
        main(["run", str(scenario), "--video", str(tmp_path / "v.mp4"), "--quiet"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["short.yaml"]


def test_recording_needs_rendered_mode():
    from pushviz_drake.run import run_scenario
    from pushviz_drake.scenario_io import load_scenario

    scenario = dataclasses.replace(load_scenario(FIG12), mode="projected")
    with pytest.raises(ValueError, match="on_frame: projected mode"):
        run_scenario(scenario, on_frame=lambda t, rgb: None)


@pytest.mark.timeout(120)
def test_recorder_reads_the_image_the_controller_read():
    """After every simulator step, the controller's held features are exactly (bit for bit)
    the features of the last recorded frame: the footage is what the controller saw."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import EventStatus

    from pushviz_drake.controller import ObjectGeometry
    from pushviz_drake.diagram import build_diagram
    from pushviz_drake.perception.extract import MarkerDetector, extract_features
    from pushviz_drake.scenario_io import load_scenario

    scenario = dataclasses.replace(load_scenario(FIG12), duration=1.5)
    recorded = []
    built = build_diagram(scenario, on_frame=lambda t, rgb: recorded.append(rgb))
    simulator = Simulator(built.diagram)
    built.station.set_initial_state(simulator.get_mutable_context(), scenario)
    source = built.controller.feature_source
    geometry = ObjectGeometry.from_scenario(scenario)
    same = []

    def monitor(root_context):
        held = source.GetOutputPort("features").Eval(source.GetMyContextFromRoot(root_context))
        found = extract_features(recorded[-1], detector=MarkerDetector(),
                                 object_layout=geometry.object_layout,
                                 footprint=geometry.footprint,
                                 pusher_layouts=geometry.pusher_layouts)
        same.append(np.array_equal(held.object_homography, found.object_homography) and all(
            np.array_equal(a.position, b.position) and np.array_equal(a.heading, b.heading)
            for a, b in zip(held.pushers, found.pushers, strict=True)))
        return EventStatus.DidNothing()

    simulator.set_monitor(monitor)
    simulator.Initialize()
    simulator.AdvanceTo(scenario.duration)
    assert len(recorded) == 15
    assert len(same) >= round(scenario.duration / scenario.plant.time_step)  # every step
    assert all(same)
    assert built.frame_recorder.frames_recorded(
        built.frame_recorder.GetMyContextFromRoot(simulator.get_context())) == 15
