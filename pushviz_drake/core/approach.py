"""Getting the pushers from anywhere to their pushing points (a step the paper leaves out).

All of this works in the object's own frame O (metres), reached from the image through the
object's measured homography: the pushers' top markers and the object's top face lie in one
plane (see the scene docs), so ``H^-1`` carries a pusher's image position into O without any
camera model. Planning is redone every frame, so the object moving a little does no harm.

Phases of one pusher: ``TRAVEL`` to a standoff point behind its pushing point (around the
object, never through it), ``ALIGN`` (turn on the spot to the motion direction), ``CONTACT``
(creep forward until touching), then ``PUSH`` (the visual servo takes over). After a stall the
pushers ``RETREAT`` (back away from the object) and start again from ``TRAVEL`` with the newly
selected pushing points.
"""

from __future__ import annotations

import dataclasses
import functools
import heapq
import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from pushviz_drake.core.angles import signed_angle
from pushviz_drake.core.polygon import (
    depths_inside,
    edge_distances,
    face_normals,
    inflate_polygon,
    point_in_polygon,
    segment_hits_polygon,
)


class Phase(IntEnum):
    TRAVEL = 0
    ALIGN = 1
    CONTACT = 2
    PUSH = 3
    DONE = 4
    STOPPED = 5
    RETREAT = 6


#: Why the pushers were halted (telemetry ``stop_reason``, an index into this): not halted, a
#: stall with no re-selection left, the object or a pusher out of sight for longer than
#: the adapter's lost_timeout, no plan to the target (the ``auto`` planner), or the object
#: not moving while pushed (:class:`~pushviz_drake.core.stall.StillTest`).
STOP_REASONS = ("", "stalled", "lost sight", "infeasible", "cannot move")


@dataclass(frozen=True)
class ApproachTargets:
    """Where one pusher has to be, in the object frame O (metres)."""

    #: Pushing point on the contour.
    point: np.ndarray
    #: Pusher centre while touching the point (``point - radius * y``).
    contact: np.ndarray
    #: Pusher centre at the standoff, behind the contact pose.
    standoff: np.ndarray
    #: Inward unit normal of the contour at ``point``.
    normal: np.ndarray
    #: Unit direction the pusher pushes in (the motion direction, or for a turn the normal).
    direction: np.ndarray


def approach_targets(
    point: np.ndarray, normal: np.ndarray, direction: np.ndarray, *, radius: float,
    standoff: float
) -> ApproachTargets:
    """Contact and standoff poses of a round pusher that pushes ``point`` along ``direction``
    (the motion direction y_O, or for a turn the normal).

    ``normal`` is the contour's inward unit normal at ``point``: a disc touching the contour
    there has its centre at ``point - radius * normal``. The standoff lies ``standoff`` behind
    that along ``direction``, so driving straight along it from there makes contact.
    """
    y = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    point = np.asarray(point, dtype=float)
    contact = point - radius * np.asarray(normal, dtype=float)
    return ApproachTargets(
        point=point,
        contact=contact,
        standoff=contact - standoff * y,
        normal=np.asarray(normal, dtype=float),
        direction=y,
    )


def standoff_within(targets: ApproachTargets, region: np.ndarray, shortest: float,
                    margin: float = 0.0) -> ApproachTargets:
    """``targets`` with the standoff moved towards the contact, no nearer than ``shortest``
    (m) behind it, as far as it takes to bring it ``margin`` (m) inside the convex CCW
    ``region`` (the workspace in the object frame): beside the table's or the image's edge a
    pusher lines up closer to the object instead of leaving the view. Unchanged when already
    inside."""
    region = np.asarray(region, dtype=float)
    outward = -face_normals(region)
    full = float(np.linalg.norm(targets.contact - targets.standoff))
    # Inside edge i at distance s behind the contact: depth_i + s * leave_i <= 0.
    depth = np.einsum("ij,ij->i", outward, targets.contact - region) + float(margin)
    leave = -outward @ targets.direction
    with np.errstate(divide="ignore"):
        limits = np.where(leave > 1e-12, -depth / np.where(leave > 1e-12, leave, 1.0), np.inf)
    s = max(float(shortest), min(full, float(np.min(limits))))
    if s >= full:
        return targets
    return dataclasses.replace(targets, standoff=targets.contact - s * targets.direction)


