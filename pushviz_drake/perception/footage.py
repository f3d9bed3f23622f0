"""Camera footage for the controller: frames from a video file, a folder of numbered PNGs, or a
live camera (an OpenCV device number), as RGB uint8 arrays.

Time. Footage carries no clock the controller trusts: frame ``k`` (counting from 0) is at
``t_k = k / rate_hz``. ``rate_hz`` is what the caller gives, else the video file's own frame
rate (``CAP_PROP_FPS``) when it has one, else the default the caller passes (``pushviz
servo``: the scenario's ``camera.rate_hz``). A live camera's frames are taken as they come
and numbered the same way, so the controller runs at the nominal rate however fast the
camera delivers.

A folder's frames are its ``*.png`` files ordered by the last number in their names
(``frame_2.png`` before ``frame_10.png``); files without a number are an error. PNGs are
lossless, so a folder of a simulated run's frames gives the controller the very images it
saw; ``.mp4`` (mp4v) is lossy, a lossless video needs e.g. FFV1 in ``.mkv``. Writing footage
(``pushviz run --video/--frames``) is :mod:`pushviz_drake.viz.video`.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class FootageError(ValueError):
    """Footage that cannot be read (the message names the source, not the option)."""


_NUMBER = re.compile(r"(\d+)")


def numbered_pngs(folder: Path) -> list[Path]:
    """The folder's ``*.png`` files in the order of the last number in their names."""
    files = [p for p in folder.iterdir() if p.suffix.lower() == ".png" and p.is_file()]
    if not files:
        raise FootageError(f"{folder}: the folder has no PNG files")
    keyed = []
    for path in files:
        numbers = _NUMBER.findall(path.stem)
        if not numbers:
            raise FootageError(f"{path}: a frame file name needs a number (frame_0001.png)")
        keyed.append((int(numbers[-1]), path.name, path))
    keyed.sort()
    for (a, _, first), (b, _, second) in zip(keyed, keyed[1:], strict=False):
        if a == b:
            raise FootageError(f"{first.name} and {second.name}: the same frame number {a}")
    return [path for _, _, path in keyed]


@dataclass
class Footage:
    """An opened footage source: iterate :meth:`frames` once.

    ``rate_hz``: frames per second (see the module docstring); ``size``: (width, height) px of
    the first frame (every frame must have it); ``description``: for messages.
    """

    description: str
    rate_hz: float
    size: tuple[int, int]
    _first: np.ndarray
    _rest: Iterator
    _release: object = None

    def frames(self, max_frames: int | None = None) -> Iterator[tuple[int, float, np.ndarray]]:
        """(k, t_k, RGB image) for each frame, ``t_k = k / rate_hz``; at most ``max_frames``.
        Raises FootageError for a frame that cannot be read or has another size."""
        try:
            k = 0
            image = self._first
            while image is not None and (max_frames is None or k < max_frames):
                height, width = image.shape[:2]
                if (width, height) != self.size:
                    raise FootageError(
                        f"{self.description}: frame {k} is {width} x {height} px, the first "
                        f"frame {self.size[0]} x {self.size[1]} px"
                    )
                yield k, k / self.rate_hz, image
                k += 1
                image = next(self._rest, None)
        finally:
            self.close()

    def close(self) -> None:
        if self._release is not None:
            self._release()
            self._release = None


def open_footage(source, *, rate_hz: float | None = None,
                 default_rate_hz: float = 10.0) -> Footage:
    """Open ``source``: a folder of numbered PNGs, a video file, or a camera device number
    (an int, or a string of digits that is not an existing path). Reads the first frame;
    raises FootageError when there is none."""
    import cv2  # noqa: PLC0415

    if rate_hz is not None and not rate_hz > 0:
        raise FootageError(f"the frame rate must be positive, got {rate_hz:g}")
    text = str(source)
    path = Path(text)
    if path.is_dir():
        files = numbered_pngs(path)
        frames = (_read_png(f) for f in files)
        first = next(frames)
        return Footage(f"{path} ({len(files)} PNG frames)", rate_hz or default_rate_hz,
                       _size(first), first, frames)
    if isinstance(source, int) or (text.isdigit() and not path.exists()):
        capture = cv2.VideoCapture(int(text))
        description = f"camera device {int(text)}"
        own_rate = None  # a live camera's reported rate is not reliable
    elif path.is_file():
        capture = cv2.VideoCapture(text)
        description = text
        fps = capture.get(cv2.CAP_PROP_FPS) if capture.isOpened() else 0.0
        own_rate = fps if np.isfinite(fps) and fps > 0 else None
    else:
        raise FootageError(f"{text}: no such video file, folder or camera device")
    ok, bgr = capture.read() if capture.isOpened() else (False, None)
    if not ok or bgr is None:
        capture.release()
        raise FootageError(f"{description}: cannot read a frame (not a video OpenCV can "
                           "decode, or an unavailable camera)")

    def rest():
        while True:
            ok, frame = capture.read()
            if not ok or frame is None:
                return
            yield _rgb(frame)

    first = _rgb(bgr)
    return Footage(description, rate_hz or own_rate or default_rate_hz, _size(first), first,
                   rest(), capture.release)


def _size(image: np.ndarray) -> tuple[int, int]:
    return int(image.shape[1]), int(image.shape[0])


def _rgb(bgr: np.ndarray) -> np.ndarray:
    import cv2  # noqa: PLC0415

    if bgr.ndim == 2:
        return cv2.cvtColor(bgr, cv2.COLOR_GRAY2RGB)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def _read_png(path: Path) -> np.ndarray:
    import cv2  # noqa: PLC0415

    data = np.fromfile(str(path), dtype=np.uint8)
    bgr = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    if bgr is None:
        raise FootageError(f"{path}: not a readable PNG image")
    return _rgb(bgr)
