"""Turning the object in place: the two pushers on opposite faces, a couple about G.

One face pushed by two robots turns the object no tighter than D / mu (the friction at the
face must supply the floor's lateral force, see ``select_task``), which on a 0.4 m deep box is
0.54 m for G. The *turn* primitive instead puts one robot on each of two opposite parallel
faces, at the ends that give the same sense of torque (points P1 on the face whose inward
normal is n, P2 on the opposite face, inward normal -n). Each robot drives its contact point
along the circle about G that the point describes when the object turns about G at omega:
the velocity omega z x r_i of that body point. Both contacts then move as points of one rigid
body turning about G, so they stick (no sliding along the faces) and the object can only turn
about G; the floor's friction on a uniform-pressure footprint resists that turn with a pure
moment, which the two pushes balance with equal and opposite normal forces, a couple (zero net
force, so nothing pushes G aside). Where the robots lag or lead, each also steers back onto
its contact position (gain ``k_track``). In the plant the couple does not hold G on its own
(a turn by 52 deg moved it 3.3 cm), so both robots also add the velocity that takes G back
to the pivot (:func:`pivot_velocity`). The achievable turning radius of G is zero; what a
turn needs is room: the footprint swept about G and the robots beside it
(:func:`turn_body`; the planner checks the sweep of each turn, not the whole disc).

The turn rate is set from the yaw error to the goal measured through the object's
homographies only (the rigid part of H_now^-1 H_goal: the object's own metric frame, no camera
model), saturated so that no robot exceeds its speed cap.

An object without a pair of parallel faces (a triangle, say) has no turn primitive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.angles import motion_frame_axes, signed_angle
from pushviz_drake.core.planning import rigid_pose
from pushviz_drake.core.polygon import face_normals
from pushviz_drake.core.push_points import NoPushingRegionError, PushPoints
from pushviz_drake.core.selection import Selection, image_state_for

#: Angle (rad) within which two inward face normals count as opposite.
PARALLEL_TOL = math.radians(5.0)
#: Distance (m) kept between a robot's contact point and the end of its face.
TURN_EDGE_MARGIN = 0.08
#: Clearance (m) beyond the swept footprint and robots that a turn keeps free.
TURN_CLEARANCE = 0.02
#: Gain (1/s) of the turn rate on the yaw error, before the speed cap.
K_TURN = 1.0
#: A turn in place that ends a plan stops the servo only once |phi_bar| is below this (rad)
#: as well as its own tolerance: a last push, which the paper's law homes on the target,
#: ends with the yaw a few hundredths of a degree off, and so does a last turn.
LAST_TURN_PHI = math.radians(0.05)
#: Gain (1/s) with which a turning robot steers back onto its contact position.
K_TRACK = 1.0
#: Fraction of the robots' speed cap the turn rate uses (the rest is for steering back onto
#: the contacts, for holding G on the pivot, and for the robots' centres lying a radius
#: beyond the pushing points). At 0.8 the last turn of random 200 scenario 0016 (139 deg,
#: projected) moved G 9.7 cm, the robot farther from its contact at its speed cap; at 0.4,
#: 2 mm.
TURN_SPEED_FRACTION = 0.4
#: Gain (1/s) and cap (m/s) of the velocity with which both turning robots take G back to
#: the pivot (:func:`pivot_velocity`): the couple does not hold G there in the plant (a
#: 52 deg turn of random 200 scenario 0002 moved it 3.3 cm, projected).
K_PIVOT = 1.5
PIVOT_SPEED = 0.02
#: Gap (m) to its contact below which a turning robot is not driven towards the face.
TURN_DEADBAND = 0.005


@dataclass(frozen=True)
class TurnPoints:
    """The pushing points of a turn in the object frame O (metres): ``P1`` and ``P2`` on two
    opposite faces, with those faces' inward normals ``n1`` and ``n2``; ``sense`` +1 turns
    the object counter-clockwise, -1 clockwise."""

    P1: np.ndarray
    P2: np.ndarray
    n1: np.ndarray
    n2: np.ndarray
    sense: int

    @property
    def normals(self) -> tuple[np.ndarray, np.ndarray]:
        return self.n1, self.n2


def _cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def turn_points(footprint: np.ndarray, sense: int, *, pusher_radius: float) -> TurnPoints | None:
    """The turn's pushing points for the sense ``sense`` (+1: CCW): over the pairs of opposite
    parallel faces, the points (``TURN_EDGE_MARGIN`` inside each face's ends) whose smaller
    torque arm about G for that sense is largest. None when no pair of faces gives both
    pushes that sense (no parallel faces, or faces too short)."""
    poly = np.asarray(footprint, dtype=float)
    normals = face_normals(poly)
    n_edges = len(poly)
    best = None
    for i in range(n_edges):
        for j in range(n_edges):
            if i == j or float(normals[i] @ -normals[j]) < math.cos(PARALLEL_TOL):
                continue
            arms = []
            for k in (i, j):
                n = normals[k]
                a, b = poly[k], poly[(k + 1) % n_edges]
                length = float(np.linalg.norm(b - a))
                if length <= 2.0 * TURN_EDGE_MARGIN:
                    break
                ends = [a + (b - a) * u for u in (TURN_EDGE_MARGIN / length,
                                                   1.0 - TURN_EDGE_MARGIN / length)]
                # Torque about G of a unit push along n at P: (P x n)_z.
                arm, point = max(((sense * _cross(p, n), p) for p in ends), key=lambda c: c[0])
                arms.append((arm, point, n))
            if len(arms) < 2 or min(arms[0][0], arms[1][0]) <= 0.0:
                continue
            score = min(arms[0][0], arms[1][0])
            if best is None or score > best[0]:
                best = (score, arms[0], arms[1])
    if best is None:
        return None
    (_, P1, n1), (_, P2, n2) = best[1], best[2]
    return TurnPoints(P1=P1.copy(), P2=P2.copy(), n1=n1.copy(), n2=n2.copy(), sense=int(sense))


def turn_selection(H: np.ndarray, H_goal: np.ndarray, footprint: np.ndarray, sense: int, *,
                   pusher_radius: float) -> Selection:
    """The selection of a turn in place of sense ``sense`` (+1: CCW) towards the goal image
    ``H_goal``: P_L and P_R the turn's points (:func:`turn_points`), y_O the push direction
    at P_L, G the reference point. Raises NoPushingRegionError when the object has no turn."""
    points = turn_points(footprint, sense, pusher_radius=pusher_radius)
    if points is None:
        raise NoPushingRegionError("the object has no pair of parallel faces to turn it by")
    y_O = points.n1
    x_axis, _ = motion_frame_axes(y_O)
    nan = math.nan
    push = PushPoints(
        P_L=points.P1, P_R=points.P2, gamma_L=nan, gamma_R=nan, gamma_min=nan, gamma_max=nan,
        r_L=points.P1, r_R=points.P2, r_L_x=float(points.P1 @ x_axis),
        r_L_y=float(points.P1 @ y_O), r_R_x=float(points.P2 @ x_axis),
        r_R_y=float(points.P2 @ y_O), beta_max=nan,
    )
    state, _, _ = image_state_for(H, H_goal, y_O)
    return Selection(y_O=y_O, push=push, normal_L=points.n1, normal_R=points.n2, state=state,
                     alpha_optimal=nan, feasible=True, searched=False, turn=int(sense))


def stop_phi_tolerance(selection: Selection, phi_tolerance: float) -> float:
    """The |phi_bar| (rad) below which the servo stops on ``selection`` in the last leg:
    ``phi_tolerance``, or at most ``LAST_TURN_PHI`` on a turn in place."""
    return min(phi_tolerance, LAST_TURN_PHI) if selection.turn else phi_tolerance


def turn_body(footprint: np.ndarray, *, pusher_radius: float) -> np.ndarray:
    """Points (K, 2) in the object frame that a turn in place keeps inside the workspace: the
    footprint's vertices and the robots' centres at their contact positions for either sense
    (the robots' centres stay in the workspace, as everywhere in a plan), each moved
    ``TURN_CLEARANCE`` farther from G. Empty (0, 2) when the object has no turn."""
    poly = np.asarray(footprint, dtype=float)
    centres = []
    for sense in (1, -1):
        points = turn_points(poly, sense, pusher_radius=pusher_radius)
        if points is None:
            return np.zeros((0, 2))
        centres += [p - pusher_radius * n
                    for p, n in zip((points.P1, points.P2), points.normals, strict=True)]
    body = np.vstack([poly, np.array(centres)])
    reach = np.linalg.norm(body, axis=1, keepdims=True)
    return body * (reach + TURN_CLEARANCE) / np.maximum(reach, 1e-12)


def turn_room_radius(footprint: np.ndarray, *, pusher_radius: float) -> float:
    """Radius (m) of the disc about G that contains every turn's sweep: the farthest point of
    :func:`turn_body` (the footprint's farthest vertex or a robot's centre, plus
    ``TURN_CLEARANCE``). 0 when the object has no turn."""
    body = turn_body(footprint, pusher_radius=pusher_radius)
    return float(np.max(np.linalg.norm(body, axis=1))) if len(body) else 0.0


def turn_rate(yaw_error: float, *, max_rate: float, k_turn: float = K_TURN) -> float:
    """The object's turn rate (rad/s) for a yaw error (rad) to the goal: k_turn times it,
    clipped to +-``max_rate``."""
    return float(np.clip(k_turn * yaw_error, -max_rate, max_rate))


def turn_command(H: np.ndarray, H_goal: np.ndarray, selection: Selection, *,
                 max_speed: float) -> tuple[float, float]:
    """(omega, yaw error) of a turn: the yaw error (rad) from the object now (homography
    ``H``) to the goal image (``H_goal``), the rigid part of H^-1 H_goal, and the turn rate
    (rad/s) :func:`turn_rate` gives it, capped so that the pushing point farther from G moves
    at ``TURN_SPEED_FRACTION`` of ``max_speed`` (m/s)."""
    error = float(rigid_pose(H, H_goal)[2])
    lever = max(float(np.linalg.norm(selection.push.P_L)),
                float(np.linalg.norm(selection.push.P_R)))
    return turn_rate(error, max_rate=TURN_SPEED_FRACTION * max_speed / lever), error


def pivot_velocity(H: np.ndarray, H_goal: np.ndarray, *, k_pivot: float = K_PIVOT,
                   max_speed: float = PIVOT_SPEED) -> np.ndarray:
    """The velocity (m/s, object frame) that takes G back to the turn's pivot, G of the goal
    image ``H_goal`` (the rigid part of H^-1 H_goal, as the yaw error): ``k_pivot`` times
    the offset, at most ``max_speed``."""
    offset = rigid_pose(H, H_goal)[:2]
    velocity = k_pivot * offset
    speed = float(np.linalg.norm(velocity))
    return velocity * (max_speed / speed) if speed > max_speed else velocity


def turn_pusher_command(position, heading, contact, normal, omega: float, *, k_omega: float,
                        max_speed: float, k_track: float = K_TRACK,
                        drift=(0.0, 0.0)) -> tuple[float, float]:
    """(v, omega_robot) of a differential-drive robot turning the object at ``omega`` (rad/s)
    about G from its ``contact`` position (its centre while touching the face whose inward
    normal is ``normal``); all vectors in the object frame O (m), ``heading`` a unit vector.

    Its wanted velocity is that of the body point at ``contact``, omega z x contact, plus
    ``drift`` (the velocity both robots give G, :func:`pivot_velocity`: the robot it points
    into its face pushes harder, the other gives way), plus ``k_track`` times its offset from
    the contact (along the face, and into the face beyond ``TURN_DEADBAND``, never away from
    it). The robot drives at that velocity's component along its heading (forwards only,
    capped at ``max_speed``) and turns at omega (the wanted direction is fixed in O, which
    turns at omega) plus ``k_omega`` times its heading error."""
    contact = np.asarray(contact, dtype=float)
    normal = np.asarray(normal, dtype=float)
    heading = np.asarray(heading, dtype=float)
    offset = contact - np.asarray(position, dtype=float)
    into = float(offset @ normal)
    along = offset - into * normal
    wanted = omega * np.array([-contact[1], contact[0]]) + np.asarray(drift, dtype=float) \
        + k_track * (along + max(into - TURN_DEADBAND, 0.0) * normal)
    if float(np.linalg.norm(wanted)) < 1e-9:
        return 0.0, 0.0
    v = float(np.clip(wanted @ heading, 0.0, max_speed))
    return v, omega + k_omega * float(signed_angle(heading, wanted))
