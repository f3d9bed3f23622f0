"""Detecting a stall of the servo: the Lyapunov value (54) no longer decreasing.

The law (24)-(25) with the limit (43) can stall: once the goal lies beside the object, inside
the turning circle that (43) allows, alpha_bar drifts to 90 degrees and v = k_rho rho cos(alpha)
fades to zero with phi_bar not yet zero. While the servo converges, V of (54) falls roughly
exponentially (rho_bar decays at k_rho times the image-to-world speed ratio); in a stall it
stays flat or grows. The detector compares V at the ends of consecutive windows.

A stall is not yet an object that cannot be moved (a box heavier than the pushers' force
moves it, or one held fast): that is told apart by the object itself, seen through its
homography, not moving while the pushers push (:class:`StillTest`), summed over the push
phases of successive re-selections; the adapters then halt with "cannot move".
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.homography import apply_homography, invert_homography


@dataclass(frozen=True)
class StallWindow:
    """The start of the current observation window: time (s) and the value there, and which
    value it watches (``kind``: values of different kinds are not compared)."""

    start_time: float
    start_value: float
    kind: int = 0


def stall_step(
    window: StallWindow | None,
    time: float,
    value: float,
    *,
    duration: float,
    min_decrease: float,
    kind: int = 0,
) -> tuple[StallWindow, bool]:
    """Advance the detector by one sample; returns (the window to keep, stalled).

    A window opens at the first sample (``window`` None) and whenever the value's ``kind``
    changes (the planner's path left along a leg, then V once the last leg homes on the
    target: their scales differ). Once ``duration`` seconds have passed, the servo counts as
    stalled when the value has not dropped by at least the fraction ``min_decrease`` of its
    value at the window's start; otherwise a new window opens here.
    """
    if not (duration > 0.0 and 0.0 < min_decrease < 1.0):
        raise ValueError("duration must be > 0 and min_decrease in (0, 1)")
    if window is None or window.kind != kind:
        return StallWindow(float(time), float(value), int(kind)), False
    if time - window.start_time < duration:
        return window, False
    stalled = value > (1.0 - min_decrease) * window.start_value
    return StallWindow(float(time), float(value), int(kind)), bool(stalled)


@dataclass(frozen=True)
class StillWindow:
    """Since the object last moved: where it was then, as image points (pixels) of its centre G
    and of the point ``arm`` metres out along its x axis, and the time (s) pushed since."""

    g: tuple[float, float]
    a: tuple[float, float]
    pushed: float = 0.0


@dataclass(frozen=True)
class StillTest:
    """When a pushed object counts as one the pushers cannot move: it has not moved more than
    ``distance`` (m, for G and for the point ``arm`` m out along its x axis) over ``duration``
    seconds of pushing (summed over push phases: the retreats and approaches between them
    do not count, and any motion restarts the sum), in frames ``period`` seconds apart."""

    duration: float
    distance: float
    arm: float
    period: float

    def __post_init__(self):
        if min(self.duration, self.distance, self.arm, self.period) <= 0.0:
            raise ValueError("StillTest: duration, distance, arm and period must be > 0")


def object_motion(H: np.ndarray, window: StillWindow, arm: float) -> float:
    """How far (m) the object seen through the homography ``H`` (its frame, metres -> image
    pixels) has moved since ``window``: the larger displacement of G and of the point ``arm``
    out along x, measured in its frame now (the image points of then carried back by H^-1;
    the object's own geometry, no camera model)."""
    H_inv = invert_homography(H)
    then = apply_homography(H_inv, np.array([window.g, window.a], dtype=float))
    return float(max(np.hypot(*then[0]), np.hypot(then[1, 0] - arm, then[1, 1])))


def still_step(window: StillWindow | None, H: np.ndarray | None, *, pushing: bool,
               test: StillTest) -> tuple[StillWindow | None, bool]:
    """Advance the cannot-move test by one frame (``test.period``); returns (the window to keep,
    cannot move). ``H``: the object's homography this frame (None: not seen, nothing
    changes); ``pushing``: the pushers push this frame. The window restarts where the object
    is whenever it has moved more than ``test.distance`` since the last start."""
    if H is None:
        return window, False
    if window is None or object_motion(H, window, test.arm) > test.distance:
        g, a = apply_homography(np.asarray(H, dtype=float), np.array([[0.0, 0.0], [test.arm, 0.0]]))
        return StillWindow((float(g[0]), float(g[1])), (float(a[0]), float(a[1]))), False
    pushed = window.pushed + (test.period if pushing else 0.0)
    return dataclasses.replace(window, pushed=pushed), pushed >= test.duration
