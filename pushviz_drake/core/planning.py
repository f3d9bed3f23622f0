"""Manoeuvre planning above the paper's law: legs of pushing along one body axis, forwards or
(the opposite face) backwards, found with OMPL's Reeds-Shepp state space.

Everything here is in the *plan frame* P: the object's own frame O at the moment the plan is
made, reached from the image through the object's measured homography (object top-face metres
to image pixels) and nothing else. The target pose in P is ``H_plan^-1 H_target`` (a rigid
motion: both homographies map the same plane), and a workspace polygon given in image pixels
maps into P through ``H_plan^-1``. No camera model, no ground truth (the design's hard rule).

The object moves as a car along a body *axis* ``y`` (a face's inward normal): pushing that face
moves it along +y, pushing the opposite face along -y. Two round pushers pushing one face and
turning with the object carry it about points on the line through their centres; friction at
the face bounds the curvature (``Selection.sliding_radius``). Forwards and backwards with a
bounded curvature is the Reeds-Shepp car: a reversal (a cusp of the path) is a face switch, and
each stretch between cusps is one *leg* driven by the paper's law (24)-(25). An object without
an opposite face for an axis (a triangle) is a Dubins car along it: forwards only.

Every pose must keep the footprint inside the workspace; along a path, by the direction of
motion, also the strip ``room`` deep behind the pushed face where the pushers stand (their
pushing points' span, :func:`pusher_strip`), and at the start and at each cusp the footprint
grown by ``room`` all round (the pushers go round it). A start or a target nearer the edge
than that is allowed as far as it already intrudes, never further (:class:`_Checker`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.angles import wrap_angle
from pushviz_drake.core.homography import apply_homography, invert_homography
from pushviz_drake.core.polygon import face_normals, inflate_polygon, signed_area
from pushviz_drake.core.unicycle import pose_matrix

#: Angle (rad) within which an inward face normal counts as opposite to an axis.
OPPOSITE_TOL = math.radians(5.0)
#: Sampling step (m) of a planned path when it is cut into legs and checked, and (rad) of a
#: turn in place.
PATH_STEP = 0.01
TURN_STEP = math.radians(2.0)
#: How far (m) the target may seem to leave the workspace (the homographies' noise at the
#: image's edge) before it counts as outside.
TARGET_SLACK = 0.05


class NoPlanError(ValueError):
    """No manoeuvre keeps the object (and the room its pushers need) inside the workspace."""


@dataclass(frozen=True)
class PushAxis:
    """A body axis to push along: ``y`` (unit, object frame) and the smallest turning radius
    (m) of the object's centre G the pushes give along it; ``reversible`` when an opposite
    face can push it back. ``pushers``: where the pushers stand while pushing (object frame,
    :func:`pusher_strip`), points (K, 2) for the face moving the object along +y and, when
    reversible, for the one moving it along -y; empty: the whole face, ``room`` deep."""

    y: np.ndarray
    radius: float
    reversible: bool
    pushers: tuple = ()

    def behind(self, sign: int, footprint: np.ndarray, room: float) -> np.ndarray:
        """Points (K, 2, object frame) the pushers need while the object moves along
        ``sign`` times y: their strip, or the footprint moved back ``room``."""
        if self.pushers:
            return np.asarray(self.pushers[0 if sign > 0 else 1], dtype=float)
        return np.asarray(footprint, dtype=float) - sign * room * self.y

    @property
    def angle(self) -> float:
        return math.atan2(float(self.y[1]), float(self.y[0]))


@dataclass(frozen=True)
class PlanSettings:
    """How plans are made."""

    #: Free space (m) kept around the footprint: the pushers' diameter and a clearance.
    room: float
    #: OMPL's RRTConnect, when neither the direct path nor one stop is valid: its time
    #: budget (s) per axis and final direction (and as much again to simplify); 0 (the
    #: default): not tried. The budget is wall time, so what it finds depends on how busy
    #: the machine is: :func:`~pushviz_drake.core.turn_planning.plan_with_turns` (the
    #: planner's entry) tries it last, for tasks that have no plan without it.
    time_limit: float = 0.0
    #: Legs shorter than this (m, travelled by G) are merged into their neighbours.
    min_leg: float = 0.08
    #: Length (m) of the straight push onto the target that ends every plan (where none
    #: does, shorter ones are tried: ``FINAL_APPROACH_SHARES``), unless a turn in place
    #: lines the object up on it: then ``turned_approach``.
    final_approach: float = 0.3
    #: Length (m) of the final push after a turn in place onto its line: the turn leaves G
    #: a few millimetres off the line, which the law takes out over a short push; after a
    #: curve the law needs ``final_approach`` to take out the pursuit's lateral error.
    turned_approach: float = 0.1
    #: Seed of OMPL's sampler (set before each search, see :func:`_seed_ompl`).
    seed: int = 1
    #: Radius (m) of the disc about G a turn in place sweeps (the object and its robots,
    #: :func:`~pushviz_drake.core.turning.turn_room_radius`); 0: no turns in place.
    turn_room: float = 0.0
    #: The points ((x, y), ... in the object frame) a turn keeps inside the workspace
    #: (:func:`~pushviz_drake.core.turning.turn_body`): each turn's own sweep is checked, so
    #: that a turn by less than a half turn fits where the whole disc does not. Empty: the
    #: disc of ``turn_room`` is the test.
    turn_body: tuple = ()


#: A turn in place counts its length as the arc its pushing points travel at this distance
#: (m) from G: the metres of path a turn of one radian is worth.
TURN_ARC = 0.3


@dataclass(frozen=True)
class Leg:
    """One stretch of pushing along ``axis`` (index into the plan's axes), forwards (+y) or
    backwards (-y, the opposite face), or a turn in place (``turn`` +1 counter-clockwise, -1
    clockwise; :mod:`pushviz_drake.core.turning`): the sampled object poses (K, 3) in P,
    from the leg's start to its goal, and their arc lengths (m travelled by G; for a turn,
    ``TURN_ARC`` times the angle turned)."""

    axis: int
    forward: bool
    poses: np.ndarray
    arc: np.ndarray
    turn: int = 0

    @classmethod
    def along(cls, axis: int, forward: bool, poses: np.ndarray) -> Leg:
        """The leg through ``poses``, its arc lengths measured along them."""
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(poses[:, :2], axis=0).T))])
        return cls(axis=axis, forward=bool(forward), poses=poses, arc=arc)

    @classmethod
    def turning(cls, pose: np.ndarray, yaw: float) -> Leg:
        """A turn in place from ``pose`` (in P) to heading ``yaw`` the short way round."""
        delta = float(wrap_angle(yaw - pose[2]))
        n = max(2, int(math.ceil(abs(delta) / TURN_STEP)) + 1)
        poses = np.tile(np.asarray(pose, dtype=float), (n, 1))
        poses[:, 2] = pose[2] + np.linspace(0.0, delta, n)
        arc = TURN_ARC * np.abs(poses[:, 2] - pose[2])
        return cls(axis=-1, forward=True, poses=poses, arc=arc, turn=1 if delta > 0 else -1)

    @property
    def goal(self) -> np.ndarray:
        return self.poses[-1]

    @property
    def length(self) -> float:
        return float(self.arc[-1])

    def direction(self, axes: tuple[PushAxis, ...]) -> np.ndarray:
        """The motion direction of this leg in the object frame (the pushed face's normal;
        zero for a turn)."""
        if self.turn:
            return np.zeros(2)
        y = axes[self.axis].y
        return np.asarray(y if self.forward else -y, dtype=float)


@dataclass(frozen=True)
class Plan:
    """A sequence of legs from the object's pose at planning time (the origin of P) to the
    target (``goal``, in P)."""

    legs: tuple[Leg, ...]
    axes: tuple[PushAxis, ...]
    goal: np.ndarray
    #: True when the shortest Reeds-Shepp (or Dubins) path itself was valid.
    direct: bool
    #: Wall time (s) the plan took.
    planning_time: float

    @property
    def face_switches(self) -> int:
        return face_switches(self.legs)


def face_switches(legs) -> int:
    """How often consecutive legs change face (a turn in place counts as a face of its own):
    the pushers' trips round the object."""
    return sum(1 for a, b in zip(legs, legs[1:], strict=False)
               if (a.axis, a.forward, a.turn) != (b.axis, b.forward, b.turn))


