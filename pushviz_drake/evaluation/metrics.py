"""Run metrics against ground truth (evaluation only; never fed back to the controller)."""

from __future__ import annotations

import math

import numpy as np

from pushviz_drake.core.approach import Phase
from pushviz_drake.core.dubins import dubins_length
from pushviz_drake.core.polygon import edge_distances
from pushviz_drake.robots import robot_kind

#: A pushing robot whose body is further than this (m) from the object has lost contact.
CONTACT_GAP = 0.01
#: Turning radius (m) used for the Dubins bound when the selection has none (pushes about G).
MIN_DUBINS_RADIUS = 1e-3


def wrap(angle):
    """Wrap to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)


def pose_errors(final_pose, target_pose) -> tuple[float, float]:
    """(position error in m, |yaw error| in rad) between two (x, y, yaw) poses."""
    final_pose = np.asarray(final_pose, dtype=float)
    target_pose = np.asarray(target_pose, dtype=float)
    position = float(np.hypot(*(final_pose[:2] - target_pose[:2])))
    return position, float(abs(wrap(final_pose[2] - target_pose[2])))


def path_length(points) -> float:
    """Length of a polyline (N, 2)."""
    points = np.asarray(points, dtype=float)
    if len(points) < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def contact_loss_time(times, phases, object_poses, pusher_poses, footprint, radius) -> float:
    """Seconds of the push phase during which a robot's body was more than CONTACT_GAP from
    the object (ground truth; frames weighted by the sampling period)."""
    times = np.asarray(times, dtype=float)
    if len(times) < 2:
        return 0.0
    period = float(np.median(np.diff(times)))
    push = np.flatnonzero(np.asarray(phases) == Phase.PUSH)
    if len(push) == 0:
        return 0.0
    poses = np.asarray(object_poses, dtype=float)[push]  # (K, 3)
    pushers = np.asarray(pusher_poses, dtype=float)[push, :, :2]  # (K, P, 2)
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    d = pushers - poses[:, None, :2]
    local = np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)
    gap = edge_distances(footprint, local).min(axis=-1) - radius  # (K, P)
    return int(np.count_nonzero((gap > CONTACT_GAP).any(axis=1))) * period


def body_point_path(object_poses, point) -> np.ndarray:
    """(N, 2) world path of the body-fixed ``point`` (object frame, m) over (N, 3) poses."""
    poses = np.asarray(object_poses, dtype=float)
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    offset = np.column_stack([c * point[0] - s * point[1], s * point[0] + c * point[1]])
    return poses[:, :2] + offset


def unseen_time(times, seen) -> float:
    """Seconds of frames in which the object or a robot was not seen (``seen`` 0)."""
    times = np.asarray(times, dtype=float)
    if len(times) < 2:
        return 0.0
    return float(np.count_nonzero(np.asarray(seen) < 0.5) * np.median(np.diff(times)))


def dubins_bound(start_pose, end_pose, selection) -> float:
    """Shortest forward-only path (m) of the selection's reference point M (the point that
    moves as the unicycle (7), see core.selection) from the object at ``start_pose`` to the
    object at ``end_pose`` (x, y, yaw), heading along the motion direction y_O and turning
    no tighter than the selection's sliding radius (at least MIN_DUBINS_RADIUS)."""
    heading = math.atan2(selection.y_O[1], selection.y_O[0])
    (start_M,), (end_M,) = (
        body_point_path([pose], selection.reference) for pose in (start_pose, end_pose)
    )
    return dubins_length(
        (*start_M, start_pose[2] + heading),
        (*end_M, end_pose[2] + heading),
        max(float(selection.sliding_radius), MIN_DUBINS_RADIUS),
    )


