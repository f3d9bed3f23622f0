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

import dataclasses
import math
import time

import numpy as np

from pushviz_drake.core.approach import Phase
from pushviz_drake.core.camera_model import plane_to_image_homography
from pushviz_drake.core.image_state import lyapunov_values
from pushviz_drake.core.selection import select_task
from pushviz_drake.core.turning import turn_selection
from pushviz_drake.core.unicycle import pose_matrix
from pushviz_drake.scenario import Scenario

_KINEMATIC_TERMINATION = {"converged": "converged", "stalled": "stopped", "timeout": "timeout",
                          "infeasible": "infeasible"}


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
    from pushviz_drake.systems.controller import (  # noqa: PLC0415
        CONTROLLER_TELEMETRY,
        SelectorParams,
        ServoParams,
        drive_selection,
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
    H_start, H_target = features(start).object_homography, features(target).object_homography
    try:
        selection = select_task(H_start, H_target, footprint, **settings)
    except ValueError:
        if k.planner != "auto":
            raise
        # G on its target: no direction to push in; the plan may turn the object in place
        # (drawn, should it end at once, with the robots where a turn would put them).
        selection = turn_selection(H_start, H_target, footprint, 1,
                                   pusher_radius=settings["pusher_radius"])
    H_W = plane_to_image_homography(camera, o.height)
    if before_simulation is not None:
        before_simulation()
    run = manoeuvre = None
    if k.planner == "auto":
        run, manoeuvre = _auto_run(scenario, footprint, features, start, target, selection)
    if run is None:  # the paper's planner
        run = _paper_frames(drive_selection(selection, start, target, H_W,
                                            servo=ServoParams.from_scenario(scenario),
                                            duration=scenario.duration), selection, p.radius)
    selection = run.selection or selection
    scale = k.speed_scale
    n = len(run.times)
    object_poses, pusher_poses = run.object_poses, run.pusher_poses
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
    adapter[:, a_columns["seen"]] = 1
    adapter[:, a_columns["selection_count"]] = run.leg_index + 1
    for i in range(2):
        # (62)-(63): robot speed = object speed + lateral lever arm x omega, in m/s.
        adapter[:, a_columns[f"v_{i}"]] = scale * run.v + run.r_x[:, i] * run.omega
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
        stop_reason={"stalled": "stalled", "infeasible": "infeasible"}.get(run.termination, ""),
        selection_message=run.message,
        selection=selection,
        selections=int(run.leg_index[-1]) + 1,
        manoeuvre=manoeuvre,
        footprint=footprint,
    )
    result.metrics = run_metrics(result)
    return result


@dataclasses.dataclass
class _Frames:
    """A kinematic run's frames: times, object and pusher poses (W), image states and
    commands, each robot's lateral lever arm, the leg of every row, the termination."""

    times: np.ndarray
    object_poses: np.ndarray
    pusher_poses: np.ndarray
    image_states: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    r_x: np.ndarray
    leg_index: np.ndarray
    termination: str
    message: str = "selected"
    #: The last selection (the auto planner's); None: the paper's first one.
    selection: object = None


def _paper_frames(run, selection, radius: float) -> _Frames:
    """The frames of the paper's single leg: ``drive_selection``'s ``run`` on ``selection``."""
    ref = selection.reference
    X = _pose_matrices(run.poses)
    heading = math.atan2(selection.y_O[1], selection.y_O[0])
    centres = [c - radius * selection.y_O for c in (selection.push.P_L, selection.push.P_R)]
    pushers = np.stack(
        [np.column_stack([_compose_all(X, c - ref), run.poses[:, 2] + heading])
         for c in centres], axis=1)
    arms, n = selection.lever_arms, len(run.times)
    return _Frames(
        times=run.times, object_poses=np.column_stack([_compose_all(X, -ref), run.poses[:, 2]]),
        pusher_poses=pushers, image_states=run.image_states, v=run.v, omega=run.omega,
        r_x=np.tile([arms.left_x, arms.right_x], (n, 1)), leg_index=np.zeros(n, dtype=int),
        termination=run.termination)


