"""Measurements of tools/benchmark.py that compare a run with its parts, each side by side in
one fresh process:

- :func:`replay_child`: the full projected Fig. 12 run (``run_scenario``) against the plant
  alone (table, object, robots and their drive servos; no camera, no controller) replaying the
  wheel-speed commands the controller sent in that run, recorded at every plant step. Their
  wall-time ratio is the controller side's overhead (feature source, selection, servo,
  adapter, loggers) over the physics. The replay is not exact: its object ends a few
  millimetres from the run's (reported), for a reason not found yet;
- :func:`rendered_child`: the rendered Fig. 12 run against the render cost alone (frames of
  the same scene at the camera's resolution, measured before and after the run): the run's
  wall time over (frames x one frame's render time) is what the run costs beyond rendering.

    python tools/bench_parts.py replay|rendered
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "examples" / "khepera_fig12.yaml"


def render_frames(frames: int = 10, *, width: int = 1280, height: int = 960) -> dict:
    """Wall and CPU ms per rendered frame of the Fig. 12 scene at ``width`` x ``height``, the
    object moved before every frame (after one warm-up frame: texture upload, pipeline
    set-up)."""
    from pydrake.systems.framework import DiagramBuilder

    from pushviz_drake.scenario_io import load_scenario
    from pushviz_drake.scene.builder import add_push_scene, set_initial_state, set_object_pose

    scenario = load_scenario(SCENARIO)
    scenario.controller.planner = "paper"
    scenario.camera.width, scenario.camera.height = width, height
    builder = DiagramBuilder()
    scene = add_push_scene(builder, scenario, camera=True)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = scene.plant.GetMyMutableContextFromRoot(context)
    set_initial_state(scene.plant, plant_context, scenario)
    sensor_context = scene.camera.GetMyContextFromRoot(context)
    port = scene.camera.color_image_output_port()
    port.Eval(sensor_context)
    start, cpu_start = time.perf_counter(), time.process_time()
    for k in range(frames):
        set_object_pose(scene.plant, plant_context, x=0.01 * (k + 1), y=0.0, yaw=0.02 * k)
        port.Eval(sensor_context)
    return dict(frames=frames, wall_ms=1e3 * (time.perf_counter() - start) / frames,
                cpu_ms=1e3 * (time.process_time() - cpu_start) / frames)


def _command_sampler(size: int, period: float):
    """A LeafSystem whose discrete state takes its input's value at each periodic discrete
    update (every ``period`` from t = 0): the value the plant's own discrete update reads at
    that time, after the camera's unrestricted updates and before any discrete update."""
    from pydrake.systems.framework import BasicVector, LeafSystem

    class CommandSampler(LeafSystem):
        def __init__(self):
            super().__init__()
            self._input = self.DeclareVectorInputPort("command", BasicVector(size))
            state = self.DeclareDiscreteState(size)
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=period, offset_sec=0.0, update=self._sample
            )
            self.DeclareStateOutputPort("sampled", state)

        def _sample(self, context, discrete_state):
            discrete_state.set_value(self._input.Eval(context))

    return CommandSampler()


def _record_commands(scenario, duration: float) -> tuple[dict, np.ndarray]:
    """The controller's command to each robot as the plant read it at every step of the
    closed loop (the wiring of ``build_diagram``, each command port also into a sampler
    logged after every step): name -> (times, values (n, k)); and the object's final planar
    pose."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    from pushviz_drake.controller import MakePushController, target_features
    from pushviz_drake.robots import robot_kind
    from pushviz_drake.station import MakePushStation, target_observation

    kind = robot_kind(scenario)
    builder = DiagramBuilder()
    station = MakePushStation(scenario)
    controller = MakePushController(
        scenario, target=target_features(scenario, target_observation(scenario))
    )
    builder.AddSystem(station.diagram)
    builder.AddSystem(controller.diagram)
    builder.Connect(station.diagram.GetOutputPort(station.camera_port),
                    controller.diagram.GetInputPort(station.camera_port))
    for name in kind.feedback_ports:
        builder.Connect(station.diagram.GetOutputPort(name),
                        controller.diagram.GetInputPort(name))
    step = scenario.plant.time_step
    loggers = {}
    for name in kind.command_ports:
        port = controller.diagram.GetOutputPort(name)
        builder.Connect(port, station.diagram.GetInputPort(name))
        sampler = builder.AddSystem(_command_sampler(port.size(), step))
        builder.Connect(port, sampler.get_input_port())
        loggers[name] = LogVectorOutput(sampler.get_output_port(), builder, step)
    simulator = Simulator(builder.Build())
    station.set_initial_state(simulator.get_mutable_context(), scenario)
    simulator.AdvanceTo(duration)
    logs = {name: log.FindLog(simulator.get_context()) for name, log in loggers.items()}
    # A step's publishes come before the next step's updates: the log at t_(k+1) holds the
    # sample taken at t_k (the log at t = 0, before any update, is the initial zero).
    commands = {name: (log.sample_times()[:-1], log.data().T[1:]) for name, log in logs.items()}
    plant = station.scene.plant
    X = plant.EvalBodyPoseInWorld(plant.GetMyContextFromRoot(simulator.get_context()),
                                  station.scene.object_body)
    return commands, np.array([*X.translation()[:2], X.rotation().ToRollPitchYaw().yaw_angle()])


def _replay(scenario, commands: dict, duration: float) -> tuple[float, np.ndarray]:
    """Wall seconds of the plant alone replaying ``commands`` (zero-order hold) for
    ``duration``, and the object's final planar pose (x, y, yaw)."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from pushviz_drake.robots import robot_kind
    from pushviz_drake.scene.builder import add_push_scene, set_initial_state

    builder = DiagramBuilder()
    scene = add_push_scene(builder, scenario, camera=False)
    drivers = robot_kind(scenario).add_drivers(builder, scene, scenario)
    for name, port in drivers.inputs.items():
        times, values = commands[name]
        # Each sample held from half a step before its time (rounding in the step times
        # cannot pick a neighbour).
        breaks = np.append(times - 0.5 * scenario.plant.time_step, times[-1] + 1.0)
        hold = PiecewisePolynomial.ZeroOrderHold(breaks, np.vstack([values, values[-1:]]).T)
        builder.Connect(builder.AddSystem(TrajectorySource(hold)).get_output_port(), port)
    simulator = Simulator(builder.Build())
    plant_context = scene.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    set_initial_state(scene.plant, plant_context, scenario)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - start
    X = scene.plant.EvalBodyPoseInWorld(plant_context, scene.object_body)
    yaw = float(X.rotation().ToRollPitchYaw().yaw_angle())
    return wall, np.array([*X.translation()[:2], yaw])