#: How far (m) outside the obstacle the planner's corner waypoints lie.
WAYPOINT_MARGIN = 0.02
#: How far (m) beyond the planner's waypoints a pusher beside the obstacle first steps out.
STEP_OUT_MARGIN = 0.01
#: A pusher this far (m) or less inside the planner's waypoint polygon is on it, not beside
#: the obstacle, unless it is already stepping out (then any depth counts: a hysteresis band
#: of this width). Without the band a pusher that reached a corner waypoint was inside in one
#: frame and outside in the next (rendered corner noise of a millimetre): it was sent
#: alternately 1 cm out and on to the next corner, turned on the spot towards each in turn and
#: never drove again (3 of the 20 paper-like scenarios timed out so in rendered mode). Without
#: the hysteresis the same happened at the band's inner edge (scenario 0002 of that suite).
WAYPOINT_TOLERANCE = 0.005


def step_out_point(
    start: np.ndarray,
    goal: np.ndarray,
    obstacle: np.ndarray,
    *,
    waypoint_margin: float = WAYPOINT_MARGIN,
    stepping_out: bool = False,
) -> np.ndarray | None:
    """Where a pusher beside the obstacle first steps out to, or None when it need not.

    A ``start`` inside the waypoint polygon (the obstacle grown by ``waypoint_margin``) by more
    than ``WAYPOINT_TOLERANCE`` (by anything when ``stepping_out``: it was sent out last frame),
    with the goal not in sight, steps straight out through the polygon's nearest edge to
    ``STEP_OUT_MARGIN`` beyond it. None as well when that step would not leave the polygon
    (a start deep inside, touching the object).
    """
    corners = inflate_polygon(obstacle, waypoint_margin)
    distances = edge_distances(corners, start)
    i = int(np.argmin(distances))  # the nearest edge; distances[i] is the depth inside
    tolerance = 0.0 if stepping_out else WAYPOINT_TOLERANCE
    if not (
        point_in_polygon(start, corners)
        and distances[i] > tolerance
        and segment_hits_polygon(start, goal, obstacle)
    ):
        return None
    edge = corners[(i + 1) % len(corners)] - corners[i]
    out = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)
    step = start + out * (float(distances[i]) + STEP_OUT_MARGIN)
    return None if point_in_polygon(step, corners) else step


def plan_path_around(
    start: np.ndarray,
    goal: np.ndarray,
    obstacle: np.ndarray,
    *,
    waypoint_margin: float = WAYPOINT_MARGIN,
    region: np.ndarray | None = None,
    margin: float = 0.0,
) -> list[np.ndarray]:
    """Shortest waypoint list from ``start`` to ``goal`` that keeps out of a convex obstacle.

    A visibility graph over the obstacle's vertices pushed out by ``waypoint_margin`` (so that
    edges between neighbouring waypoints clear the obstacle). Returns the waypoints after
    ``start``, ending with ``goal``. A ``start`` closer to the obstacle than those waypoints
    (by more than ``WAYPOINT_TOLERANCE``), with the goal not in sight, first steps straight out
    (:func:`step_out_point`): from right beside the obstacle the way to the next corner runs
    almost along its boundary, and a pusher following it with any heading error would touch
    the object. A ``start`` inside the obstacle (a pusher already touching the object) that
    cannot step out leaves the obstacle through its nearest vertex. ``region``, ``margin``:
    the workspace the way round keeps to where it can (:func:`_path_via_corners`).
    """
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    step = step_out_point(start, goal, obstacle, waypoint_margin=waypoint_margin)
    if step is not None:
        return [step, *plan_path_around(step, goal, obstacle, waypoint_margin=waypoint_margin,
                                        region=region, margin=margin)]
    return _path_via_corners(start, goal, obstacle, waypoint_margin=waypoint_margin,
                             region=region, margin=margin)


def _path_via_corners(
    start: np.ndarray, goal: np.ndarray, obstacle: np.ndarray, *, waypoint_margin: float,
    region: np.ndarray | None = None, margin: float = 0.0,
) -> list[np.ndarray]:
    """:func:`plan_path_around` without the step out: Dijkstra over the visibility graph.
    With ``region`` (convex CCW, the workspace in the same frame) the corners less than
    ``margin`` inside it are left out, while a way round without them exists (the pushers
    go round the side of the object that keeps them in view)."""
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    obstacle = np.ascontiguousarray(obstacle, dtype=float)
    corners = inflate_polygon(obstacle, waypoint_margin)
    if region is not None:
        inside = depths_inside(region, corners) >= margin
        if not np.all(inside):
            path = _dijkstra(start, goal, obstacle, corners, waypoint_margin, inside)
            if path is not None:
                return path
    path = _dijkstra(start, goal, obstacle, corners, waypoint_margin,
                     np.ones(len(corners), dtype=bool))
    return [goal] if path is None else path


