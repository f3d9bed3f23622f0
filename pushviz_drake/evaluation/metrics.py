"""Run metrics against ground truth (evaluation only; never fed back to the controller)."""

from __future__ import annotations

import math

import numpy as np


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
    return {
        "name": s.name,
        "robots": s.robots,
        "mode": s.mode,
        "success": success,
        "converged": result.converged_time is not None,
        "termination": result.termination,
        "final_position_error_m": position_error,
        "final_yaw_error_deg": math.degrees(yaw_error),
        "converged_time_s": result.converged_time,
        "object_path_length_m": path_length(result.object_poses[:, :2]),
        "sim_time_s": result.sim_time,
        "wall_time_s": result.wall_time,
        "frames": result.frames,
        "selection": result.selection_message,
        "reselections": max(0, result.selections - 1),
        "random_seed": s.random_seed,
    }
