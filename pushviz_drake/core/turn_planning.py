"""Plans with a turn in place: Reeds-Shepp legs to a pivot, a turn about G there, Reeds-Shepp
legs on to the target.

A turn in place (:mod:`pushviz_drake.core.turning`) changes the object's heading without
moving G, where what it sweeps (the object and its robots, ``PlanSettings.turn_body``, checked
turn by turn: a quarter turn beside the table's edge may fit where the whole disc does not)
lies inside the workspace and the pushers can go round the object before and after it (the
footprint grown by ``room`` all round, as at a cusp). This is what a half turn on a small
table needs: the single-face turning radius (0.54 m for G of a 0.8 x 0.4 m box) makes
Reeds-Shepp paths between opposite headings longer than the table is wide.

The search is over pivots on a grid of the workspace with the least room any turn needs (and
the object's pose now, and points on the lines of the final straight pushes, when a turn
fits there): for each, the shortest Reeds-Shepp paths
(:class:`~pushviz_drake.core.planning.CarSpace`) from the start to the pivot and from the
pivot to the target's final approach, over a set of headings at the pivot, priced as
:func:`~pushviz_drake.core.planning.plan_manoeuvre` prices its paths (length plus
``SWITCH_COST`` per face switch, a turn's length being ``TURN_ARC`` per radian). A turn on a
final push's line lines the object up on it, so the push from there is ``turned_approach``
long (0.1 m), not the ``final_approach`` (0.3 m) a curve into it needs. A turn on the
target itself ends a plan with no push after it (:func:`_turn_last`).
Candidates are checked cheapest first with the same validity test as every other path.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from pushviz_drake.core.angles import wrap_angle
from pushviz_drake.core.planning import (
    PATH_STEP,
    SWITCH_COST,
    TURN_ARC,
    CarSpace,
    Leg,
    NoPlanError,
    Plan,
    PlanSettings,
    PushAxis,
    _legs,
    final_approach,
    legs_cost,
    make_checker,
    outside_by,
    plan_manoeuvre,
)
from pushviz_drake.core.polygon import convex_hull_ccw, depths_inside

#: Pivot grid spacing (m) and headings tried at a pivot.
PIVOT_SPACING = 0.1
PIVOT_HEADINGS = 16
#: Candidates tried (cheapest first) at most, and checked once one valid plan is known.
PIVOT_TRIES = 150
PIVOT_CHECKS = 6
#: Turns smaller than this (rad) are not worth the two face switches.
MIN_TURN = math.radians(10.0)
#: A turn that ends the plan on the target may be as small as this (rad): it costs one face
#: switch, not two, and no push after it has to take out the yaw.
MIN_LAST_TURN = math.radians(2.0)
#: The straight push between two turns may be as short as this (m) where the second turn
#: ends the plan on the target: that push ends at the target's position, within
#: ``FollowSettings.last_pivot_tolerance`` (a task a few centimetres from its target with a
#: half turn to make is two turns and a short push).
LAST_PUSH = 0.02
#: Points tried on each final push's line (``PIVOT_SPACING`` apart, see :func:`line_points`).
LINE_POINTS = 14
#: Headings (rad) apart at which a turn's sweep is checked (a point 0.5 m from G bulges
#: 0.08 mm outside the chord between two).
SWEEP_STEP = math.radians(2.0)
#: Where no plan ends with the full ``PlanSettings.final_approach``, these shares of it are
#: tried in turn (0.2, 0.15, 0.1 m of 0.3 m). A target beside the workspace's edge leaves
#: room to line up on it only from a few directions, and 0.3 m back along all of them can
#: leave the workspace (random 200 scenarios 0046, 0125 and 0180 had no plan so). The law
#: homes over a shorter push as well, the last centimetres being the end game's.
FINAL_APPROACH_SHARES = (1.0, 2.0 / 3.0, 0.5, 1.0 / 3.0)


def plan_with_turns(goal: np.ndarray, footprint: np.ndarray, workspace: np.ndarray,
                    axes: tuple[PushAxis, ...], settings: PlanSettings) -> Plan:
    """The cheaper of :func:`~pushviz_drake.core.planning.plan_manoeuvre`'s plan and the best
    plan with one turn in place (none when ``settings.turn_room`` is 0), ending with the
    longest final push of ``FINAL_APPROACH_SHARES`` that gives one; all of these without
    OMPL's RRTConnect, and then, when none exists and ``settings.time_limit`` > 0, the
    plan without a turn that RRTConnect finds within it (the longest final push first).
    Raises NoPlanError when none exists."""
    t0 = time.perf_counter()
    exact = dataclasses.replace(settings, time_limit=0.0)
    attempts = [(share, True) for share in FINAL_APPROACH_SHARES]
    if settings.time_limit > 0.0:
        attempts += [(share, False) for share in FINAL_APPROACH_SHARES]
    error = None
    for share, deterministic in attempts:
        length = share * settings.final_approach
        try:
            if deterministic:
                plan = _plan_with_turns(goal, footprint, workspace, axes,
                                        dataclasses.replace(exact, final_approach=length))
            else:
                plan = plan_manoeuvre(goal, footprint, workspace, axes,
                                      dataclasses.replace(settings, final_approach=length))
        except NoPlanError as e:
            error = error or e
            continue
        return dataclasses.replace(plan, planning_time=time.perf_counter() - t0)
    searched = ", nor with OMPL's RRTConnect" if settings.time_limit > 0.0 else ""
    raise NoPlanError(f"{error} (nor with a final push down to {length:.2f} m{searched})")


def _plan_with_turns(goal, footprint, workspace, axes, settings: PlanSettings) -> Plan:
    """:func:`plan_with_turns` with the final push of ``settings`` alone."""
    t0 = time.perf_counter()
    try:
        plain = plan_manoeuvre(goal, footprint, workspace, axes, settings)
    except NoPlanError as e:
        plain, reason = None, str(e)
    turned = None
    if settings.turn_room > 0.0:
        checker = make_checker(footprint, workspace, settings.room, np.zeros(3), goal)
        turned = _turn_legs(np.asarray(goal, dtype=float), checker, workspace, axes, settings)
    if turned is None or (plain is not None and legs_cost(plain.legs) <= legs_cost(turned)):
        if plain is None:
            raise NoPlanError(reason + (" (nor with a turn in place)"
                                        if settings.turn_room > 0.0 else ""))
        return Plan(legs=plain.legs, axes=plain.axes, goal=plain.goal, direct=plain.direct,
                    planning_time=time.perf_counter() - t0)
    return Plan(legs=tuple(turned), axes=tuple(axes), goal=np.asarray(goal, dtype=float),
                direct=False, planning_time=time.perf_counter() - t0)


def pivot_points(workspace: np.ndarray, radius: float, extra=()) -> np.ndarray:
    """(K, 2) grid points (``PIVOT_SPACING``) of the convex CCW ``workspace`` with the disc of
    ``radius`` about them inside it, and those of ``extra`` points that qualify."""
    region = np.asarray(workspace, dtype=float)
    lo, hi = region.min(axis=0), region.max(axis=0)
    xs = np.arange(lo[0] + PIVOT_SPACING / 2, hi[0], PIVOT_SPACING)
    ys = np.arange(lo[1] + PIVOT_SPACING / 2, hi[1], PIVOT_SPACING)
    grid = np.array(np.meshgrid(xs, ys, indexing="ij")).reshape(2, -1).T
    return _fits(region, radius, np.vstack([np.asarray(extra, dtype=float).reshape(-1, 2),
                                            grid]))


def turn_fits(pose: np.ndarray, yaw: float, footprint: np.ndarray, workspace: np.ndarray,
              settings: PlanSettings, *, room_all_round: bool = True) -> bool:
    """A turn in place can be made at ``pose`` (in the frame of ``workspace``) to heading
    ``yaw``: its sweep lies inside (:func:`sweep_clear`), and so do the footprint and, with
    ``room_all_round``, the footprint grown by the pushers' room (they go round it first)."""
    checker = make_checker(footprint, workspace, settings.room, pose, pose)
    inside = checker.bare_slack <= 0.0 and (checker.room_slack <= 0.0 or not room_all_round)
    return bool(inside and sweep_clear(workspace, settings, pose[:2], float(pose[2]), yaw))