def run_metrics(result) -> dict:
    """The result JSON's metrics for one ``RunResult``."""
    s = result.scenario
    target = s.object.target_pose
    target_pose = (target.x, target.y, math.radians(target.yaw_deg))
    final = result.object_poses[-1]
    position_error, yaw_error = pose_errors(final, target_pose)
    success = bool(
        position_error < s.success.position_tolerance
        and math.degrees(yaw_error) < s.success.yaw_tolerance_deg
    )
    path = path_length(result.object_poses[:, :2])
    dubins = reference_path = None
    if result.selection is not None and result.selections <= 1:
        dubins = dubins_bound(result.object_poses[0], final, result.selection)
        reference_path = path_length(
            body_point_path(result.object_poses, result.selection.reference)
        )
    radius = robot_kind(s).pusher_radius(s)
    contact_loss = contact_loss_time(
        result.times, result.column("phase"), result.object_poses, result.pusher_poses,
        result.footprint, radius,
    ) if result.footprint is not None else 0.0
    return {
        "name": s.name,
        "robots": s.robots,
        "mode": s.mode,
        "success": success,
        "converged": result.converged_time is not None,
        "termination": result.termination,
        "stop_reason": result.stop_reason,
        # Time the object or a robot was not seen (features invalid or frames lost).
        "unseen_s": unseen_time(result.times, result.column("seen")),
        "final_position_error_m": position_error,
        "final_yaw_error_deg": math.degrees(yaw_error),
        "converged_time_s": result.converged_time,
        "object_path_length_m": path,
        # The path of the servo's reference point M, the shortest forward-only path of M
        # from the start to where the object ended with the selection's turning radius
        # (dubins_bound), and their ratio (>= 1 for a forward-only path that respects the
        # radius). None without a selection, and after a re-selection: that path mixes pushes
        # in several directions about different points, which no one Dubins bound covers. To
        # the end pose, not the target: near the goal the bound to the exact target is a loop.
        "reference_path_length_m": reference_path,
        "dubins_length_m": dubins,
        "path_ratio": reference_path / dubins if dubins else None,
        "contact_loss_s": contact_loss,
        "sim_time_s": result.sim_time,
        "wall_time_s": result.wall_time,
        "frames": result.frames,
        "selection": result.selection_message,
        "reselections": max(0, result.selections - 1),
        "random_seed": s.random_seed,
        **plan_metrics(result),
    }


def plan_metrics(result) -> dict:
    """The ``auto`` planner's record of a run: its legs (motion direction in the object
    frame, image goal, planned length), face switches, replans, planning time, how far the
    pushers travelled off the object (repositioning: every frame not pushing, after the first
    push began), and the object's path over a bound valid for pushing any face
    (:func:`multiface_bound` at the tightest turning radius used: the friction limit D / mu
    of the face that allows the tightest, or 0 when the object turned in place, which leaves
    |dp|), from the start to where the object ended (as for the Dubins bound).
    For ``paper`` runs the legs and the bound are absent (None) and the switches 0."""
    s = result.scenario
    phases = result.column("phase")
    pushing = np.flatnonzero(phases == Phase.PUSH)
    reposition = 0.0
    if len(pushing):
        steps = np.diff(result.pusher_poses[pushing[0]:, :, :2], axis=0)
        moving = phases[pushing[0] + 1:] != Phase.PUSH
        reposition = float(np.sum(np.hypot(steps[..., 0], steps[..., 1])[moving]))
    m = result.manoeuvre
    out = {"planner": s.controller.planner, "repositioning_m": reposition,
           "legs": None, "face_switches": 0, "replans": max(0, result.selections - 1),
           "planning_time_s": None, "multiface_length_m": None, "multiface_path_ratio": None,
           "leg_records": None}
    if m is None:
        return out
    legs = [dict(direction=list(r.direction), goal_point_px=list(r.goal_point),
                 goal_direction=list(r.goal_direction), length_m=r.length,
                 start_time_s=r.start_time, turn=r.turn) for r in m.legs]
    switches = sum(1 for a, b in zip(m.legs, m.legs[1:], strict=False)
                   if float(np.dot(a.direction, b.direction)) < 0.999)
    out.update(legs=len(legs) or int(m.paper_leg), face_switches=switches, replans=m.replans,
               planning_time_s=m.planning_time, leg_records=legs)
    # The tightest turn used: the plan's smallest radius without its margin, or none (0)
    # when the object turned in place.
    radius = (m.plan.axes[0].radius / s.controller.turn_radius_factor
              if m.plan is not None else None)
    if radius and any(r.turn for r in m.legs):
        radius = 0.0
    if radius is not None and len(m.legs):
        bound = multiface_bound(result.object_poses[0], result.object_poses[-1], radius)
        out["multiface_length_m"] = bound
        path = path_length(result.object_poses[:, :2])
        out["multiface_path_ratio"] = path / bound if bound > 1e-6 else None
    return out


def multiface_bound(start_pose, end_pose, radius: float) -> float:
    """A lower bound (m) of G's path between two poses by pushes on any faces, each turning
    the object about a point on the pushers' line at least ``radius`` (D / mu) from their
    midpoint M: G then turns by at most 1 / radius per metre it moves, so its path is at
    least max(|dp|, radius |dtheta|). (A Reeds-Shepp length of G is no bound: G slips
    sideways as it turns about M's line.)"""
    d = np.asarray(end_pose, dtype=float) - np.asarray(start_pose, dtype=float)
    return max(math.hypot(d[0], d[1]), radius * abs(float(wrap(d[2]))))
