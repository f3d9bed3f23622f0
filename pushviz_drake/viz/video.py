"""Camera footage on disk: videos and numbered PNG frames, each with its frames' times.

Formats (chosen by the path):

- ``FILE.mp4``: MPEG-4 part 2 (OpenCV's ``mp4v``), small and playable everywhere, **lossy**
  (measured on the Fig. 12 camera at 1280 x 960: mean absolute difference about 1 grey level
  per channel, see ``tests/viz/test_video.py``);
- ``FILE.mkv`` or ``FILE.avi``: FFV1, **lossless** (decoded frames equal the recorded ones
  bit for bit), about 5 x larger;
- a folder: numbered PNGs ``frame_00000.png``, ... (lossless, each frame viewable alone).

The frames' times go beside the pixels, never into them (drawing the time into a corner
would change what a controller run on the footage sees): a video ``FILE.mp4`` has the
sidecar ``FILE.csv`` (:func:`times_path`), a folder its ``frames.csv``, both with the columns
``frame,time_s`` (time in seconds, written with every digit of the float so that times read
back are the recorded ones exactly). Frames are RGB uint8 arrays (H, W, 3) throughout.

Writing streams (:class:`VideoWriter`, :class:`FramesWriter`: one frame at a time, for
long runs) or in one call (:func:`write_video`, :func:`write_frames`). Reading the frames back
is :func:`pushviz_drake.perception.footage.open_footage` (a video or a frames folder, lazily);
:func:`read_times` reads the recorded times from the sidecar CSV or ``frames.csv``.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np

#: Video suffix -> OpenCV fourcc.
VIDEO_CODECS = {".mp4": "mp4v", ".mkv": "FFV1", ".avi": "FFV1"}
#: The suffixes whose codec is lossless.
LOSSLESS_SUFFIXES = (".mkv", ".avi")
#: The timestamp file inside a frames folder.
FRAMES_CSV = "frames.csv"
_HEADER = ("frame", "time_s")


class VideoError(ValueError):
    """A video or frames folder that cannot be written or read."""


def times_path(video_path: str | Path) -> Path:
    """The sidecar timestamp file of a video: ``FILE.mp4`` -> ``FILE.csv``."""
    return Path(video_path).with_suffix(".csv")


def frame_name(index: int) -> str:
    """The file name of frame ``index`` in a frames folder."""
    return f"frame_{index:05d}.png"


class _TimesCsv:
    """Writes ``frame,time_s`` rows as frames come."""

    def __init__(self, path: Path):
        self._file = open(path, "w", newline="", encoding="utf-8")  # noqa: SIM115
        self._writer = csv.writer(self._file)
        self._writer.writerow(_HEADER)

    def write(self, index: int, t: float) -> None:
        self._writer.writerow((index, repr(float(t))))

    def close(self) -> None:
        self._file.close()


def read_times(path: str | Path) -> np.ndarray:
    """The frame times (s) in a ``frame,time_s`` file: a video's :func:`times_path` or a
    frames folder's ``frames.csv`` (``folder / FRAMES_CSV``), exactly as recorded."""
    path = Path(path)
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        raise VideoError(f"{path}: cannot read the frame times ({e.strerror})") from None
    if not rows or tuple(rows[0]) != _HEADER:
        raise VideoError(f"{path}: not a frame-times file (header {','.join(_HEADER)})")
    try:
        return np.array([float(row[1]) for row in rows[1:]], dtype=float)
    except (IndexError, ValueError):
        raise VideoError(f"{path}: malformed frame-times row") from None


class VideoWriter:
    """Streams RGB frames into a video (codec by suffix, :data:`VIDEO_CODECS`) at ``fps``,
    and their times into ``times_file`` (default: :func:`times_path`). The video is opened
    at the first frame, whose size every frame must have. Use as a context manager or call
    :meth:`close`."""

    def __init__(self, path: str | Path, *, fps: float, times_file: str | Path | None = None):
        self._path = Path(path)
        suffix = self._path.suffix.lower()
        if suffix not in VIDEO_CODECS:
            raise VideoError(f"{path}: a video must end in {', '.join(VIDEO_CODECS)}")
        self._fourcc = VIDEO_CODECS[suffix]
        self._fps = float(fps)
        self._times_file = Path(times_file) if times_file else times_path(self._path)
        self._video = None
        self._times = None
        self._size = None
        #: Frames written so far.
        self.count = 0

    def write(self, t: float, rgb: np.ndarray) -> None:
        """Append one RGB uint8 frame taken at time ``t`` (s)."""
        import cv2  # noqa: PLC0415

        rgb = np.asarray(rgb, dtype=np.uint8)
        size = (rgb.shape[1], rgb.shape[0])
        if self._video is None:
            self._video = cv2.VideoWriter(str(self._path), cv2.VideoWriter_fourcc(
                *self._fourcc), self._fps, size)
            if not self._video.isOpened():
                raise VideoError(f"{self._path}: OpenCV cannot write {self._fourcc} video")
            self._size = size
            self._times = _TimesCsv(self._times_file)
        elif size != self._size:
            raise VideoError(f"{self._path}: frame {self.count} is {size[0]} x {size[1]} px, "
                             f"the video's {self._size[0]} x {self._size[1]} px")
        self._video.write(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        self._times.write(self.count, t)
        self.count += 1

    def close(self) -> None:
        """Finish the files (a writer that got no frame writes none)."""
        if self._video is not None:
            self._video.release()
            self._times.close()
            self._video = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class FramesWriter:
    """Streams RGB frames as numbered PNGs (:func:`frame_name`) into ``folder`` (created if
    missing) and their times into ``folder/frames.csv``; lossless."""

    def __init__(self, folder: str | Path):
        self._folder = Path(folder)
        self._folder.mkdir(parents=True, exist_ok=True)
        self._times = _TimesCsv(self._folder / FRAMES_CSV)
        self.count = 0

    def write(self, t: float, rgb: np.ndarray) -> None:
        """Append one RGB uint8 frame taken at time ``t`` (s)."""
        from pushviz_drake.perception.images import write_png  # noqa: PLC0415

        write_png(rgb, self._folder / frame_name(self.count))
        self._times.write(self.count, t)
        self.count += 1

    def close(self) -> None:
        self._times.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _fps_of(times: Sequence[float]) -> float:
    steps = np.diff(np.asarray(times, dtype=float))
    return float(1.0 / np.median(steps)) if len(steps) and np.median(steps) > 0 else 1.0


def write_video(frames: Sequence[np.ndarray], times: Sequence[float], path: str | Path, *,
                fps: float | None = None) -> None:
    """Write ``frames`` (RGB uint8) taken at ``times`` (s) as a video and its sidecar CSV;
    ``fps`` defaults to the frames' median rate."""
    if len(frames) != len(times):
        raise VideoError(f"{path}: {len(frames)} frames but {len(times)} times")
    with VideoWriter(path, fps=fps or _fps_of(times)) as writer:
        for t, frame in zip(times, frames, strict=True):
            writer.write(t, frame)


def write_frames(frames: Sequence[np.ndarray], times: Sequence[float],
                 folder: str | Path) -> None:
    """Write ``frames`` (RGB uint8) taken at ``times`` (s) as numbered PNGs and frames.csv."""
    if len(frames) != len(times):
        raise VideoError(f"{folder}: {len(frames)} frames but {len(times)} times")
    with FramesWriter(folder) as writer:
        for t, frame in zip(times, frames, strict=True):
            writer.write(t, frame)