def sweep_clear(workspace: np.ndarray, settings: PlanSettings, pivot, yaw_from: float,
                yaw_to: float) -> bool:
    """The turn about ``pivot`` from heading ``yaw_from`` to ``yaw_to`` (the short way round)
    keeps what it sweeps inside the convex CCW ``workspace``: the disc of
    ``settings.turn_room`` fits there, or every point of ``settings.turn_body`` does at
    headings ``SWEEP_STEP`` apart along the turn."""
    if depths_inside(workspace, [pivot])[0] >= settings.turn_room:
        return True
    body = _body(settings)
    if body is None:
        return False
    delta = float(wrap_angle(yaw_to - yaw_from))
    n = int(math.ceil(abs(delta) / SWEEP_STEP)) + 1
    poses = np.column_stack([np.full(n, pivot[0]), np.full(n, pivot[1]),
                             yaw_from + np.linspace(0.0, delta, n)])
    return bool(np.max(outside_by(body, poses, workspace)) <= 0.0)


def _fits(workspace: np.ndarray, radius: float, points) -> np.ndarray:
    """Those of ``points`` (K, 2) with the disc of ``radius`` about them inside the convex
    CCW ``workspace``."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    return points[depths_inside(workspace, points) >= radius]


def _body(settings: PlanSettings) -> np.ndarray | None:
    """``settings.turn_body`` as (K, 2), or None when there is none."""
    return np.asarray(settings.turn_body, dtype=float).reshape(-1, 2) if len(
        settings.turn_body) else None


def _reach(settings: PlanSettings) -> float:
    """The least room (m) about a pivot any turn needs: the smallest distance from G to the
    edges of the turn body's convex hull (the disc's radius without a body)."""
    body = _body(settings)
    if body is None:
        return settings.turn_room
    hull = convex_hull_ccw(body)
    edges = np.roll(hull, -1, axis=0) - hull
    normal = np.column_stack([edges[:, 1], -edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
    return float(np.min(np.einsum("ij,ij->i", hull, normal)))


def _sweeps(pivots: np.ndarray, headings: np.ndarray, workspace: np.ndarray,
            settings: PlanSettings) -> np.ndarray:
    """(P, H, H): the turn about pivot p from heading j1 to heading j2 (the short way) is
    :func:`sweep_clear`, for all at once: the turn body tried at ``SWEEP_STEP`` headings."""
    n_p, n_h = len(pivots), len(headings)
    disc = depths_inside(workspace, pivots) >= settings.turn_room
    body = _body(settings)
    if body is None:
        return np.broadcast_to(disc[:, None, None], (n_p, n_h, n_h)).copy()
    fine = np.arange(-math.pi, math.pi, SWEEP_STEP)

    def fit(angles):  # (P, A): the body fits at each pivot and heading
        poses = np.column_stack([np.repeat(pivots, len(angles), axis=0),
                                 np.tile(angles, n_p)])
        return (outside_by(body, poses, workspace) <= 0.0).reshape(n_p, len(angles))

    at_fine, at_heading = fit(fine), fit(headings)
    # Which fine headings lie within each turn j1 -> j2.
    delta = wrap_angle(headings[None, :] - headings[:, None])  # (H, H)
    offset = wrap_angle(fine[None, None, :] - headings[:, None, None])  # (H, 1, F)
    within = np.where(delta[:, :, None] >= 0.0,
                      (offset >= 0.0) & (offset <= delta[:, :, None]),
                      (offset <= 0.0) & (offset >= delta[:, :, None]))  # (H, H, F)
    blocked = (~at_fine).astype(float) @ within.reshape(n_h * n_h, -1).T.astype(float)
    clear = (blocked.reshape(n_p, n_h, n_h) == 0.0) & at_heading[:, :, None] \
        & at_heading[:, None, :]
    return clear | disc[:, None, None]


def _turn_legs(goal, checker, workspace, axes, settings: PlanSettings):
    """The cheapest valid legs found with one turn (start -> pivot -> turn -> target) or two
    (turn, straight push, turn, final push), or None."""
    approaches = [(index, axis, sign, final_approach(goal, axis, sign, settings.final_approach))
                  for index, axis in enumerate(axes)
                  for sign in ((1, -1) if axis.reversible else (1,))]
    found = [legs for legs in (
        _one_turn(goal, checker, workspace, axes, settings, approaches),
        _two_turns(checker, workspace, axes, settings, approaches, goal)) if legs is not None]
    return min(found, key=legs_cost) if found else None


def _two_turns(checker, workspace, axes, settings: PlanSettings, approaches, goal):
    """Turn on the spot towards a point behind the target on its final push's line, push
    straight there (along either axis, forwards or backwards), turn to the target's heading,
    push straight onto the target: the cheapest such plan whose parts all fit, or None. Needs
    both turns' sweeps clear (:func:`sweep_clear`)."""
    best = None
    ends = [(b_index, b_axis, b_sign, final) for b_index, b_axis, b_sign, _ in approaches
            for final in line_points(goal, b_axis, b_sign, workspace, settings)]
    for b_index, b_axis, b_sign, final in ends + _turn_last(goal):
        c = final[0]
        if math.hypot(c[0], c[1]) < (settings.min_leg if b_index is not None else LAST_PUSH):
            continue
        bearing = math.atan2(c[1], c[0])
        for index, axis in enumerate(axes):
            for sign in (1, -1) if axis.reversible else (1,):
                yaw = float(wrap_angle(bearing - axis.angle - (0.0 if sign > 0 else math.pi)))
                last = MIN_LAST_TURN if b_index is None else MIN_TURN
                if abs(yaw) < MIN_TURN or abs(float(wrap_angle(c[2] - yaw))) < last:
                    continue
                line = _straight(np.zeros(3), c[:2], yaw)
                if not (sweep_clear(workspace, settings, (0.0, 0.0), 0.0, yaw)
                        and sweep_clear(workspace, settings, c[:2], yaw, c[2])
                        and np.all(checker.room_all_round(np.array([line[0], line[-1], c])))
                        and checker.path_valid(line, axis)
                        and (b_index is None or checker.path_valid(final, b_axis))):
                    continue
                legs = [Leg.turning(np.zeros(3), yaw), Leg.along(index, sign > 0, line),
                        Leg.turning(line[-1], c[2])]
                if b_index is not None:
                    legs.append(Leg.along(b_index, b_sign > 0, final))
                if best is None or legs_cost(legs) < legs_cost(best):
                    best = legs
    return best