def legs_cost(legs) -> float:
    """The price of a plan's legs: their lengths plus ``SWITCH_COST`` per face switch."""
    return sum(leg.length for leg in legs) + SWITCH_COST * face_switches(legs)


def rigid_pose(H_from: np.ndarray, H_to: np.ndarray) -> np.ndarray:
    """The planar pose (x, y, yaw) of the body seen through ``H_to`` in the frame of the body
    seen through ``H_from`` (both: body metres -> image pixels, one plane): the rigid part of
    ``H_from^-1 H_to`` (exact for exact homographies; the nearest rotation otherwise)."""
    M = invert_homography(H_from) @ np.asarray(H_to, dtype=float)
    M = M / M[2, 2]
    yaw = math.atan2(M[1, 0] - M[0, 1], M[0, 0] + M[1, 1])
    return np.array([M[0, 2], M[1, 2], yaw])


def plane_polygon(H_plan: np.ndarray, polygon_px: np.ndarray) -> np.ndarray:
    """An image-frame polygon (pixels, y up) carried into P through ``H_plan^-1``, CCW."""
    points = apply_homography(invert_homography(H_plan), np.asarray(polygon_px, dtype=float))
    return points if signed_area(points) > 0 else points[::-1].copy()


def pusher_strip(points, y: np.ndarray, radius: float, room: float) -> np.ndarray:
    """Points (8, 2) bounding where two round pushers of ``radius`` stand while pushing at
    ``points`` (P_L, P_R on the face whose inward normal is ``y``): the face between their
    outer edges and that span ``room`` back from it (their centres and a clearance)."""
    y = np.asarray(y, dtype=float)
    x = np.array([y[1], -y[0]])
    out = []
    for p in points:
        for side in (-radius, radius):
            edge = np.asarray(p, dtype=float) + side * x
            out += [edge, edge - room * y]
    return np.array(out)


