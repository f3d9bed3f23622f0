"""How much of the commanded turn the object makes: the turning radius a heavier box allows.

The servo's limit (43)-(44) bounds the commanded curvature by the sliding radius D / mu the
pushes give the planned box (docs/planner.md). A box heavier
than planned turns less. The Khepera drives have an effort limit; with a 5 kg box the robot
on the outside of a turn reaches it while the inner one still holds its speed, and the two
then push side by side. The object goes nearly straight, alpha_bar grows, and the leg stalls
after its stall window. Pushing slower would not help. Coulomb friction does not depend on
speed, so the force a turn of a given curvature needs is the same at any speed (in the
quasi-static push the motion depends on the ratio of the robots' speeds and on their
forces, not on how fast they go). What helps is to ask only for turns as gentle as the object
makes.

:class:`TurnResponse` fits the object's turn, seen frame to frame through its homography
(the object's own geometry, no camera model), to the turn rate the servo commanded over the
same period. It fits only while the pushers push along a face: least squares through the
origin, ratio = sum(omega dt dtheta) / sum((omega dt)^2). Once the commanded turn adds up
to ``MIN_COMMANDED_TURN``, the ratio is an estimate. :func:`radius_scale` turns a ratio
below ``SLOW_RESPONSE`` into a factor on the selections' sliding radius, and so on the
servo's commanded curvature through (44), from the next leg on. The factor never shrinks
during a run. The plans keep the planned radius: plans made with three times the radius
took long detours on which a robot left the view (Fig. 12 with a 5 kg box), and parked no
more of the random 40 (30 against 31 of 40).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.planning import rigid_pose

#: Commanded turn (rad, the sum of |omega dt| over push frames) before the ratio is trusted.
MIN_COMMANDED_TURN = 0.2
#: A ratio below this says that the object does not follow the commanded turn.
SLOW_RESPONSE = 0.5
#: Largest factor on the turning radius (the straight legs and turns in place of a plan then
#: do the turning).
MAX_RADIUS_SCALE = 3.0


@dataclass(frozen=True)
class TurnResponse:
    """The fit so far. ``previous``: the object's homography at the last push frame (9 values,
    row-major; None when the last frame was not a push frame). ``omega``: the turn rate
    (rad/s) commanded at that frame. Sums over push frames: ``commanded`` of |omega dt|,
    ``product`` of omega dt * dtheta, ``square`` of (omega dt)^2 (rad, rad^2)."""

    previous: tuple | None = None
    omega: float = 0.0
    commanded: float = 0.0
    product: float = 0.0
    square: float = 0.0

    def ratio(self) -> float | None:
        """The achieved over the commanded turn; None before ``MIN_COMMANDED_TURN``."""
        if self.commanded < MIN_COMMANDED_TURN or self.square <= 0.0:
            return None
        return self.product / self.square


def response_step(response: TurnResponse, H: np.ndarray | None, omega: float, *,
                  pushing: bool, period: float) -> TurnResponse:
    """The fit after one frame ``period`` seconds after the last. ``H``: the object's
    homography this frame (None: not seen); ``omega``: the turn rate (rad/s) commanded from
    this frame on; ``pushing``: the pushers push along a face from this frame on. The turn
    since the last frame counts when both frames are push frames."""
    if H is None:
        return dataclasses.replace(response, previous=None)
    H = np.asarray(H, dtype=float)
    sums = (response.commanded, response.product, response.square)
    if response.previous is not None:
        dtheta = float(rigid_pose(np.reshape(response.previous, (3, 3)), H)[2])
        turn = response.omega * period
        sums = (sums[0] + abs(turn), sums[1] + turn * dtheta, sums[2] + turn * turn)
    if not pushing:
        return TurnResponse(None, 0.0, *sums)
    return TurnResponse(tuple(float(x) for x in H.ravel()), float(omega), *sums)


def radius_scale(ratio: float | None, current: float = 1.0) -> float:
    """The factor on the turning radius after a fitted ``ratio``: ``current`` unless the ratio
    is below ``SLOW_RESPONSE``, then 1 / ratio up to ``MAX_RADIUS_SCALE`` (never below
    ``current``)."""
    if ratio is None or not math.isfinite(ratio) or ratio >= SLOW_RESPONSE:
        return current
    return max(current, min(MAX_RADIUS_SCALE, 1.0 / max(ratio, 1.0 / MAX_RADIUS_SCALE)))


def pack(response: TurnResponse) -> np.ndarray:
    """``response`` as 13 numbers (for a discrete state)."""
    previous = (math.nan,) * 9 if response.previous is None else response.previous
    return np.array([*previous, response.omega, response.commanded, response.product,
                     response.square])


def unpack(vector: np.ndarray) -> TurnResponse:
    """The inverse of :func:`pack`."""
    v = [float(x) for x in vector]
    return TurnResponse(None if math.isnan(v[0]) else tuple(v[:9]), *v[9:])

