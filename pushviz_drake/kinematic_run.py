"""``mode: kinematic``: the scenario's controller math on the unicycle (7), without contact.

The same task selection as the physical modes (:func:`select_task` on the projected first and
target images) chooses the motion direction, the pushing points and the servo's reference
point M; then :func:`simulate_kinematic` moves M as the forward-only unicycle under (24)-(25)
with the limits (43)-(44), the same lever arms, gains, speed scale, terminal radius and stop
tolerances as the Khepera servo. No robots, no friction, no stalls from contact: this is the
fidelity for gain studies and very large sweeps (thousands of times faster than real time).

The robots are drawn at their contact positions behind the pushing points, turning with the
object, and their (v, omega) are (62)-(63) of the object command.
"""

from __future__ import annotations

import math
import time

import numpy as np

from pushviz_drake.core.approach import Phase
from pushviz_drake.core.camera_model import plane_to_image_homography
from pushviz_drake.core.image_state import lyapunov_values
from pushviz_drake.core.kinematic_loop import simulate_kinematic
from pushviz_drake.core.selection import select_task
from pushviz_drake.core.unicycle import pose_matrix
from pushviz_drake.scenario import Scenario

_KINEMATIC_TERMINATION = {"converged": "converged", "stalled": "stopped", "timeout": "timeout"}


def _compose(pose, point) -> np.ndarray:
    """World position of body ``point`` for a body at planar ``pose``."""
    return (pose_matrix(pose) @ np.array([point[0], point[1], 1.0]))[:2]


def _pose_matrices(poses: np.ndarray) -> np.ndarray:
    """(N, 3, 3) stack of :func:`pose_matrix` of the (N, 3) poses (the same floats)."""
    yaw = poses[:, 2].tolist()
    c = np.array([math.cos(a) for a in yaw])
    s = np.array([math.sin(a) for a in yaw])
    X = np.zeros((len(poses), 3, 3))
    X[:, 0, 0], X[:, 0, 1], X[:, 0, 2] = c, -s, poses[:, 0]
    X[:, 1, 0], X[:, 1, 1], X[:, 1, 2] = s, c, poses[:, 1]
    X[:, 2, 2] = 1.0
    return X


def _compose_all(X: np.ndarray, point) -> np.ndarray:
    """:func:`_compose` for every matrix of ``X`` (N, 3, 3): (N, 2), bit for bit (NumPy's
    stacked matmul makes the same matrix-vector product per matrix)."""
    return (X @ np.array([point[0], point[1], 1.0]))[:, :2]


