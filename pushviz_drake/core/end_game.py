"""The end game: what is left when the last leg stalls close to the target.

The paper's law stalls beside its goal: once the target lies abeam of the object, inside the
turning circle the pushing points allow, alpha_bar drifts to 90 degrees, v = k_rho rho
cos(alpha) fades and a few degrees of yaw and a centimetre or two of position stay (the
stall module's reason to exist). A new plan of the usual shape cannot mend that cheaply:
every plan ends with a straight push of ``final_approach`` onto the target, so the object is
first taken 0.3 m away and brought back, with two face switches. A box heavier than planned
stalls the same way sooner (the weaker pusher's share falls below what moves it).

What is left is small, and two primitives finish it:

- a **turn in place** to the target's heading (:mod:`pushviz_drake.core.turning`: G held on its
  pivot), where what it sweeps fits and the yaw left is worth it (where
  it does not fit, a yaw left of more than a degree is the planner's again). The pushers'
  room all round, which a turn in a plan needs, is not asked for: they are beside the object
  already, and their way round it keeps in view (:mod:`pushviz_drake.core.approach`). With
  it, random 200 scenario 0039, its target with a short face beside the image's edge,
  stalled 1.3 cm and 3.8 deg off and was replanned into a manoeuvre away and back until it
  ran out of time; without it, it parks;
- a **straight final leg** onto the target along the face whose motion direction points
  most nearly at it, so that the law homes on a target ahead of the object, where it
  converges, instead of abeam.

Everything is in the plan frame P of the object now (:mod:`pushviz_drake.core.planning`):
the target ``goal`` measured through the homographies, no camera model.
"""

from __future__ import annotations

import math

import numpy as np

from pushviz_drake.core.planning import Leg, PlanSettings, PushAxis, make_checker
from pushviz_drake.core.turn_planning import turn_fits

#: A stall within this distance (m of G) of the target is finished by the end game.
END_GAME_DISTANCE = 0.1
#: Yaw errors (rad) from which the end game turns in place before its final leg; below, the
#: final leg's law takes them out on its own.
END_GAME_TURN = math.radians(0.5)
#: Without a turn (its room does not fit, or the pushers cannot turn the object in place),
#: the most yaw (rad) the end game leaves to a final leg of a few centimetres: the law takes
#: out no more over so short a push.
END_GAME_YAW = math.radians(1.0)
#: The final leg's motion direction must point at least this much (cosine) towards the
#: target (a face pushed sideways to it would stall again).
MIN_ALIGNMENT = 0.3
#: Sample spacing (m) of the final leg's straight path.
STEP = 0.005


def end_game_legs(goal: np.ndarray, footprint: np.ndarray, workspace: np.ndarray,
                  axes: tuple[PushAxis, ...], settings: PlanSettings) -> tuple[Leg, ...] | None:
    """The end game's legs from the object now (the origin of P) to ``goal`` (x, y, yaw in P):
    a turn in place to the goal's heading when the yaw left is at least ``END_GAME_TURN``,
    pushers can turn the object in place (``settings.turn_room`` > 0) and the turn fits
    here; then a straight leg onto the goal along the axis and sense whose motion direction
    (at the heading after the turn) points most nearly at it, whose path the validity test
    of every plan accepts. None when the goal is farther than ``END_GAME_DISTANCE``, when
    more than ``END_GAME_YAW`` is left and no turn is made, or when no axis points at least
    ``MIN_ALIGNMENT`` towards it with a valid path."""
    goal = np.asarray(goal, dtype=float)
    offset = goal[:2]
    distance = float(np.hypot(*offset))
    if distance > END_GAME_DISTANCE:
        return None
    start = np.zeros(3)
    legs: list[Leg] = []
    yaw = abs(float(goal[2]))
    if (settings.turn_room > 0.0 and yaw >= END_GAME_TURN
            and turn_fits(start, float(goal[2]), footprint, workspace, settings,
                          room_all_round=False)):
        legs.append(Leg.turning(start, float(goal[2])))
        start = np.array([0.0, 0.0, goal[2]])
    elif yaw > END_GAME_YAW:
        return None
    checker = make_checker(footprint, workspace, settings.room, start, goal)
    c, s = math.cos(start[2]), math.sin(start[2])
    rotation = np.array([[c, -s], [s, c]])
    heading = offset / distance if distance > 1e-9 else None
    ranked = []
    for index, axis in enumerate(axes):
        for forward in (True, False) if axis.reversible else (True,):
            y = rotation @ (np.asarray(axis.y, dtype=float) * (1.0 if forward else -1.0))
            alignment = 1.0 if heading is None else float(y @ heading)
            ranked.append((alignment, index, forward))
    n = max(2, int(math.ceil(distance / STEP)) + 1)
    fraction = np.linspace(0.0, 1.0, n)[:, None]
    poses = start + fraction * (goal - start)
    for alignment, index, forward in sorted(ranked, reverse=True):
        if alignment < MIN_ALIGNMENT:
            break
        if checker.path_valid(poses, axes[index]):
            return (*legs, Leg.along(index, forward, poses))
    return None