def _dijkstra(start, goal, obstacle, corners, waypoint_margin, allowed):
    """The shortest waypoints after ``start`` to ``goal`` over the corners ``allowed``
    (bool per corner) that see each other past the obstacle; None without a way."""
    nodes = [start, goal, *corners]
    corner_sight, corner_lengths = _corner_graph(
        obstacle.tobytes(), obstacle.shape, float(waypoint_margin)
    )

    def visible(i: int, j: int) -> bool:
        if i >= 2 and j >= 2:
            return bool(corner_sight[i - 2, j - 2])
        return not segment_hits_polygon(nodes[i], nodes[j], obstacle)

    def length(i: int, j: int) -> float:
        if i >= 2 and j >= 2:
            return float(corner_lengths[i - 2, j - 2])
        return float(np.linalg.norm(nodes[j] - nodes[i]))

    # Dijkstra from node 0 to node 1.
    count = len(nodes)
    dist = np.full(count, np.inf)
    prev = np.full(count, -1)
    dist[0] = 0.0
    heap = [(0.0, 0)]
    start_inside = point_in_polygon(start, obstacle)
    while heap:
        d, i = heapq.heappop(heap)
        if d > dist[i]:
            continue
        if i == 1:
            break
        for j in range(count):
            if j == i or (j >= 2 and not allowed[j - 2]):
                continue
            if not (visible(i, j) or (i == 0 and start_inside and j >= 2)):
                continue
            nd = d + length(i, j)
            if nd < dist[j]:
                dist[j] = nd
                prev[j] = i
                heapq.heappush(heap, (nd, j))
    if not np.isfinite(dist[1]):
        return None
    path = []
    k = 1
    while k != 0:
        path.append(nodes[k])
        k = int(prev[k])
    return path[::-1]


@functools.lru_cache(maxsize=256)
def _corner_graph(data: bytes, shape: tuple, waypoint_margin: float):
    """Which of the waypoint corners see each other past the obstacle, and how far apart
    they are: (n, n) arrays, the same every frame for one obstacle and margin."""
    obstacle = np.frombuffer(data, dtype=float).reshape(shape)
    corners = inflate_polygon(obstacle, waypoint_margin)
    n = len(corners)
    sight = np.zeros((n, n), dtype=bool)
    lengths = np.zeros((n, n))
    for a in range(n):
        for b in range(n):
            if a != b:
                sight[a, b] = not segment_hits_polygon(corners[a], corners[b], obstacle)
                lengths[a, b] = float(np.linalg.norm(corners[b] - corners[a]))
    sight.flags.writeable = False
    lengths.flags.writeable = False
    return sight, lengths


def go_to_point(
    position: np.ndarray,
    heading: np.ndarray,
    goal: np.ndarray,
    *,
    max_speed: float,
    k_heading: float = 3.0,
    slow_radius: float = 0.05,
) -> tuple[float, float]:
    """Unicycle (v, omega) that drives forward towards ``goal`` (frame-agnostic).

    Turns on the spot while the goal is more than 60 degrees off the heading, then drives with a
    speed that falls with the heading error and near the goal.
    """
    to_goal = np.asarray(goal, dtype=float) - np.asarray(position, dtype=float)
    distance = float(np.linalg.norm(to_goal))
    if distance < 1e-9:
        return 0.0, 0.0
    error = signed_angle(heading, to_goal)
    omega = k_heading * error
    if abs(error) > np.pi / 3:
        return 0.0, omega
    v = max_speed * np.cos(error) ** 2 * min(1.0, distance / slow_radius)
    return float(v), float(omega)


def turn_to(heading: np.ndarray, direction: np.ndarray, *, k_heading: float = 3.0) -> float:
    """Angular speed that turns ``heading`` onto ``direction`` on the spot."""
    return float(k_heading * signed_angle(heading, direction))


