"""Following a :class:`~pushviz_drake.core.planning.Plan` one camera frame at a time.

The servo of one leg is the paper's law (24)-(25) steering towards an image goal. Along a leg
the goal is a *carrot*: the planned pose ``lookahead`` metres (of G's path) beyond the point
of the leg nearest to the object now, so the object follows the planned path at the law's
cruising speed instead of stopping at every sample. At a leg's end (a cusp: the pushers
switch faces) the carrot runs on straight past it and the leg is done once the object has
passed the end (within ``leg_tolerance``, looser than the scenario's final tolerance, and
``drift_distance`` of it); the last leg ends at the target image itself. When the object
is farther than ``drift_distance`` or ``drift_angle`` from the leg's path, the plan is made
again from the current image. A turn in place aims at its end pose and is done when the yaw is
within ``turn_tolerance`` of it. A plan may end with a turn on the target: the leg into it
ends at the target's position (``last_pivot_tolerance``), and the turn lasts until the servo
stops, or until it stalls, G off by more than the servo's tolerance, which the end game then
takes out (:mod:`pushviz_drake.core.end_game`).

Poses are in the plan frame P (:mod:`pushviz_drake.core.planning`), measured through the
object's homography only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.angles import wrap_angle
from pushviz_drake.core.planning import TURN_ARC, Plan


@dataclass(frozen=True)
class FollowSettings:
    """How legs are followed (metres of G's path and radians)."""

    lookahead: float = 0.4
    leg_tolerance: float = 0.02
    drift_distance: float = 0.15
    drift_angle: float = math.radians(35.0)
    #: Within this distance (m) of the target the last leg's carrot gives way to the target
    #: itself (the paper's law homes on it, as a single leg does).
    home_distance: float = 0.3
    #: Weight (m per rad) of the heading in the distance to a path sample.
    heading_weight: float = 0.2
    #: A turn in place is done within this yaw (rad) of its goal; one just before the last leg
    #: within ``final_turn_tolerance`` (the short final push has little room to take out what
    #: is left).
    turn_tolerance: float = math.radians(2.0)
    final_turn_tolerance: float = math.radians(0.5)
    #: The leg into a turn that ends the plan ends this far (m) before its end, not
    #: ``leg_tolerance``: no push after the turn takes out what G falls short.
    last_pivot_tolerance: float = 0.0


@dataclass(frozen=True)
class Progress:
    """Where the object stands on the plan: the leg and the arc length (m) reached on it."""

    leg: int = 0
    arc: float = 0.0


@dataclass(frozen=True)
class FollowStep:
    """One frame of following: the new progress, the goal pose in P (None: the final target
    itself), and what happened: "follow", "leg done" or "drift"."""

    progress: Progress
    goal: np.ndarray | None
    event: str


def nearest_on_leg(leg, pose: np.ndarray, arc_from: float, heading_weight: float):
    """Index of the sample of ``leg`` at or beyond arc length ``arc_from`` nearest to ``pose``
    (position plus ``heading_weight`` times the heading difference), and that distance's
    position and heading parts."""
    first = int(np.searchsorted(leg.arc, arc_from, side="left"))
    first = min(first, len(leg.arc) - 1)
    samples = leg.poses[first:]
    d_pos = np.hypot(samples[:, 0] - pose[0], samples[:, 1] - pose[1])
    d_yaw = np.abs(wrap_angle(samples[:, 2] - pose[2]))
    k = int(np.argmin(d_pos + heading_weight * d_yaw))
    return first + k, float(d_pos[k]), float(d_yaw[k])


def follow_step(plan: Plan, progress: Progress, pose: np.ndarray,
                settings: FollowSettings) -> FollowStep:
    """The goal for this frame and the event, from the object's pose now (in P)."""
    leg = plan.legs[progress.leg]
    n = len(plan.legs)
    if leg.turn:
        # A last turn is never done: it holds the target's heading until the servo stops on
        # the target, or until the stall test ends it (G farther off than the servo's
        # tolerance: the end game's straight leg follows).
        tolerance = (0.0 if progress.leg == n - 1
                     else settings.final_turn_tolerance if progress.leg == n - 2
                     else settings.turn_tolerance)
        return _turn_step(leg, progress, pose, tolerance, settings.drift_distance)
    last = progress.leg == n - 1
    # The leg into a last turn ends at the target's position itself.
    into_last_turn = progress.leg == n - 2 and bool(plan.legs[-1].turn)
    end_tolerance = settings.last_pivot_tolerance if into_last_turn else settings.leg_tolerance
    index, d_pos, d_yaw = nearest_on_leg(leg, pose, progress.arc, settings.heading_weight)
    arc = max(progress.arc, float(leg.arc[index]))
    new = Progress(progress.leg, arc)
    end = leg.goal
    carrot = arc + settings.lookahead
    tangent = end_tangent(leg)
    to_end = math.hypot(*(pose[:2] - end[:2]))
    passed = float((pose[:2] - end[:2]) @ tangent) >= -end_tolerance
    if last and (to_end < settings.home_distance or passed):
        return FollowStep(new, None, "follow")  # homing on the target: the paper's law
    if not last and passed and to_end < settings.drift_distance:
        # A leg ends where the object passes its end (along the end's direction of travel),
        # near enough to it; the carrot runs on past the end, so the law does not brake.
        return FollowStep(Progress(progress.leg + 1, 0.0), None, "leg done")
    if d_pos > settings.drift_distance or d_yaw > settings.drift_angle:
        return FollowStep(new, None, "drift")
    if carrot >= leg.length:
        goal = end.copy()
        goal[:2] += (carrot - leg.length) * end_tangent(leg)
        return FollowStep(new, goal, "follow")
    k = int(np.searchsorted(leg.arc, carrot, side="left"))
    return FollowStep(new, leg.poses[min(k, len(leg.poses) - 1)].copy(), "follow")


def end_tangent(leg) -> np.ndarray:
    """Unit direction in which G travels at the end of ``leg`` (P)."""
    k = max(0, len(leg.poses) - 6)
    d = leg.poses[-1, :2] - leg.poses[k, :2]
    n = float(np.hypot(*d))
    return d / n if n > 1e-9 else np.zeros(2)


def _turn_step(leg, progress: Progress, pose: np.ndarray, tolerance: float,
               drift_distance: float) -> FollowStep:
    """Following a turn in place: its goal is its end pose; it is done within ``tolerance`` of
    the goal's yaw (0 for a last turn: never) and drifts when G has moved
    ``drift_distance`` off the pivot."""
    error = abs(float(wrap_angle(leg.goal[2] - pose[2])))
    arc = max(progress.arc, leg.length - TURN_ARC * error)
    if error < tolerance:
        return FollowStep(Progress(progress.leg + 1, 0.0), None, "leg done")
    if math.hypot(*(pose[:2] - leg.goal[:2])) > drift_distance:
        return FollowStep(Progress(progress.leg, arc), None, "drift")
    return FollowStep(Progress(progress.leg, arc), leg.goal.copy(), "follow")