def push_axes(footprint: np.ndarray, radius_of, pushers_of=None) -> tuple[PushAxis, ...]:
    """One axis per face normal (a box: four faces, two axes), each with an opposite face or
    none; ``radius_of(y)`` gives the turning radius (m) of G pushing along ``y`` and
    ``pushers_of(y)``, when given, where the pushers of the face with inward normal ``y``
    stand (:attr:`PushAxis.pushers`). Opposite faces share one axis (the one met first),
    ordered by radius, smallest first."""
    normals = face_normals(np.asarray(footprint, dtype=float))
    axes, used = [], set()
    for i, y in enumerate(normals):
        if i in used:
            continue
        opposite = [j for j, n in enumerate(normals)
                    if j != i and j not in used and float(n @ -y) > math.cos(OPPOSITE_TOL)]
        used.add(i)
        used.update(opposite[:1])
        radius = float(radius_of(y))
        if opposite:
            radius = max(radius, float(radius_of(normals[opposite[0]])))
        faces = [y] + [normals[j] for j in opposite[:1]]
        pushers = () if pushers_of is None else tuple(np.asarray(pushers_of(n), dtype=float)
                                                      for n in faces)
        axes.append(PushAxis(y=y.copy(), radius=radius, reversible=bool(opposite),
                             pushers=pushers))
    return tuple(sorted(axes, key=lambda a: a.radius))


def outside_by(polygon: np.ndarray, poses: np.ndarray, region: np.ndarray) -> np.ndarray:
    """(N,) how far the farthest vertex of ``polygon`` placed at each of ``poses`` lies outside
    the convex CCW ``region`` (negative: inside by that margin)."""
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    outward = -face_normals(region)
    x = c[:, None] * polygon[:, 0] - s[:, None] * polygon[:, 1] + poses[:, :1]
    y = s[:, None] * polygon[:, 0] + c[:, None] * polygon[:, 1] + poses[:, 1:2]
    signed = ((x[:, :, None] - region[:, 0]) * outward[:, 0]
              + (y[:, :, None] - region[:, 1]) * outward[:, 1])
    return signed.max(axis=(1, 2))


