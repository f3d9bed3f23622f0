"""Footage sources: numbered PNG folders in numeric order, video files, their errors."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from pushviz_drake.perception.footage import FootageError, numbered_pngs, open_footage
from pushviz_drake.viz.video import write_frames


def _frames(n, size=(48, 32)):
    rng = np.random.default_rng(0)
    return [rng.integers(0, 256, (size[1], size[0], 3), dtype=np.uint8) for _ in range(n)]


def test_a_folder_is_read_in_the_order_of_the_numbers_in_the_names(tmp_path):
    images = _frames(3)
    for name, image in zip(("shot_10.png", "shot_2.png", "shot_1.png"), images, strict=True):
        cv2.imwrite(str(tmp_path / name), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    assert [p.name for p in numbered_pngs(tmp_path)] == ["shot_1.png", "shot_2.png",
                                                         "shot_10.png"]
    footage = open_footage(tmp_path, default_rate_hz=4.0)
    got = list(footage.frames())
    assert [(k, t) for k, t, _ in got] == [(0, 0.0), (1, 0.25), (2, 0.5)]
    for (_, _, image), expected in zip(got, (images[2], images[1], images[0]), strict=True):
        np.testing.assert_array_equal(image, expected)  # PNG is lossless, RGB order kept


@pytest.mark.parametrize(("names", "message"), [
    (("a.png",), "needs a number"),
    (("f1.png", "f01.png"), "the same frame number 1"),
    ((), "no PNG files"),
])
def test_bad_folders_are_one_line_errors(tmp_path, names, message):
    for name in names:
        cv2.imwrite(str(tmp_path / name), np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(FootageError, match=message):
        open_footage(tmp_path)


def test_a_lossless_video_gives_the_frames_and_its_own_rate(tmp_path):
    images = _frames(4)
    path = tmp_path / "clip.mkv"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"FFV1"), 5.0, (48, 32))
    for image in images:
        writer.write(cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    writer.release()
    footage = open_footage(path, default_rate_hz=10.0)
    assert footage.rate_hz == pytest.approx(5.0) and footage.size == (48, 32)
    got = list(footage.frames(max_frames=3))
    assert [t for _, t, _ in got] == pytest.approx([0.0, 0.2, 0.4])
    for (_, _, image), expected in zip(got, images[:3], strict=True):
        np.testing.assert_array_equal(image, expected)  # FFV1 is lossless
    assert len(list(open_footage(path).frames())) == 4
    assert open_footage(path, rate_hz=2.0).rate_hz == 2.0


def test_unreadable_and_missing_sources(tmp_path):
    bad = tmp_path / "bad.mp4"
    bad.write_bytes(b"not a video" * 100)
    with pytest.raises(FootageError, match="cannot read a frame"):
        open_footage(bad)
    with pytest.raises(FootageError, match="no such video file, folder or camera device"):
        open_footage(tmp_path / "missing.mp4")


def test_a_frame_of_another_size_stops_the_footage(tmp_path):
    write_frames([*_frames(2), *_frames(1, size=(20, 10))], [0.0, 0.1, 0.2], tmp_path)
    frames = open_footage(tmp_path).frames()
    assert [k for k, _, _ in (next(frames), next(frames))] == [0, 1]
    with pytest.raises(FootageError, match="frame 2 is 20 x 10 px, the first frame 48 x 32"):
        next(frames)
