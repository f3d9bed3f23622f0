"""Detecting a stall of the servo: the Lyapunov value (54) no longer decreasing.

The law (24)-(25) with the limit (43) can stall: once the goal lies beside the object, inside
the turning circle that (43) allows, alpha_bar drifts to 90 degrees and v = k_rho rho cos(alpha)
fades to zero with phi_bar not yet zero. While the servo converges, V of (54) falls roughly
exponentially (rho_bar decays at k_rho times the image-to-world speed ratio); in a stall it
stays flat or grows. The detector compares V at the ends of consecutive windows.
"""

from __future__ import annotations

from dataclasses import dataclass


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