@dataclass(frozen=True)
class _Checker:
    """Where the object and its pushers fit. Every pose: the footprint inside the workspace.
    Along a path, by the direction of motion: also the strip ``room`` deep behind the pushed
    face where the pushers are (:meth:`PushAxis.behind`), and at the start and at every cusp
    (where the pushers go round the object to the other face) the footprint grown by ``room``
    all round. The object and the room all round may intrude as far as the start or the
    target already do (``*_slack``); the strip behind a pushed face only as far as the object
    itself does: a face whose pushers would stand beyond the edge is not pushed."""

    bare: np.ndarray
    room: float
    region: np.ndarray
    bare_slack: float
    room_slack: float

    def violations(self, poses: np.ndarray) -> np.ndarray:
        """(N,) how far each pose of ``poses`` (N, 3) is from fitting (<= 0: it fits)."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        return outside_by(self.bare, poses, self.region) - self.bare_slack

    def valid(self, pose) -> bool:
        return bool(self.violations(pose)[0] <= 1e-9)

    def room_all_round(self, poses: np.ndarray) -> np.ndarray:
        """(N,) True where the footprint grown by ``room`` fits (the pushers can go round)."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        grown = inflate_polygon(self.bare, self.room)
        return outside_by(grown, poses, self.region) - self.room_slack <= 1e-9

    def path_valid(self, poses: np.ndarray, axis: PushAxis) -> bool:
        """The path (N, 3) sampled densely along ``axis`` fits, pushers included."""
        if np.max(self.violations(poses)) > 1e-9:
            return False
        signs = motion_signs(poses, axis)
        for sign in (1, -1):
            at = np.flatnonzero(signs == sign)
            if len(at):
                behind = np.vstack([self.bare, axis.behind(sign, self.bare, self.room)])
                if np.max(outside_by(behind, poses[at], self.region)) - self.bare_slack > 1e-9:
                    return False
        turns = np.concatenate([[0], np.flatnonzero(np.diff(signs) != 0) + 1])
        return bool(np.all(self.room_all_round(poses[turns])))


def motion_signs(poses: np.ndarray, axis: PushAxis) -> np.ndarray:
    """(N,) +1 where G moves along +y of ``axis`` from the sample on, -1 along -y (the last
    sample and steps that only turn take their neighbours' sign)."""
    step = np.diff(poses[:, :2], axis=0)
    heading = poses[:-1, 2] + axis.angle
    along = step[:, 0] * np.cos(heading) + step[:, 1] * np.sin(heading)
    moving = np.hypot(step[:, 0], step[:, 1]) > 1e-9
    sign = np.where(along >= 0.0, 1, -1)
    last = 1
    for i in range(len(sign)):
        if moving[i]:
            last = sign[i]
        else:
            sign[i] = last
    return np.concatenate([sign, sign[-1:]]) if len(sign) else np.ones(len(poses), dtype=int)


def make_checker(footprint, workspace, room, start, goal) -> _Checker:
    """The validity test for a plan from ``start`` to ``goal`` (see :class:`_Checker`)."""
    bare = np.asarray(footprint, dtype=float)
    region = np.asarray(workspace, dtype=float)
    ends = np.array([start, goal], dtype=float)
    if outside_by(bare, ends[1:], region)[0] > TARGET_SLACK:
        raise NoPlanError("the target pose does not leave the object inside the workspace")
    grown = inflate_polygon(bare, room)
    return _Checker(
        bare=bare, room=float(room), region=region,
        bare_slack=max(0.0, float(np.max(outside_by(bare, ends, region)))),
        room_slack=max(0.0, float(np.max(outside_by(grown, ends, region)))),
    )


def plan_manoeuvre(
    goal: np.ndarray,
    footprint: np.ndarray,
    workspace: np.ndarray,
    axes: tuple[PushAxis, ...],
    settings: PlanSettings,
) -> Plan:
    """The shortest plan found from the origin of P (the object now) to ``goal`` (x, y, yaw in
    P) that keeps the object inside ``workspace`` (convex CCW polygon in P, metres): for each
    axis, the direct shortest Reeds-Shepp (Dubins, without an opposite face) path when it is
    valid, else the best path through one stop pose, else OMPL's RRTConnect within
    ``settings.time_limit`` and its simplified path. Raises
    NoPlanError when no axis gives one."""
    t0 = time.perf_counter()
    start = np.zeros(3)
    goal = np.asarray(goal, dtype=float)
    checker = make_checker(footprint, workspace, settings.room, start, goal)
    best = None
    for direct_only in (True, False):
        for index, axis in enumerate(axes):
            for sign in (1, -1) if axis.reversible else (1,):
                approach = final_approach(goal, axis, sign, settings.final_approach)
                poses = _ompl_path(axis, start, approach[0], checker, workspace, settings,
                                   direct_only)
                if poses is None:
                    continue
                poses = np.vstack([poses, approach[1:]])
                if not checker.path_valid(poses, axis):
                    continue
                legs = _legs(poses, index, axis, settings.min_leg)
                cost = legs_cost(legs)
                if best is None or cost < best[0]:
                    best = (cost, legs, direct_only)
        if best is not None:
            break
    if best is None:
        raise NoPlanError(
            f"no path keeps the object and {settings.room:.2f} m around it inside the workspace"
        )
    return Plan(legs=tuple(best[1]), axes=tuple(axes), goal=goal, direct=best[2],
                planning_time=time.perf_counter() - t0)