def path_length(start: np.ndarray, goal: np.ndarray, obstacle: np.ndarray,
                region: np.ndarray | None = None, margin: float = 0.0) -> float:
    """Length of :func:`plan_path_around` from ``start`` to ``goal`` around ``obstacle``."""
    points = [np.asarray(start, dtype=float),
              *plan_path_around(start, goal, obstacle, region=region, margin=margin)]
    return float(sum(np.linalg.norm(b - a) for a, b in zip(points[:-1], points[1:], strict=True)))


#: A pairing in use gives way to the other only when that one's longer path is this much
#: shorter (m): with the corners' noise the two can be within millimetres of each other.
REPAIR_GAIN = 0.05


def assign_pushers(
    positions: np.ndarray, targets: tuple[np.ndarray, np.ndarray], obstacle: np.ndarray,
    region: np.ndarray | None = None, margin: float = 0.0, current: tuple[int, int] | None = None,
) -> tuple[int, int]:
    """Which pusher goes to which target: (index for target 0, index for target 1).

    The pairing whose longer path around ``obstacle`` is shorter (ties: the shorter total).
    Minimising the longer path, rather than the total, keeps a pusher from being sent past
    the other along the same side of the object: the one in front takes the far target.
    Positions, targets, obstacle (and the workspace ``region`` the paths keep ``margin``
    inside where they can) in one frame. With the pairing in use (``current``), the other
    one only if its longer path is ``REPAIR_GAIN`` shorter: on the way, one pusher can come
    to stand on the other's straight way in, and then the one behind waits for good
    (:func:`must_yield`) unless they trade targets.
    """
    p = np.asarray(positions, dtype=float)
    d = [[path_length(p[i], targets[j], obstacle, region, margin) for j in (0, 1)]
         for i in (0, 1)]
    # (longer, total) path of each pairing.
    cost = {(0, 1): (max(d[0][0], d[1][1]), d[0][0] + d[1][1]),
            (1, 0): (max(d[1][0], d[0][1]), d[1][0] + d[0][1])}
    if current is not None:
        other = (current[1], current[0])
        return current if cost[current][0] <= cost[other][0] + REPAIR_GAIN else other
    return (0, 1) if cost[(0, 1)] <= cost[(1, 0)] else (1, 0)


#: Arrival tolerances of the approach phases (object frame).
STANDOFF_TOLERANCE = 0.015  # m
ALIGN_TOLERANCE = math.radians(2.0)  # rad
CONTACT_TOLERANCE = 0.004  # m


def approach_command(
    phase: Phase,
    *,
    position: np.ndarray,
    heading: np.ndarray,
    targets: ApproachTargets,
    obstacle: np.ndarray,
    max_speed: float,
    stepping_out: bool = False,
    region: np.ndarray | None = None,
    margin: float = 0.0,
) -> tuple[float, float, bool, bool]:
    """(v, omega, arrived, stepping_out) of one pusher in an approach phase, all in the object
    frame.

    ``obstacle``: the object's footprint grown by the pusher radius plus a clearance. TRAVEL
    follows :func:`plan_path_around` to the standoff; ALIGN turns on the spot to the push
    direction ``targets.direction``; CONTACT creeps at half speed towards the pushing point
    until the pusher's rim is within ``CONTACT_TOLERANCE`` of the contour's tangent line at
    the point (pushing along an oblique direction slides the pusher along the face, so the
    contact position itself is not a goal).
    The returned ``stepping_out`` says that TRAVEL sent the pusher out from beside the object
    (:func:`step_out_point`); the caller passes it back next frame, which keeps the pusher
    stepping out until it has left the waypoint polygon. ``region``, ``margin``: the
    workspace (object frame) the way round keeps ``margin`` inside where it can
    (:func:`_path_via_corners`).
    """
    position = np.asarray(position, dtype=float)
    if phase == Phase.TRAVEL:
        if np.linalg.norm(targets.standoff - position) < STANDOFF_TOLERANCE:
            return 0.0, 0.0, True, False
        escape_zone = inflate_polygon(obstacle, ESCAPE_MARGIN)
        if point_in_polygon(position, escape_zone):
            # Too close to the object to plan around it (a start next to it, or a robot
            # knocked against it): get clear first, or it drags the object along.
            v, omega = escape_command(position, heading, escape_zone, max_speed=max_speed)
            return v, omega, False, False
        # step_out_point is plan_path_around's first step, here with the hysteresis.
        step = step_out_point(position, targets.standoff, obstacle, stepping_out=stepping_out)
        if step is None:
            waypoint = _path_via_corners(
                position, targets.standoff, obstacle, waypoint_margin=WAYPOINT_MARGIN,
                region=region, margin=margin,
            )[0]
        else:
            waypoint = step
        v, omega = go_to_point(position, heading, waypoint, max_speed=max_speed)
        return v, omega, False, step is not None
    if phase == Phase.ALIGN:
        error = abs(signed_angle(heading, targets.direction))
        return 0.0, turn_to(heading, targets.direction), bool(error < ALIGN_TOLERANCE), False
    if phase == Phase.CONTACT:
        gap = float((targets.contact - position) @ targets.normal)
        if gap < CONTACT_TOLERANCE:
            return 0.0, 0.0, True, False
        v, omega = go_to_point(
            position, heading, targets.point, max_speed=0.5 * max_speed, slow_radius=0.02
        )
        return v, omega, False, False
    return 0.0, 0.0, False, False


