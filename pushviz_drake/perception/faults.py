"""Sensor faults, as pure functions: what a real camera and detector do to the measurements.

Applied on the plant's side of the uncalibrated boundary (:mod:`pushviz_drake.systems.faults`),
so the controller gets degraded measurements without being told:

- image faults (rendered mode): intensity gain (brightness), Gaussian blur, Gaussian intensity
  noise, and a moving occluder painted over the image (:func:`degrade_image`);
- point faults (both modes): Gaussian noise on every detected marker corner
  (:func:`perturb_corners`), markers hidden by the occluder (:func:`occlude_corners`,
  projected mode: a marker any of whose corners is covered is not detected);
- frame faults (both modes): dropped frames (:func:`frame_dropped`) and latency (a queue in
  the fault system).

Randomness is drawn from :func:`frame_rng` (scenario seed, frame number), so a run repeats
exactly and a frame's faults do not depend on how many draws earlier frames made.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

#: Grey level the occluder is painted with (a dark, featureless bar, like an arm).
OCCLUDER_GREY = 40
#: Image noise is one fixed Gaussian field, shifted by a random offset of up to this many
#: pixels (rows, and values along a row) each frame: independent-looking noise per frame at
#: the cost of two saturating additions.
NOISE_SHIFT = 64


@dataclass(frozen=True)
class Occluder:
    """A vertical bar across the whole image height, ``width_px`` wide, whose left edge is at
    ``start_px + speed_px_s * (t - start_time)`` (px) from ``start_time`` (s) on."""

    width_px: float = 0.0
    start_px: float = 0.0
    speed_px_s: float = 0.0
    start_time: float = 0.0

    @classmethod
    def from_faults(cls, faults) -> Occluder:
        """The occluder of a scenario's ``faults`` section (``FaultConfig``)."""
        return cls(width_px=faults.occluder_width_px, start_px=faults.occluder_start_px,
                   speed_px_s=faults.occluder_speed_px_s, start_time=faults.occluder_start_time)

    @property
    def enabled(self) -> bool:
        return self.width_px > 0.0

    def columns(self, t: float) -> tuple[float, float] | None:
        """The bar's pixel columns [u0, u1) at time t, or None when it is not there."""
        if not self.enabled or t < self.start_time:
            return None
        u0 = self.start_px + self.speed_px_s * (t - self.start_time)
        return u0, u0 + self.width_px


def frame_rng(seed: int, frame: int, stream: int = 0) -> np.random.Generator:
    """The generator of one frame's faults (``stream`` separates independent fault kinds)."""
    return np.random.default_rng([int(seed), int(frame), int(stream)])


def frame_dropped(seed: int, frame: int, rate: float) -> bool:
    """Whether frame ``frame`` is lost, with probability ``rate`` (0: never, 1: always)."""
    if rate <= 0.0:
        return False
    if rate >= 1.0:
        return True
    return bool(frame_rng(seed, frame, stream=1).random() < rate)


def perturb_corners(corners: Mapping[int, np.ndarray], *, sigma_px: float,
                    rng: np.random.Generator) -> dict[int, np.ndarray]:
    """Marker corners (px) with independent N(0, sigma_px^2) noise on each coordinate; markers
    in increasing id order, so the draws do not depend on the mapping's order."""
    out = {}
    for marker_id in sorted(corners):
        quad = np.asarray(corners[marker_id], dtype=float).reshape(-1, 2)
        out[marker_id] = quad + (rng.normal(0.0, sigma_px, quad.shape) if sigma_px > 0 else 0.0)
    return out


def occlude_corners(corners: Mapping[int, np.ndarray],
                    columns: tuple[float, float] | None) -> dict[int, np.ndarray]:
    """The markers none of whose corners lies in the occluder's pixel columns [u0, u1)."""
    if columns is None:
        return dict(corners)
    u0, u1 = columns
    return {
        marker_id: quad
        for marker_id, quad in corners.items()
        if not np.any((np.asarray(quad).reshape(-1, 2)[:, 0] >= u0)
                      & (np.asarray(quad).reshape(-1, 2)[:, 0] < u1))
    }


@functools.lru_cache(maxsize=4)
def _noise_bank(shape: tuple[int, int], sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Positive and negative parts (uint8) of a rounded N(0, sigma^2) field NOISE_SHIFT larger
    than ``shape`` in both directions (fixed seed: the bank is part of the fault model)."""
    field = np.rint(np.random.default_rng(0).normal(
        0.0, sigma, (shape[0] + NOISE_SHIFT, shape[1] + NOISE_SHIFT)))
    field = np.clip(field, -255, 255)
    return (np.maximum(field, 0).astype(np.uint8), np.maximum(-field, 0).astype(np.uint8))


def degrade_image(rgb: np.ndarray, *, brightness: float = 1.0, blur_px: float = 0.0,
                  noise: float = 0.0, occluder: tuple[float, float] | None = None,
                  rng: np.random.Generator | None = None) -> np.ndarray:
    """An RGB(A) uint8 image after the image faults, in this order: intensity gain
    ``brightness`` (saturating at 255), Gaussian blur of standard deviation ``blur_px`` (px),
    additive Gaussian noise of standard deviation ``noise`` (grey levels; ``rng`` picks the
    frame's shift of the noise field, see NOISE_SHIFT), then the occluder painted over pixel
    columns [u0, u1). Alpha, if any, is kept. Returns a new array. OpenCV's saturating uint8
    operations keep this at a few ms per 1280 x 960 frame."""
    import cv2  # noqa: PLC0415

    image = np.ascontiguousarray(rgb, dtype=np.uint8)
    out = image
    if brightness != 1.0:
        out = cv2.convertScaleAbs(out, alpha=float(brightness))
    if blur_px > 0.0:
        size = 2 * int(math.ceil(3.0 * blur_px)) + 1
        out = cv2.GaussianBlur(out, (size, size), sigmaX=float(blur_px))
    if noise > 0.0:
        if rng is None:
            raise ValueError("image noise needs a random generator")
        rows = out.reshape(out.shape[0], -1)
        positive, negative = _noise_bank(rows.shape, float(noise))
        dy, dx = (int(d) for d in rng.integers(NOISE_SHIFT, size=2))
        window = (slice(dy, dy + rows.shape[0]), slice(dx, dx + rows.shape[1]))
        # Saturating uint8 add and subtract of the two halves of the noise: no conversions.
        rows = cv2.subtract(cv2.add(rows, positive[window]), negative[window])
        out = rows.reshape(image.shape)
    out = out.copy() if out is image else out
    if image.ndim == 3 and image.shape[2] == 4:
        out[..., 3] = image[..., 3]  # alpha is not an intensity
    if occluder is not None:
        u0 = max(0, int(math.floor(occluder[0])))
        u1 = min(out.shape[1], int(math.ceil(occluder[1])))
        if u1 > u0:
            out[:, u0:u1, :3] = OCCLUDER_GREY
    return out