def final_approach(goal: np.ndarray, axis: PushAxis, sign: int, length: float) -> np.ndarray:
    """Poses (K, 3) of a straight push of ``length`` (m) onto ``goal`` along ``sign`` times the
    axis (the last leg ends so: the paper's law homes on the target from straight behind it,
    where it converges, rather than from beside it)."""
    y = sign * np.asarray(axis.y, dtype=float)
    c, s = math.cos(goal[2]), math.sin(goal[2])
    direction = np.array([c * y[0] - s * y[1], s * y[0] + c * y[1]])
    n = max(2, int(math.ceil(length / PATH_STEP)) + 1)
    back = np.linspace(length, 0.0, n)
    poses = np.tile(np.asarray(goal, dtype=float), (n, 1))
    poses[:, :2] -= back[:, None] * direction
    return poses


class CarSpace:
    """OMPL's Reeds-Shepp state space (a Dubins one for an axis without an opposite face) of
    G pushed along ``axis``, bounded by the workspace's box; poses are object poses in P
    (the car's heading is the axis's direction)."""

    def __init__(self, axis: PushAxis, workspace: np.ndarray):
        from ompl import base as ob  # noqa: PLC0415

        self.axis = axis
        self.space = ob.ReedsSheppStateSpace(axis.radius) if axis.reversible else \
            ob.DubinsStateSpace(axis.radius)
        bounds = ob.RealVectorBounds(2)
        lo, hi = workspace.min(axis=0), workspace.max(axis=0)
        for i in range(2):
            bounds.setLow(i, float(lo[i]))
            bounds.setHigh(i, float(hi[i]))
        self.space.setBounds(bounds)

    def state(self, pose):
        s = self.space.allocState()
        s.setX(float(pose[0]))
        s.setY(float(pose[1]))
        yaw = float(wrap_angle(pose[2] + self.axis.angle))
        s.setYaw(yaw - 2.0 * math.pi if yaw >= math.pi else yaw)  # SO(2) bounds: [-pi, pi)
        return s

    def pose(self, s) -> np.ndarray:
        return np.array([s.getX(), s.getY(), wrap_angle(s.getYaw() - self.axis.angle)])

    def distance(self, a, b) -> float:
        """Length (m) of the shortest path between two states."""
        return float(self.space.distance(a, b))

    def sample(self, states) -> np.ndarray:
        """Poses (N, 3) along the shortest paths through ``states``, ``PATH_STEP`` apart."""
        rows = [(states[0].getX(), states[0].getY(), states[0].getYaw())]
        tmp = self.space.allocState()
        for s0, s1 in zip(states, states[1:], strict=False):
            n = max(2, int(math.ceil(self.space.distance(s0, s1) / PATH_STEP)) + 1)
            for k in range(1, n):
                self.space.interpolate(s0, s1, k / (n - 1), tmp)
                rows.append((tmp.getX(), tmp.getY(), tmp.getYaw()))
        out = np.array(rows)
        out[:, 2] = wrap_angle(out[:, 2] - self.axis.angle)  # as :meth:`pose`, all at once
        return out


def _seed_ompl(seed: int) -> None:
    """OMPL's global seed, set before every search so that a plan does not depend on the
    plans made before it in the process (OMPL reports the reseeding as an error; its log is
    silenced)."""
    from ompl import util as ou  # noqa: PLC0415

    ou.setLogLevel(ou.LOG_NONE)  # its messages would only repeat what the plan reports
    ou.RNG.setSeed(int(seed))


