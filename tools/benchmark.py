"""Measure the Khepera pipeline's speed and memory and write BENCHMARKS.md.

    python tools/benchmark.py [--frames 40] [--out BENCHMARKS.md] [--suite200 [--keep DIR]]
                               [--baseline DIR]

Prints a table and writes it (with the machine it ran on) to ``--out``:

- per-frame feature extraction (ArUco + edge refinement + homography fit) and control (image
  state, (24)-(25) with (43)-(44), (62)-(64) for both robots) at 640 x 480 and the paper's
  1024 x 768 and 1280 x 960, median and 95th percentile over ``--frames`` rendered frames of
  the Fig. 12 scene;
- real-time factor (simulated / wall seconds) and peak resident memory of full Fig. 12 runs
  in rendered, projected and kinematic mode, each mode in a fresh process (kinematic: the
  median of several runs, see ``bench_baseline.RUN_REPEATS``);
- batch throughput: scenarios per minute of ``pushviz bench`` in each mode with 1 and 2
  workers (the paper-like suite's first scenarios), and each worker's peak memory;
- the scene alone: render time of a 1280 x 960 frame (the object moved every frame), and the
  physics' speed (simulated / wall and / CPU seconds) of a straight two-robot push and of bodies
  at rest, without camera or controller;
- side by side in one process each (``tools/bench_parts.py``): the rendered run against the
  render cost alone (wall time over frames x one frame's render time), and the full projected
  run against the plant alone replaying the wheel commands recorded in that run (the
  controller side's overhead);
- the machine gauge of ``tools/gauge.py`` (a bare box-on-table plant and a fixed NumPy
  workload), measured before and after the rest, and every run's real-time factor and every
  batch's throughput over each gauge factor (their mean), so that runs on two machines
  compare; the load average at the start and at the end;
- the previous BENCHMARKS.md's tables, kept beside the new ones under "The previous run".
- with ``--baseline DIR`` (a checkout of older code, e.g. the 2026-12-14 run's, commit
  6a24786): the Fig. 12 projected and kinematic runs of both, alternating
  (``tools/bench_baseline.py``), and this checkout's speed over the older one's;
- with ``--suite200``: the wall time of the 200-scenario random Khepera suite in projected
  mode with 2 workers (10-15 minutes; ``--keep DIR`` keeps its results and summary figure).

Runs are sequential, so nothing of the benchmark competes for the cores; compare numbers
within one run.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_baseline import baseline_lines, compare, fig12_runs  # noqa: E402
from bench_parts import in_child, previous_run, render_frames  # noqa: E402
from bench_report import batch_lines, headline_lines, parts_lines  # noqa: E402
from gauge import gauge, gauge_lines, mean_gauge  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "examples" / "khepera_fig12.yaml"


def _frames(width: int, height: int, count: int):
    from pushviz_drake.scenario import Pose2d
    from pushviz_drake.scenario_io import load_scenario
    from pushviz_drake.scene.builder import render_image

    scenario = load_scenario(SCENARIO)
    scenario.camera.width, scenario.camera.height = width, height
    start, target = scenario.object.initial_pose, scenario.object.target_pose
    images = []
    for k in range(count):
        s = k / max(count - 1, 1)
        pose = Pose2d(
            start.x + s * (target.x - start.x),
            start.y + s * (target.y - start.y),
            start.yaw_deg + s * (target.yaw_deg - start.yaw_deg),
        )
        images.append(render_image(scenario, object_pose=pose, pushers=True))
    target_image = render_image(scenario, object_pose=target, pushers=False)
    return scenario, images, target_image


def frame_timings(width: int, height: int, count: int) -> dict:
    """Median and p95 (ms) of feature extraction and of control per frame.

    Control is the controller side's own systems evaluated on each frame's features: the
    VisualServoController's ``servo`` output and the KheperaPusherAdapter's commands, with
    the adapter pushing.
    """
    from pydrake.systems.framework import DiagramBuilder

    from pushviz_drake.core.approach import Phase
    from pushviz_drake.core.push_phases import PhaseState
    from pushviz_drake.core.selection import select_task
    from pushviz_drake.perception.extract import MarkerDetector, extract_features
    from pushviz_drake.robots import robot_kind
    from pushviz_drake.scene.builder import add_push_scene
    from pushviz_drake.systems.controller import (
        SelectionStatus,
        SelectorParams,
        ServoParams,
        VisualServoController,
    )

    scenario, images, target_image = _frames(width, height, count)
    scene = add_push_scene(DiagramBuilder(), scenario, camera=False)
    layouts = dict(
        object_layout=scene.object_layout,
        footprint=scene.footprint,
        pusher_layouts=scene.pusher_layouts,
    )
    detector = MarkerDetector()
    target = extract_features(target_image, detector=detector, **layouts)
    first = extract_features(images[0], detector=detector, **layouts)
    selection = select_task(
        first.object_homography, target.object_homography, scene.footprint,
        **SelectorParams.from_scenario(
            scenario, pusher_radius=robot_kind(scenario).pusher_radius(scenario)
        ).select_task_settings(),
    )
    status = SelectionStatus(selection=selection, message="selected", count=1)
    controller = VisualServoController(
        params=ServoParams.from_scenario(scenario), target_features=target
    )
    adapter = robot_kind(scenario).make_adapter(scenario, footprint=scene.footprint)
    c_ctx, a_ctx = controller.CreateDefaultContext(), adapter.CreateDefaultContext()
    controller.GetInputPort("selection").FixValue(c_ctx, status)
    adapter.GetInputPort("selection").FixValue(a_ctx, status)
    adapter.set_phase_state(
        a_ctx, dataclasses.replace(PhaseState.initial(), phase=Phase.PUSH, role=0)
    )
    extract_ms, control_ms = [], []
    for _ in range(2):  # the first pass warms caches up and is not counted
        extract_ms.clear()
        control_ms.clear()
        for image in images:
            t0 = time.perf_counter()
            features = extract_features(image, detector=detector, **layouts)
            t1 = time.perf_counter()
            controller.GetInputPort("features").FixValue(c_ctx, features)
            servo = controller.GetOutputPort("servo").Eval(c_ctx)
            adapter.GetInputPort("features").FixValue(a_ctx, features)
            adapter.GetInputPort("servo").FixValue(a_ctx, servo)
            adapter.GetOutputPort("pusher_commands").Eval(a_ctx)
            t2 = time.perf_counter()
            extract_ms.append(1e3 * (t1 - t0))
            control_ms.append(1e3 * (t2 - t1))
    total = np.add(extract_ms, control_ms)
    return {
        "resolution": f"{width} x {height}",
        "extract_median": float(np.median(extract_ms)),
        "extract_p95": float(np.percentile(extract_ms, 95)),
        "control_median": float(np.median(control_ms)),
        "control_p95": float(np.percentile(control_ms, 95)),
        "total_median": float(np.median(total)),
        "total_p95": float(np.percentile(total, 95)),
    }


def run_timing(mode: str) -> dict:
    """Fig. 12 runs in a fresh process: simulated and (median) wall time, peak RSS. The
    rendered run is the one of ``bench_parts.rendered_child`` (also its render cost)."""
    if mode == "rendered":
        data = in_child("rendered")
        return dict(data, mode=mode, runs=1, first=data["wall"])
    data = fig12_runs(mode)
    data["rtf"] = data["sim"] / data["wall"]
    data["mode"] = mode
    return data


#: Scenarios per batch-throughput measurement, by mode (kinematic runs take milliseconds).
BATCH_SCENARIOS = {"kinematic": 20, "projected": 4, "rendered": 4}
PAPER_LIKE = ROOT / "examples" / "suites" / "khepera_paper_like_20.yaml"
RANDOM_200 = ROOT / "examples" / "suites" / "khepera_random_200.yaml"


def batch_timing(
    mode: str,
    jobs: int,
    suite: Path = PAPER_LIKE,
    count: int | None = None,
    keep: Path | None = None,
) -> dict:
    """``run_batch`` over the suite's first ``count`` scenarios in ``mode`` with ``jobs``
    workers, into a fresh folder (``keep``, emptied first, or a temporary one): wall time,
    scenarios per minute, workers' peak memory."""
    import shutil
    import tempfile

    from pushviz_drake.evaluation.batch import run_batch
    from pushviz_drake.evaluation.suite import load_suite

    _, scenarios = load_suite(suite)
    scenarios = scenarios[: count or BATCH_SCENARIOS[mode]]
    for scenario in scenarios:
        scenario.controller.planner = "paper"  # the paper's single leg, as the older runs
    with tempfile.TemporaryDirectory() as scratch:
        out = scratch
        if keep is not None:
            shutil.rmtree(keep, ignore_errors=True)
            out = keep
        t0 = time.perf_counter()
        report = run_batch(scenarios, out, jobs=jobs, mode=mode, progress=False,
                           summary=keep is not None)
        wall = time.perf_counter() - t0
    records = report.records
    return {
        "mode": mode,
        "jobs": jobs,
        "scenarios": len(records),
        "wall": wall,
        "per_minute": 60.0 * len(records) / wall,
        "sim": sum(r.get("sim_time_s") or 0.0 for r in records),
        "worker_peak_mb": max(r.get("worker_peak_rss_mb") or 0.0 for r in records),
        "successes": sum(bool(r.get("success")) for r in records),
    }