def _auto_run(scenario, footprint, features, start, target, first):
    """``controller.planner: auto`` on the unicycle: every frame the selector's decision
    (:func:`~pushviz_drake.core.manoeuvre.auto_step`, on the projected image of the object
    now), the servo's command towards its goal, and an exact step of (7) for the reference
    point of the selection in force (G along a leg's carrot, M homing on the target), or a
    rotation about G for a turn in place; face switches take no time (no robots). A stall
    (the adapters' test: :func:`~pushviz_drake.core.stall.stall_step`) replans, as a stall of
    the robots does, until ``max_replans``; then the run stops. The paper's single leg, when
    it is the plan, runs in this loop too (its stall is the planner's to mend, as with the
    robots). Returns the joined run and the planner's state."""
    from pushviz_drake.core.image_state import lyapunov_value  # noqa: PLC0415
    from pushviz_drake.core.manoeuvre import auto_step, stall_value  # noqa: PLC0415
    from pushviz_drake.core.push_phases import after_stall  # noqa: PLC0415
    from pushviz_drake.core.selection import image_state_for  # noqa: PLC0415
    from pushviz_drake.core.stall import stall_step  # noqa: PLC0415
    from pushviz_drake.core.turning import stop_phi_tolerance  # noqa: PLC0415
    from pushviz_drake.core.unicycle import unicycle_arc  # noqa: PLC0415
    from pushviz_drake.robots import robot_kind  # noqa: PLC0415
    from pushviz_drake.station import table_outline_px  # noqa: PLC0415
    from pushviz_drake.systems.controller import (  # noqa: PLC0415
        SelectorParams,
        ServoParams,
        object_command,
    )

    k, radius = scenario.controller, scenario.pushers.radius
    params = SelectorParams.from_scenario(
        scenario, pusher_radius=robot_kind(scenario).pusher_radius(scenario))
    workspace = k.workspace_px or table_outline_px(scenario)
    params = dataclasses.replace(
        params, workspace_px=tuple(tuple(float(c) for c in q) for q in workspace))
    context = params.planner_context(footprint)
    settings = params.select_task_settings()

    def select(H, H_goal, only):
        return select_task(H, H_goal, footprint, only=only, **settings)

    dt, scale = 1.0 / scenario.camera.rate_hz, k.speed_scale
    servo = ServoParams.from_scenario(scenario)
    gains = servo.gains.as_kwargs()
    H_t = features(target).object_homography
    pose, m, selection, home, goal, final, leg = np.array(start, float), None, None, None, \
        None, True, -1
    rows, termination, message = [], "timeout", ""
    window, stalled = None, False
    steps = int(round(scenario.duration / dt))
    for i in range(steps + 1):
        t = i * dt
        H = features(pose).object_homography
        if stalled and after_stall(m.replans, k.max_replans) == Phase.STOPPED:
            termination = "stalled"
            break
        step = auto_step(context, select, m, H, H_t, t, stall=stalled,
                         current_y=None if selection is None or selection.turn else selection.y_O,
                         homing_ready=home is not None, max_replans=k.max_replans)
        m = step.manoeuvre
        if step.action == "infeasible":
            termination, message = "infeasible", step.message
            rows.append((t, pose.copy(), first, image_state_for(H, H_t, first.y_O)[0], 0.0,
                         0.0, 0))
            break
        if step.action == "leg":
            selection, home, goal, leg = step.selection, step.home, step.goal, leg + 1
            message, window = step.message, None
        elif step.action == "home":
            selection, home, goal = home, None, None
        elif step.action == "follow":
            goal = step.goal
        final = m.final
        H_goal = H_t if goal is None else goal
        state, _, _ = image_state_for(H, H_goal, selection.y_O, selection.reference)
        command = object_command(selection, H, H_goal, state, servo)
        rows.append((t, pose.copy(), selection, state, command.v, command.omega, leg))
        if final and (goal is None or selection.turn) and state.rho_bar < k.rho_tolerance_px \
                and abs(state.phi_bar) < stop_phi_tolerance(selection,
                                                             math.radians(k.phi_tolerance_deg)):
            termination = "converged"
            break
        # The adapters' stall test on the same value (the path left along a leg, else V).
        value = stall_value(m, goal is None)
        planned = value is not None
        if not planned:
            try:
                value = lyapunov_value(state, **gains)
            except ValueError:  # gains that break (29): no V of (54), nothing to watch
                value = math.nan
        window, stalled = stall_step(window, t, value, duration=k.stall_window,
                                     min_decrease=k.stall_decrease, kind=int(planned))
        if selection.turn:  # in place, about G
            pose = np.array([pose[0], pose[1], pose[2] + command.omega * dt])
            continue
        ref = selection.reference
        M = _compose(pose, ref)
        heading = math.atan2(selection.y_O[1], selection.y_O[0])
        x, y, yaw = unicycle_arc(M[0], M[1], pose[2], scale * command.v, command.omega, dt=dt,
                                 heading=heading)
        pose = np.array([*_compose((x, y, yaw), -np.asarray(ref)), yaw])
    return _auto_frames(rows, termination, message, radius, selection), m


def _auto_frames(rows, termination, message, radius, selection) -> _Frames:
    """The auto run's frames as a :class:`_Frames`."""
    pushers, r_x = [], []
    for _, pose, sel, *_ in rows:
        pushers.append([[*_compose(pose, c - radius * y), pose[2] + math.atan2(y[1], y[0])]
                        for c, y in zip((sel.push.P_L, sel.push.P_R), sel.push_directions,
                                        strict=True)])
        arms = sel.lever_arms
        r_x.append((arms.left_x, arms.right_x))
    return _Frames(
        times=np.array([r[0] for r in rows]), object_poses=np.array([r[1] for r in rows]),
        pusher_poses=np.array(pushers),
        image_states=np.array([[r[3].rho_bar, r[3].alpha_bar, r[3].phi_bar, r[3].psi_bar]
                               for r in rows]),
        v=np.array([r[4] for r in rows]), omega=np.array([r[5] for r in rows]),
        r_x=np.array(r_x), leg_index=np.array([max(r[6], 0) for r in rows]),
        termination=termination, message=message, selection=selection)