#: TRAVEL first drives a pusher straight out of the obstacle grown by this much (m; negative:
#: shrunk, to a pusher within half the clearance of the object, about to drag it along).
#: Between there and the planned path (the obstacle grown by the planner's waypoint margin)
#: lies a band of several cm, so escaping and following the path do not alternate.
ESCAPE_MARGIN = 0.0
#: escape_command drives (forwards or backwards) once its heading is within this angle of
#: the way out; otherwise it turns on the spot first.
ESCAPE_CONE = math.radians(30.0)


def escape_command(
    position: np.ndarray, heading: np.ndarray, obstacle: np.ndarray, *, max_speed: float
) -> tuple[float, float]:
    """(v, omega) that takes a pusher inside ``obstacle`` (the grown footprint, convex CCW,
    object frame) out through its nearest edge: straight along the edge's outward normal,
    forwards or backwards whichever is nearer, after turning on the spot onto that line."""
    a = np.asarray(obstacle, dtype=float)
    i = int(np.argmin(edge_distances(a, position)))
    edge = a[(i + 1) % len(a)] - a[i]
    out = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)
    heading = np.asarray(heading, dtype=float)
    along = float(heading @ out) / float(np.linalg.norm(heading))
    if abs(along) >= math.cos(ESCAPE_CONE):
        return math.copysign(float(max_speed), along), 0.0
    return 0.0, turn_to(heading, out if along >= 0.0 else -out)


def retreat_command(
    position: np.ndarray,
    heading: np.ndarray,
    obstacle: np.ndarray,
    *,
    max_speed: float,
    margin: float = 0.02,
) -> tuple[float, float, bool]:
    """(v, omega, done) of a pusher moving straight away from the object (object frame).

    Until its centre is ``margin`` outside ``obstacle`` (the footprint grown by the pusher
    radius plus a clearance), from where TRAVEL can plan around the object, it leaves along
    the outward normal of the nearest edge (:func:`escape_command`): backwards, after a push
    along a face's normal, at once; a robot that was turning the object (its heading along
    the face's edge, where driving would drag the object) first turns on the spot.
    """
    position = np.asarray(position, dtype=float)
    grown = inflate_polygon(obstacle, margin)
    if not point_in_polygon(position, grown):
        return 0.0, 0.0, True
    v, omega = escape_command(position, heading, grown, max_speed=max_speed)
    return v, omega, False


def must_yield(
    positions: np.ndarray,
    headings: np.ndarray,
    remaining: np.ndarray,
    *,
    radius: float,
    clearance: float = 0.05,
    cone: float = math.radians(70.0),
) -> tuple[bool, bool]:
    """Which pusher stops translating so the two do not drive into each other.

    A pusher yields when the other is closer than ``2 radius + clearance`` and lies within
    ``cone`` of its heading. When both would, only the one with more ``remaining`` distance
    to go yields, so one always moves on (no deadlock).
    """
    p = np.asarray(positions, dtype=float)
    gap = float(np.linalg.norm(p[1] - p[0]))
    if gap >= 2.0 * radius + clearance:
        return False, False
    ahead = [abs(signed_angle(headings[i], p[1 - i] - p[i])) < cone for i in (0, 1)]
    if ahead[0] and ahead[1]:
        return (True, False) if remaining[0] > remaining[1] else (False, True)
    return bool(ahead[0]), bool(ahead[1])