def physics_timing(case: str, duration: float) -> dict:
    """Simulated seconds per wall and per CPU second of the plant alone (no camera, no
    controller): ``push``, two robots driving into the default box at 0.1 m/s, or ``rest``."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from pushviz_drake.robots import robot_kind
    from pushviz_drake.scenario import Pose2d, Scenario
    from pushviz_drake.scene.builder import add_push_scene, set_initial_state

    scenario = Scenario()
    wheel = 0.0
    if case == "push":
        y0 = -0.5 * scenario.object.size[1] - scenario.pushers.radius - 0.01
        scenario.pushers.left_start = Pose2d(-0.25, y0, 90.0)
        scenario.pushers.right_start = Pose2d(0.25, y0, 90.0)
        wheel = 0.1 / scenario.pushers.wheel_radius
    builder = DiagramBuilder()
    scene = add_push_scene(builder, scenario, camera=False)
    source = builder.AddSystem(ConstantVectorSource(np.full(2, wheel)))
    for port in robot_kind(scenario).add_drivers(builder, scene, scenario).inputs.values():
        builder.Connect(source.get_output_port(), port)
    simulator = Simulator(builder.Build())
    plant_context = scene.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    set_initial_state(scene.plant, plant_context, scenario)
    simulator.Initialize()
    start, cpu_start = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(duration)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    return dict(case=case, sim=duration, per_wall=duration / wall, per_cpu=duration / cpu)


def gauge_in_child() -> dict:
    """:func:`gauge` in a fresh process (this one stays small for the children's memory)."""
    out = subprocess.run([sys.executable, str(Path(__file__).with_name("gauge.py")), "--json"],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def _labelled(rows: list[str], label: str) -> list[str]:
    """The gauge table's rows with ``label`` after each gauge's name."""
    return [r.replace("| plant |", f"| plant, {label} |", 1)
            .replace("| numpy |", f"| numpy, {label} |", 1) for r in rows]


def _load(averages) -> str:
    return " / ".join(f"{a:.2f}" for a in averages)


def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    from importlib.metadata import version as package_version

    version = package_version("drake")
    return f"{os.cpu_count()} cores, {cpu}, Python {platform.python_version()}, drake {version}"


#: Parts ``--only`` can measure: the full runs by mode, the gauge, the plant replay.
PARTS = ("rendered", "projected", "kinematic", "gauge", "replay")


def run_lines(runs: list[dict], machine: dict | None) -> list[str]:
    """The full runs' table; with a gauge, each real-time factor over each gauge factor."""
    header = ("| mode | runs | simulated (s) | wall (s) | real-time factor | peak memory (MB) "
              "| parked |")
    rule = "|---|---|---|---|---|---|---|"
    if machine is not None:
        header += " factor / plant gauge | factor / NumPy gauge (per k steps/s) |"
        rule += "---|---|"
    lines = [header, rule]
    for r in runs:
        first = f" ({r['sim'] / r['first']:.0f} first)" if r["runs"] > 1 else ""
        wall = f"{r['wall']:.3f}" if r["wall"] < 1 else f"{r['wall']:.1f}"
        row = (f"| {r['mode']} | {r['runs']} | {r['sim']:.1f} | {wall} | {r['rtf']:.2f}{first} "
               f"| {r['peak_mb']:.0f} | {'yes' if r['success'] else 'no'} |")
        if machine is not None:
            row += (f" {r['rtf'] / machine['plant']['per_wall']:.3g} "
                    f"| {r['rtf'] / machine['numpy']['per_wall']:.3g} |")
        lines.append(row)
    return lines


def partial_report(parts: set[str]) -> list[str]:
    """``--only``: the gauge, the full runs of the modes named in ``parts``, the replay."""
    runs = []
    for mode in ("rendered", "projected", "kinematic"):
        if mode in parts:
            print(f"running the Fig. 12 scenario in {mode} mode ...", file=sys.stderr)
            runs.append(run_timing(mode))
    machine = None
    lines = [f"Measured by `python tools/benchmark.py --only {','.join(sorted(parts))}` on "
             f"{time.strftime('%Y-%m-%d')}: {_machine()}.", ""]
    if "gauge" in parts:
        print("the machine gauge ...", file=sys.stderr)
        machine = gauge()
        lines += gauge_lines(machine) + [""]
    if runs:
        lines += run_lines(runs, machine) + [""]
    if "replay" in parts:
        print("the projected run against the plant replaying its commands ...", file=sys.stderr)
        r = in_child("replay")
        lines += [f"Projected run {r['full_wall']:.1f} s, the plant replaying its commands "
                  f"{r['replay_wall']:.1f} s: ratio {r['ratio']:.2f} (the replay ends "
                  f"{1e3 * r['final_diff_m']:.1f} mm from the run).", ""]
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=40, help="rendered frames per resolution")
    parser.add_argument("--out", type=Path, default=ROOT / "BENCHMARKS.md")
    parser.add_argument("--suite200", action="store_true",
                        help="also time the 200-scenario projected suite (10-15 min)")
    parser.add_argument("--keep", type=Path, default=None, metavar="DIR",
                        help="with --suite200: write that batch's results to DIR (emptied "
                        "first) instead of a temporary folder")
    parser.add_argument("--baseline", type=Path, default=None, metavar="DIR",
                        help="also run the Fig. 12 runs of the checkout in DIR side by side")
    parser.add_argument("--only", default=None, metavar="PARTS",
                        help="comma-separated subset to measure and print, not written unless "
                        f"--out is given: {','.join(PARTS)}")
    args = parser.parse_args(argv)
    if args.only is not None:
        parts = set(args.only.split(","))
        if not parts <= set(PARTS):
            parser.error(f"--only: unknown parts {sorted(parts - set(PARTS))}")
        out = args.out if "--out" in (argv if argv is not None else sys.argv) else None
        lines = partial_report(parts)
        text = "\n".join(lines)
        print(text)
        if out is not None:
            out.write_text(text)
        return 0

    load_start = os.getloadavg()
    # The gauge and the full runs first, in fresh processes: a child's peak-memory figure
    # starts from this process's size at the fork (Linux keeps the high-water mark across
    # exec), and it is small before the frame timings load pydrake and the rendered frames.
    print("the machine gauge ...", file=sys.stderr)
    gauges = [gauge_in_child()]
    runs = []
    for mode in ("rendered", "projected", "kinematic"):
        print(f"running the Fig. 12 scenario in {mode} mode ...", file=sys.stderr)
        runs.append(run_timing(mode))
    print("the projected run against the plant replaying its commands ...", file=sys.stderr)
    replay = in_child("replay")
    against = None if args.baseline is None else compare(args.baseline)
    batches = []
    for mode in ("kinematic", "projected", "rendered"):
        for jobs in (1, 2):
            print(f"batch of {BATCH_SCENARIOS[mode]} {mode} scenarios, {jobs} worker(s) ...",
                  file=sys.stderr)
            batches.append(batch_timing(mode, jobs))
    suite200 = None
    if args.suite200:
        print("the 200-scenario random suite, projected, 2 workers ...", file=sys.stderr)
        suite200 = batch_timing("projected", 2, suite=RANDOM_200, count=200, keep=args.keep)
    rows = []
    for width, height in ((640, 480), (1024, 768), (1280, 960)):
        print(f"timing features + control at {width} x {height} ...", file=sys.stderr)
        rows.append(frame_timings(width, height, args.frames))
    print("timing the scene alone: rendering and physics ...", file=sys.stderr)
    render = render_frames(10)
    physics = [physics_timing("push", 3.0), physics_timing("rest", 2.0)]
    print("the machine gauge again ...", file=sys.stderr)
    gauges.append(gauge())
    machine = mean_gauge(gauges)
    load_end = os.getloadavg()
    rendered = next(r for r in runs if r["mode"] == "rendered")
    by_mode = {r["mode"]: r for r in runs}

    lines = [
        "# Benchmarks",
        "",
        f"Measured by `python tools/benchmark.py{' --suite200' if suite200 else ''}` on "
        f"{time.strftime('%Y-%m-%d')}: {_machine()}. Load average (1, 5, 15 min) "
        f"{_load(load_start)} at the start, {_load(load_end)} at the end (the machine is "
        "shared: compare ratios measured in one run, and figures over the gauge between runs).",
        "Regenerate with the same command.",
        "",
        *headline_lines(by_mode, rendered, replay, suite200, machine),
        "",
        *([] if against is None else ["## Against the older code", "",
                                      *baseline_lines(against, args.baseline), ""]),
        "## Per frame: feature extraction + control (ms)",
        "",
        f"{args.frames} rendered frames of the Fig. 12 scene along the start-target path.",
        "",
        "| resolution | extraction median | extraction p95 | control median | control p95 "
        "| total median | total p95 |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['resolution']} | {r['extract_median']:.1f} | {r['extract_p95']:.1f} "
            f"| {r['control_median']:.2f} | {r['control_p95']:.2f} "
            f"| {r['total_median']:.1f} | {r['total_p95']:.1f} |"
        )
    lines += [
        "",
        "Target: features + control under 10 ms per 1280 x 960 frame.",
        "",
        "## The scene alone: rendering and physics",
        "",
        f"Rendering a 1280 x 960 frame of the Fig. 12 scene, the object moved before each of "
        f"{render['frames']} frames: {render['wall_ms']:.1f} ms wall, {render['cpu_ms']:.1f} ms "
        "CPU per frame.",
        "",
        "| plant alone (no camera, no controller) | simulated (s) | simulated s / wall s "
        "| simulated s / CPU s |",
        "|---|---|---|---|",
    ]
    labels = {"push": "two robots push the box straight at 0.1 m/s", "rest": "bodies at rest"}
    for p in physics:
        lines.append(f"| {labels[p['case']]} | {p['sim']:.1f} | {p['per_wall']:.2f} "
                     f"| {p['per_cpu']:.2f} |")
    lines += [
        "",
        *parts_lines(rendered, replay),
        "",
        "## Machine gauge (`tools/gauge.py`)",
        "",
        "Fixed workloads independent of the project, measured before and after the rest; the "
        "figures below are divided by the mean of the two.",
        "",
        *_labelled(gauge_lines(gauges[0]), "before"),
        *_labelled(gauge_lines(gauges[1]), "after")[2:],
        "",
        "## Full runs (examples/khepera_fig12.yaml, each mode in a fresh process)",
        "",
        "Wall time from the scenario to the result (diagram build and metrics included); with "
        "several runs in one process, their median (the first run in brackets).",
        "",
        *run_lines(runs, machine),
        "",
        "## Batches (`pushviz bench`, the paper-like suite's first scenarios)",
        "",
        *batch_lines(batches, suite200, machine),
        "",
        *previous_run(args.out),
    ]
    text = "\n".join(lines)
    print(text)
    args.out.write_text(text)
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