def line_points(goal, axis: PushAxis, sign: int, workspace, settings: PlanSettings):
    """Final pushes onto ``goal`` along ``sign`` times ``axis`` from points ``PIVOT_SPACING``
    apart, ``turned_approach`` (at most ``final_approach``) and more behind it, where a turn
    can end at the target's heading (the turn body fits there so): a turn there leaves the
    object lined up on a straight push onto it."""
    nearest = min(settings.turned_approach, settings.final_approach)
    out = []
    for k in range(LINE_POINTS):
        final = final_approach(goal, axis, sign, nearest + k * PIVOT_SPACING)
        if sweep_clear(workspace, settings, final[0, :2], final[0, 2], final[0, 2]):
            out.append(final)
    return out


def _turn_last(goal) -> list:
    """The approach that ends a plan with a turn in place on the target itself, as the
    (axis, ..., final poses) entries of the other approaches: no axis, the goal's pose alone.
    The turn leaves G a few millimetres from the target, which the servo's tolerance or the
    end game's straight leg takes (:mod:`~pushviz_drake.core.end_game`): no final push, whose
    lateral offset from the target's line costs path on a short task."""
    return [(None, None, 0, np.asarray(goal, dtype=float)[None, :].copy())]


def _straight(a: np.ndarray, b: np.ndarray, yaw: float) -> np.ndarray:
    """Poses (K, 3) from position ``a`` to ``b`` at heading ``yaw``, ``PATH_STEP`` apart."""
    n = max(2, int(math.ceil(math.hypot(*(b - a[:2])) / PATH_STEP)) + 1)
    return np.column_stack([np.linspace(a[0], b[0], n), np.linspace(a[1], b[1], n),
                            np.full(n, yaw)])


