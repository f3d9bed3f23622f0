"""The unicycle (7) on the world plane: a body point moving along a body-fixed direction.

The object's reference point (x, y) moves at speed V along its motion direction, whose world
heading is yaw + ``heading`` (``heading``: the body angle of the direction y_O), and the body
turns at omega. This is the one simulator of (7); what drives it (the image-based law, the
limits, when to stop) is the caller's ``command``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from pushviz_drake.core.angles import wrap_angle

#: How :func:`simulate_unicycle` integrates one step.
INTEGRATIONS = ("exact", "euler")
_STRAIGHT = 1e-9  # rad per step below which the exact arc is taken as a straight segment


def pose_matrix(pose) -> np.ndarray:
    """3 x 3 homogeneous X_WO of a planar pose (x, y, yaw): body point -> world point."""
    x, y, yaw = (float(q) for q in pose)
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


def simulate_unicycle(
    start,
    command: Callable[[int, np.ndarray], tuple[float, float] | None],
    *,
    dt: float,
    steps: int,
    heading: float = 0.0,
    integration: str = "exact",
) -> np.ndarray:
    """Run (7) from pose ``start`` (x, y, yaw) for at most ``steps`` commands; the final pose.

    ``command(k, pose)`` is called at k = 0, 1, ... with the current pose (the simulator's
    array: read it, do not keep it) and returns (V, omega), the world speed (m/s) and turn
    rate (rad/s) held for ``dt``, or None to stop there. The pose is not moved after the last
    (the ``steps``-th) command.

    ``integration="exact"``: the arc of constant (V, omega) (a straight segment along the mean
    heading when |omega dt| <= 1e-9), yaw wrapped to (-pi, pi]. ``"euler"``: forward Euler,
    x += V cos(yaw + heading) dt, y += V sin(yaw + heading) dt, yaw += omega dt (not wrapped).
    """
    if integration not in INTEGRATIONS:
        raise ValueError(f"integration must be one of {INTEGRATIONS}, got {integration!r}")
    pose = np.array(start, dtype=float)
    for k in range(steps):
        out = command(k, pose)
        if out is None or k == steps - 1:
            break
        V, omega = out
        if integration == "euler":
            theta = pose[2] + heading
            pose[0] += V * math.cos(theta) * dt
            pose[1] += V * math.sin(theta) * dt
            pose[2] += omega * dt
            continue
        pose[:] = unicycle_arc(pose[0], pose[1], pose[2], V, omega, dt=dt, heading=heading)
    return pose


def unicycle_arc(
    x: float, y: float, yaw: float, V: float, omega: float, *, dt: float, heading: float = 0.0
) -> tuple[float, float, float]:
    """One exact step of (7): the pose after ``dt`` at constant (V, omega) from (x, y, yaw).

    The arc of constant (V, omega), or the straight segment along the mean heading when
    |omega dt| <= 1e-9; yaw wrapped to (-pi, pi]. Floats in, floats out (the step of
    :func:`simulate_unicycle`'s ``"exact"`` integration, for loops that keep their own pose).
    """
    theta = yaw + heading
    d_theta = omega * dt
    if abs(d_theta) > _STRAIGHT:
        x += V / omega * (math.sin(theta + d_theta) - math.sin(theta))
        y -= V / omega * (math.cos(theta + d_theta) - math.cos(theta))
    else:
        x += V * dt * math.cos(theta + 0.5 * d_theta)
        y += V * dt * math.sin(theta + 0.5 * d_theta)
    yaw += d_theta
    # wrap_angle's own test first: inside (-pi, pi] it returns float(yaw)
    return x, y, (float(yaw) if -math.pi < yaw <= math.pi else wrap_angle(yaw))
