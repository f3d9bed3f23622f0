"""Image files: reading a target image the user gives, writing PNGs."""

from __future__ import annotations

from pathlib import Path

import numpy as np


class TargetImageError(ValueError):
    """The target image (rendered or given) cannot be read or has no detectable object."""


def load_rgb(path: str | Path) -> np.ndarray:
    """An RGB uint8 image from a PNG/JPEG file. Raises TargetImageError (naming
    ``object.target_image``) when the file cannot be read or decoded."""
    import cv2  # noqa: PLC0415

    try:
        data = np.fromfile(str(path), dtype=np.uint8)
    except OSError as e:
        raise TargetImageError(f"object.target_image: cannot read {path} ({e.strerror})") from None
    # imdecode, unlike imread, fails without printing an OpenCV warning.
    bgr = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    if bgr is None:
        raise TargetImageError(f"object.target_image: {path} is not a readable image file")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def write_png(image: np.ndarray, path: str | Path) -> None:
    """Write an RGB uint8 image as a lossless PNG (``load_rgb`` reads it back unchanged).
    Raises OSError when the file cannot be written."""
    import cv2  # noqa: PLC0415

    ok, data = cv2.imencode(".png", cv2.cvtColor(np.asarray(image, dtype=np.uint8),
                                                 cv2.COLOR_RGB2BGR))
    if not ok:
        raise OSError(f"{path}: PNG encoding failed")
    Path(path).write_bytes(data.tobytes())
