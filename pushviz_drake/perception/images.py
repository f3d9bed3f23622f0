"""Image files: reading a target image the user gives."""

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