def run_kinematic(scenario: Scenario, *, before_simulation=None):
    """Simulate ``scenario`` in kinematic mode; returns a :class:`~pushviz_drake.result.RunResult`
    with the same metrics as the physical modes. ``before_simulation``: as for
    :func:`~pushviz_drake.run.run_scenario`."""
    from pushviz_drake.evaluation.metrics import run_metrics  # noqa: PLC0415
    from pushviz_drake.perception.projected import projected_features  # noqa: PLC0415
    from pushviz_drake.result import RunResult  # noqa: PLC0415
    from pushviz_drake.robots import robot_kind  # noqa: PLC0415
    from pushviz_drake.scene.camera import pinhole_camera  # noqa: PLC0415
    from pushviz_drake.scene.object_model import footprint_vertices, object_layout  # noqa: PLC0415
    from pushviz_drake.station import check_layout  # noqa: PLC0415
    from pushviz_drake.systems.controller import (
        CONTROLLER_TELEMETRY,  # noqa: PLC0415
        SelectorParams,  # noqa: PLC0415
    )
    from pushviz_drake.systems.khepera import KHEPERA_TELEMETRY  # noqa: PLC0415

    wall_start = time.perf_counter()
    o, k, p = scenario.object, scenario.controller, scenario.pushers
    footprint = footprint_vertices(o)
    camera = pinhole_camera(scenario)
    check_layout(scenario, footprint, camera)
    start = np.array([o.initial_pose.x, o.initial_pose.y, math.radians(o.initial_pose.yaw_deg)])
    target = np.array([o.target_pose.x, o.target_pose.y, math.radians(o.target_pose.yaw_deg)])
    layout = object_layout(o)

    def features(pose):
        return projected_features(
            camera, object_pose_W=pose, object_height=o.height, object_layout=layout,
            footprint=footprint,
        )

    settings = SelectorParams.from_scenario(
        scenario, pusher_radius=robot_kind(scenario).pusher_radius(scenario)
    ).select_task_settings()
    gains = settings["gains"]
    selection = select_task(
        features(start).object_homography, features(target).object_homography, footprint,
        **settings,
    )
    if before_simulation is not None:
        before_simulation()
    # The unicycle's body origin is the servo's reference point M (see select_task).
    ref = selection.reference
    start_M = np.array([*_compose(start, ref), start[2]])
    target_M = np.array([*_compose(target, ref), target[2]])
    arms, scale = selection.lever_arms, k.speed_scale
    run = simulate_kinematic(
        start=start_M,
        target=target_M,
        H=plane_to_image_homography(camera, o.height),
        gains=gains,
        max_speed=k.max_speed / scale,
        speed_scale=scale,
        dt=1.0 / scenario.camera.rate_hz,
        duration=scenario.duration,
        r_left=arms.left / scale,
        r_right=arms.right / scale,
        r_left_x=arms.left_x / scale,
        r_right_x=arms.right_x / scale,
        y_O=selection.y_O,
        rho_tol_px=k.rho_tolerance_px,
        phi_tol=math.radians(k.phi_tolerance_deg),
        terminal_radius=k.terminal_radius_px,
    )

    n = len(run.times)
    X = _pose_matrices(run.poses)
    object_poses = np.column_stack([_compose_all(X, -ref), run.poses[:, 2]])
    heading = math.atan2(selection.y_O[1], selection.y_O[0])
    centres = [selection.push.P_L - p.radius * selection.y_O,
               selection.push.P_R - p.radius * selection.y_O]
    pusher_poses = np.stack(
        [np.column_stack([_compose_all(X, c - ref), run.poses[:, 2] + heading]) for c in centres],
        axis=1,
    )
    converged = run.termination == "converged"
    controller = np.full((n, len(CONTROLLER_TELEMETRY)), np.nan)
    columns = {name: i for i, name in enumerate(CONTROLLER_TELEMETRY)}
    controller[:, columns["active"]] = 1.0
    controller[:, columns["converged"]] = 0.0
    if converged:
        controller[-1, columns["converged"]] = 1.0
    for j, name in enumerate(("rho_bar", "alpha_bar", "phi_bar", "psi_bar")):
        controller[:, columns[name]] = run.image_states[:, j]
    controller[:, columns["v"]] = run.v
    controller[:, columns["omega"]] = run.omega
    controller[:, columns["lyapunov"]] = lyapunov_values(run.image_states, **gains.as_kwargs())
    adapter = np.zeros((n, len(KHEPERA_TELEMETRY)))
    a_columns = {name: i for i, name in enumerate(KHEPERA_TELEMETRY)}
    adapter[:, a_columns["phase"]] = Phase.PUSH
    if converged:
        adapter[-1, a_columns["phase"]] = Phase.DONE
    adapter[:, a_columns["selection_count"]] = 1
    adapter[:, a_columns["seen"]] = 1
    for i, r_x in enumerate((arms.left_x, arms.right_x)):
        # (62)-(63): robot speed = object speed + lateral lever arm x omega, in m/s.
        adapter[:, a_columns[f"v_{i}"]] = scale * run.v + r_x * run.omega
        adapter[:, a_columns[f"omega_{i}"]] = run.omega
    result = RunResult(
        scenario=scenario,
        times=run.times,
        object_poses=object_poses,
        pusher_poses=pusher_poses,
        controller=controller,
        adapter=adapter,
        adapter_columns=KHEPERA_TELEMETRY,
        sim_time=float(run.times[-1]),
        wall_time=time.perf_counter() - wall_start,
        frames=n,
        converged_time=float(run.times[-1]) if converged else None,
        termination=_KINEMATIC_TERMINATION[run.termination],
        stop_reason="stalled" if run.termination == "stalled" else "",
        selection_message="selected",
        selection=selection,
        selections=1,
        footprint=footprint,
    )
    result.metrics = run_metrics(result)
    return result