def _one_turn(goal, checker, workspace, axes, settings: PlanSettings, approaches):
    """The cheapest valid legs start -> pivot -> turn -> target found, or None."""
    # Pivots on the final pushes' lines: a turn there lines the object up on the final push,
    # which may then be short (``turned_approach``); and the target itself, where a last turn
    # ends the plan (no push after it: :func:`_turn_last`).
    lined = [(index, axis, sign, final) for index, axis, sign, _ in approaches
             for final in line_points(goal, axis, sign, workspace, settings)]
    lined += _turn_last(goal)
    pivots = pivot_points(workspace, _reach(settings),
                          extra=[[0.0, 0.0], *[a[3][0, :2] for a in lined]])
    # A pivot a few centimetres from the start is reached by a wiggle (a short Reeds-Shepp
    # path with cusps, merged into one leg that ends moving against its face: random 200
    # scenario 0008 stalled on one); the pivot at the start itself covers it.
    gap = np.hypot(pivots[:, 0], pivots[:, 1])
    pivots = pivots[(gap < 1e-9) | (gap >= settings.min_leg)]
    if len(pivots) == 0:
        return None
    headings = _distinct(np.concatenate([
        np.linspace(-math.pi, math.pi, PIVOT_HEADINGS, endpoint=False), [0.0],
        [a[3][0, 2] for a in approaches]]))
    n_h = len(headings)
    # The pushers go round the object before and after the turn: room all round there.
    poses = np.column_stack([np.repeat(pivots, n_h, axis=0), np.tile(headings, len(pivots))])
    room = checker.room_all_round(poses).reshape(len(pivots), n_h)
    pivots, room = pivots[room.any(axis=1)], room[room.any(axis=1)]
    n_p = len(pivots)
    if n_p == 0:
        return None
    cars = [CarSpace(axis, workspace) for axis in axes]
    start = [car.state(np.zeros(3)) for car in cars]
    ends = [cars[index].state(approach[0]) for index, _, _, approach in approaches]
    # Cheapest way in (over the axes) and out (over the final approaches) per pivot, heading.
    into = np.full((n_p, n_h), np.inf)
    into_axis = np.zeros((n_p, n_h), dtype=int)
    out = np.full((n_p, n_h), np.inf)
    out_choice = np.zeros((n_p, n_h), dtype=int)
    for i, c in enumerate(pivots):
        for j, yaw in enumerate(headings):
            if not room[i, j]:
                continue
            here = [car.state((c[0], c[1], yaw)) for car in cars]
            for k, car in enumerate(cars):
                d = car.distance(start[k], here[k])
                if d > 1e-9 and d < settings.min_leg:
                    continue  # a stub of a leg: the pivot at the start itself covers it
                d = 0.0 if d <= 1e-9 else d + SWITCH_COST
                if d < into[i, j]:
                    into[i, j], into_axis[i, j] = d, k
            for m, (index, _, _, _) in enumerate(approaches):
                d = cars[index].distance(here[index], ends[m])
                if d < out[i, j]:
                    out[i, j], out_choice[i, j] = d, m
    # A pivot on a final push's line, at its heading: the way out is that push itself.
    for m, (_, _, _, final) in enumerate(lined, start=len(approaches)):
        i = np.flatnonzero(np.hypot(*(pivots - final[0, :2]).T) < 1e-9)
        j = np.flatnonzero(np.abs(wrap_angle(headings - final[0, 2])) < 1e-9)
        if len(i) and len(j):
            out[i[0], j[0]], out_choice[i[0], j[0]] = 0.0, m
    approaches = approaches + lined
    dyaw = np.abs(wrap_angle(headings[None, :] - headings[:, None]))
    turn = np.where(dyaw >= MIN_TURN, TURN_ARC * dyaw + SWITCH_COST, np.inf)
    total = into[:, :, None] + turn[None, :, :] + out[:, None, :]
    total[~_sweeps(pivots, headings, workspace, settings)] = np.inf
    order = np.argsort(total, axis=None)
    best, checks = None, 0
    for flat in order[:PIVOT_TRIES]:
        i, j1, j2 = np.unravel_index(flat, total.shape)
        if not np.isfinite(total[i, j1, j2]) or (
                best is not None and (checks >= PIVOT_CHECKS or total[i, j1, j2] >= best[0])):
            break
        legs = _candidate(pivots[i], headings[j1], headings[j2], into_axis[i, j1],
                          approaches[out_choice[i, j2]], cars, start, checker, settings)
        if legs is None:
            continue
        checks += 1
        cost = legs_cost(legs)
        if best is None or cost < best[0]:
            best = (cost, legs)
    return None if best is None else best[1]