def replay_child() -> dict:
    """In this process: the full projected run, its commands recorded, the plant replaying
    them. ``final_diff_m``: how far the replay's object ends from the full run's (the replay
    is the same physics, so nearly nothing)."""
    from pushviz_drake.run import run_scenario
    from pushviz_drake.scenario_io import load_scenario

    scenario = load_scenario(SCENARIO)
    scenario.controller.planner = "paper"
    scenario.mode = "projected"
    result = run_scenario(scenario)
    duration = result.sim_time
    commands, _ = _record_commands(scenario, duration)
    replay_wall, final = _replay(scenario, commands, duration)
    end = result.object_poses[-1]
    return dict(sim=duration, full_wall=result.wall_time, replay_wall=replay_wall,
                ratio=result.wall_time / replay_wall,
                final_diff_m=float(np.hypot(*(final[:2] - end[:2]))))


def rendered_child(frames: int = 20) -> dict:
    """In this process: ``frames`` render-only frames, the rendered Fig. 12 run, again
    ``frames`` render-only frames; the run's wall time over (its frames x the mean render
    time)."""
    import resource

    from pushviz_drake.run import run_scenario
    from pushviz_drake.scenario_io import load_scenario

    scenario = load_scenario(SCENARIO)
    scenario.controller.planner = "paper"
    scenario.mode = "rendered"
    before = render_frames(frames, width=scenario.camera.width, height=scenario.camera.height)
    result = run_scenario(scenario)
    after = render_frames(frames, width=scenario.camera.width, height=scenario.camera.height)
    render_ms = 0.5 * (before["wall_ms"] + after["wall_ms"])
    m = result.metrics
    return dict(
        resolution=f"{scenario.camera.width} x {scenario.camera.height}",
        rate_hz=scenario.camera.rate_hz, sim=result.sim_time, wall=result.wall_time,
        frames=result.frames, render_ms=render_ms, render_cpu_ms=0.5 * (before["cpu_ms"]
                                                                        + after["cpu_ms"]),
        render_ms_spread=abs(before["wall_ms"] - after["wall_ms"]),
        overhead=result.wall_time / (result.frames * 1e-3 * render_ms),
        rtf=result.sim_time / result.wall_time, success=bool(m["success"]),
        position_error_m=m["final_position_error_m"], yaw_error_deg=m["final_yaw_error_deg"],
        peak_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    )


PREVIOUS_HEADING = "## The previous run"


def previous_run(path: Path) -> list[str]:
    """The tables of the BENCHMARKS.md at ``path`` (without its own previous run), headings
    one level down, under :data:`PREVIOUS_HEADING`; nothing when there is no such file."""
    if not path.exists():
        return []
    text = path.read_text().split(PREVIOUS_HEADING)[0]
    lines = text.strip().splitlines()
    if lines and lines[0].startswith("# "):
        lines = lines[1:]
    body = ["#" + line if line.startswith("## ") else line for line in lines]
    while body and not body[0].strip():
        body = body[1:]
    return [PREVIOUS_HEADING, "", "The file this run replaced, as it was:", "", *body, ""]


def in_child(part: str) -> dict:
    """``part`` ("replay" or "rendered") measured in a fresh process."""
    out = subprocess.run([sys.executable, __file__, part], check=True, capture_output=True,
                         text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None) -> int:
    part = (argv if argv is not None else sys.argv[1:])[0]
    print(json.dumps({"replay": replay_child, "rendered": rendered_child}[part]()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
