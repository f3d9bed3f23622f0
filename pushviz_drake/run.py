"""Running a scenario: :func:`run_scenario` simulates the diagram of
:func:`~pushviz_drake.diagram.build_diagram` (or the kinematic mode) and returns a
:class:`~pushviz_drake.result.RunResult`."""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus

from pushviz_drake.core.approach import Phase
from pushviz_drake.diagram import build_diagram
from pushviz_drake.result import RunResult
from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario import Scenario

#: Simulated time the run goes on after the servo has converged or the robots were halted
#: (robots stopped, settling; the logs show them at rest).
SETTLE_TIME = 1.0


class _Progress:
    """A one-line progress report on stderr, at most every ``interval`` wall seconds."""

    def __init__(self, *, duration: float, enabled: bool, interval: float = 2.0):
        self._duration = duration
        self._enabled = enabled
        self._interval = interval
        self._start = time.perf_counter()
        self._last = -math.inf

    def __call__(self, t: float, phase: Phase, rho: float, phi: float) -> None:
        now = time.perf_counter()
        if not self._enabled or now - self._last < self._interval:
            return
        self._last = now
        print(
            f"\r  t = {t:6.1f} / {self._duration:.0f} s  {phase.name:<8} "
            f"rho = {rho:7.1f} px  phi = {math.degrees(phi):7.2f} deg  "
            f"wall {now - self._start:5.1f} s",
            end="",
            file=sys.stderr,
            flush=True,
        )

    def close(self) -> None:
        if self._enabled:
            print(file=sys.stderr)


def run_scenario(
    scenario: Scenario,
    *,
    meshcat=None,
    record: bool = False,
    progress: bool = False,
    before_simulation=None,
    on_frame=None,
) -> RunResult:
    """Simulate ``scenario`` until convergence (+ ``SETTLE_TIME``) or ``duration``.

    ``meshcat``: visualise into it, with the target ghost, the camera framing the table
    (:func:`~pushviz_drake.viz.meshcat.frame_table`); ``record=True`` also records for a
    replay. ``progress``:
    print a progress line on stderr. ``before_simulation``: called without arguments once the
    diagram is built (the layout and the target image have passed their checks), before the
    first step. ``on_frame(t, rgb)``: called with each camera frame as the controller reads
    it, (H, W, 3) uint8 at ``t = k / camera.rate_hz`` (rendered mode only; e.g. a
    :class:`pushviz_drake.viz.video.VideoWriter`'s ``write``). Raises ScenarioError (layout)
    or TargetImageError (target image) before simulating anything. ``mode: kinematic``
    scenarios go to :func:`pushviz_drake.kinematic_run.run_kinematic` (no diagram; ``meshcat``
    unused).
    """
    from pushviz_drake.evaluation.metrics import run_metrics  # noqa: PLC0415

    if scenario.mode == "kinematic":
        from pushviz_drake.kinematic_run import run_kinematic  # noqa: PLC0415

        if on_frame is not None:
            raise ValueError("on_frame: kinematic mode renders no camera images")
        return run_kinematic(scenario, before_simulation=before_simulation)

    wall_start = time.perf_counter()
    built = build_diagram(scenario, meshcat=meshcat, on_frame=on_frame)
    if before_simulation is not None:
        before_simulation()
    diagram = built.diagram
    station = built.station
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    station.set_initial_state(context, scenario)
    if meshcat is not None:
        from pushviz_drake.viz.meshcat import add_target_ghost, frame_table  # noqa: PLC0415

        add_target_ghost(meshcat, scenario, station.scene.footprint)
        frame_table(meshcat, scenario)
        if record:
            station.visualizer.StartRecording(set_transforms_while_recording=True)

    adapter = built.controller.adapter
    adapter_context = adapter.GetMyContextFromRoot(context)
    controller = built.controller.servo
    report = _Progress(duration=scenario.duration, enabled=progress)
    done_at: list[float] = []
    stopped_at: list[float] = []

    def monitor(root_context):
        t = root_context.get_time()
        phase = adapter.phase(adapter_context)
        if progress:
            row = controller.GetOutputPort("telemetry").Eval(
                controller.GetMyContextFromRoot(root_context)
            )
            report(t, phase, row[2], row[4])
        if phase == Phase.DONE:
            if not done_at:
                done_at.append(t)
            if t - done_at[0] >= SETTLE_TIME:
                return EventStatus.ReachedTermination(diagram, "converged")
        if phase == Phase.STOPPED:
            if not stopped_at:
                stopped_at.append(t)
            if t - stopped_at[0] >= SETTLE_TIME:
                return EventStatus.ReachedTermination(diagram, "stopped")
        return EventStatus.DidNothing()

    simulator.set_monitor(monitor)
    simulator.Initialize()
    simulator.AdvanceTo(scenario.duration)
    report.close()
    if meshcat is not None and record:
        station.visualizer.StopRecording()
        station.visualizer.PublishRecording()

    kind = robot_kind(scenario)
    logs = {name: log.FindLog(context) for name, log in built.loggers.items()}
    truth = logs["ground_truth"].data().T
    selection_status = built.controller.diagram.GetOutputPort("selection").Eval(
        built.controller.diagram.GetMyContextFromRoot(context)
    )
    result = RunResult(
        scenario=scenario,
        times=logs["ground_truth"].sample_times(),
        object_poses=truth[:, 0:3],
        pusher_poses=truth[:, 3:].reshape(len(truth), -1, 3),
        controller=logs["controller"].data().T,
        adapter=logs["adapter"].data().T,
        adapter_columns=robot_kind(scenario).telemetry_columns,
        sim_time=context.get_time(),
        wall_time=time.perf_counter() - wall_start,
        frames=int(round(context.get_time() * scenario.camera.rate_hz)) + 1,
        converged_time=done_at[0] if done_at else None,
        termination=_termination(done_at, stopped_at, adapter.stop_reason(adapter_context)),
        stop_reason=adapter.stop_reason(adapter_context),
        selection_message=selection_status.message,
        selection=selection_status.selection,
        selections=selection_status.count,
        manoeuvre=selection_status.manoeuvre,
        target_image=built.target_image,
        footprint=station.scene.footprint,
    )
    if "arm_contacts" in logs:
        result.arm_contacts = logs["arm_contacts"].data().T
        result.arm_states = np.stack(
            [logs[f"arm_state_{i}"].data().T for i in range(len(kind.command_ports))], axis=1
        )
    result.metrics = run_metrics(result)
    return result


def _termination(done_at: list, stopped_at: list, stop_reason: str) -> str:
    if done_at:
        return "converged"
    if stopped_at:
        return "infeasible" if stop_reason == "infeasible" else "stopped"
    return "timeout"