def _distinct(angles) -> np.ndarray:
    """``angles`` (rad) without repeats (the same heading twice would be the same candidate
    twice, each using up one of ``PIVOT_CHECKS``)."""
    out: list[float] = []
    for a in angles:
        if all(abs(float(wrap_angle(a - b))) > 1e-9 for b in out):
            out.append(float(a))
    return np.array(out)


def _candidate(c, yaw_in, yaw_out, axis_in, approach, cars, start, checker, settings):
    """The legs through the pivot ``c`` turning from ``yaw_in`` to ``yaw_out``, or None when
    any part does not fit."""
    inside, outside = np.array([c[0], c[1], yaw_in]), np.array([c[0], c[1], yaw_out])
    if not np.all(checker.room_all_round(np.array([inside, outside]))):
        return None
    legs: list[Leg] = []
    car = cars[axis_in]
    if np.hypot(*c) > 1e-9 or abs(wrap_angle(yaw_in)) > 1e-9:
        poses = car.sample([start[axis_in], car.state(inside)])
        if not checker.path_valid(poses, car.axis):
            return None
        legs += _legs(poses, int(axis_in), car.axis, settings.min_leg)
    legs.append(Leg.turning(inside, yaw_out))
    index, axis, _, final = approach
    if index is None:  # the turn ends the plan, on the target
        return legs
    car = cars[index]
    poses = np.vstack([car.sample([car.state(outside), car.state(final[0])]), final[1:]])
    if not checker.path_valid(poses, axis):
        return None
    return legs + _legs(poses, index, axis, settings.min_leg)