def _ompl_path(axis, start, goal, checker, workspace, settings, direct_only):
    """Sampled object poses (N, 3) of a valid path along ``axis``, or None."""
    from ompl import geometric as og  # noqa: PLC0415

    car = CarSpace(axis, workspace)
    a, b = car.state(start), car.state(goal)
    direct = car.sample([a, b])
    if checker.path_valid(direct, axis):
        return direct
    if direct_only:
        return None
    via = _one_stop_path(car, a, b, checker, workspace)
    if via is not None or settings.time_limit <= 0:
        return via
    _seed_ompl(settings.seed)
    ss = og.SimpleSetup(car.space)
    ss.setStateValidityChecker(lambda s: checker.valid(car.pose(s)))
    ss.getSpaceInformation().setStateValidityCheckingResolution(
        PATH_STEP / max(car.space.getMaximumExtent(), 1e-6)
    )
    ss.setStartAndGoalStates(a, b)
    ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    # (A termination condition written in Python deadlocks OMPL's checker thread: the
    # budget is in seconds, so this last resort may differ between a busy and a quiet run.)
    if not ss.solve(settings.time_limit) or not ss.haveExactSolutionPath():
        return None
    ss.simplifySolution(settings.time_limit)
    poses = car.sample(list(ss.getSolutionPath().getStates()))
    return poses if checker.path_valid(poses, axis) else None


#: Cost (m of path) of one face switch when choosing among candidate paths: the pushers'
#: trip round the object takes about as long as pushing this far.
SWITCH_COST = 0.5
#: Grid of the stop poses of :func:`_one_stop_path`: spacing (m) and headings.
STOP_SPACING = 0.12
STOP_HEADINGS = 16
#: Candidates checked (shortest first) once one valid path is known, and at most in all.
STOP_CHECKS = 12
STOP_TRIES = 80


def _one_stop_path(car: CarSpace, a, b, checker, workspace):
    """The cheapest valid path through one stop pose: the shortest Reeds-Shepp paths start ->
    stop -> goal over a grid of stops (valid poses in the workspace), tried in order of length;
    the cost is the length plus ``SWITCH_COST`` per face switch. None when none is valid."""
    lo, hi = workspace.min(axis=0), workspace.max(axis=0)
    xs = np.arange(lo[0] + STOP_SPACING / 2, hi[0], STOP_SPACING)
    ys = np.arange(lo[1] + STOP_SPACING / 2, hi[1], STOP_SPACING)
    yaws = np.linspace(-math.pi, math.pi, STOP_HEADINGS, endpoint=False)
    grid = np.array(np.meshgrid(xs, ys, yaws, indexing="ij")).reshape(3, -1).T
    stops = grid[checker.violations(grid) <= 1e-9]
    scored = []
    for p in stops:
        s = car.state(p)
        scored.append((car.distance(a, s) + car.distance(s, b), s))
    scored.sort(key=lambda item: item[0])
    best, checks = None, 0
    for tries, (length, s) in enumerate(scored):
        if tries >= STOP_TRIES or (
            best is not None and (checks >= STOP_CHECKS or length >= best[0])
        ):
            break
        poses = car.sample([a, s, b])
        if not checker.path_valid(poses, car.axis):
            continue
        checks += 1
        cost = length + SWITCH_COST * (len(_legs(poses, 0, car.axis, 0.0)) - 1)
        if best is None or cost < best[0]:
            best = (cost, poses)
    return None if best is None else best[1]


def _legs(poses: np.ndarray, axis_index: int, axis: PushAxis, min_leg: float) -> list[Leg]:
    """Cut sampled poses into legs where the motion along the axis reverses (the cusps)."""
    dist = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    sign = motion_signs(poses, axis)[:-1]
    pieces, begin = [], 0
    for i in range(1, len(sign) + 1):
        if i == len(sign) or sign[i] != sign[begin]:
            pieces.append((begin, i, sign[begin] > 0))
            begin = i
    # Pieces too short to be worth a face switch (a wiggle at a cusp) are left out; what
    # remains joins up by direction (the gap, under ``min_leg``, is closed by the servo).
    kept = [(lo, hi, fw) for lo, hi, fw in pieces if float(np.sum(dist[lo:hi])) >= min_leg]
    if not kept:
        kept = [(0, len(dist), pieces[-1][2] if pieces else True)]
    legs: list[Leg] = []
    for lo, hi, forward in kept:
        segment = poses[lo:hi + 1]
        if legs and legs[-1].forward == forward:
            segment = np.vstack([legs[-1].poses, segment])
            legs.pop()
        legs.append(Leg.along(axis_index, forward, segment))
    return legs


def goal_homography(H_plan: np.ndarray, pose) -> np.ndarray:
    """The object homography the object would have at ``pose`` (in P): the image goal."""
    return np.asarray(H_plan, dtype=float) @ pose_matrix(pose)
