"""The ``pushviz`` command line.

Subcommands:

* ``pushviz run SCENARIO.yaml``: simulate a scenario; optional replay HTML, figure, JSON.
* ``pushviz demo [khepera|dual_arm]``: the paper's first Khepera experiment (Fig. 12) or its
  dual-arm experiment (Figs. 15-16), outputs in a folder.
  Bad input is one line ``pushviz: error: FIELD: problem``, exit status 2 and no output file
  (outputs are written to temporary names and renamed once all are complete); gains failing
  the stability conditions are a warning, or with ``--strict-gains`` an error
  (:mod:`pushviz_drake.evaluation.gain_check`).
* ``pushviz bench SUITE.yaml``: run a suite of scenarios in parallel workers (resumable) and
  write per-scenario results, CSV/JSON tables and a summary figure.

* ``pushviz snapshot SCENARIO.yaml -o FILE.png``: the scenario camera's rendered image (by
  default the target image, usable as ``object.target_image``).

* ``pushviz servo SCENARIO.yaml --video ... --target ... --out DIR``: the controller alone
  on footage (:mod:`pushviz_drake.servo`).
* ``pushviz check-gains``: bounds of the distortion factors T (Prop. 1) for a camera and a
  workspace, and the gain conditions (26), (29), (30), (45), (46) of Sec. 3.3-3.4, printed as a
  table (see :mod:`pushviz_drake.core.stability_analysis`). Defaults: the paper's Sec. 3.5 scenario.

check-gains exit status: 0 when every counted condition holds, 1 when some fail, 2 on invalid
input.

Adding a subcommand: write ``_add_<name>(subparsers)`` that builds its parser and calls
``set_defaults(func=_cmd_<name>)``, and ``_cmd_<name>(args) -> int``; register it in
:func:`_build_parser` (or in a module of its own, as :mod:`pushviz_drake.cli_snapshot` and
:mod:`pushviz_drake.cli_servo` do, using :mod:`pushviz_drake.cli_support`). Keep heavy imports
(numpy, pydrake) inside ``_cmd_<name>`` so that ``pushviz --help`` stays fast.
"""

from __future__ import annotations

import argparse
import math
import sys

from pushviz_drake.cli_servo import add_servo
from pushviz_drake.cli_snapshot import add_snapshot
from pushviz_drake.cli_support import PROG, raise_interrupt
from pushviz_drake.cli_support import DefaultsFormatter as _DefaultsFormatter
from pushviz_drake.cli_support import error as _error

# The Sec. 3.5 scenario as plain literals (no numpy import for --help); tests keep them equal
# to the constants of pushviz_drake.core.paper_sec35.
_SEC35_GAINS = (0.2, 0.7, 0.4)  # k_rho, k_alpha, k_phi
_SEC35_CAMERA_POSITION = (-2.0, 1.0, 2.0)  # m
_SEC35_LOOK_AT = (-0.25, 0.5, 0.0)  # m
_SEC35_IMAGE = (640, 640)  # px
_SEC35_FOCAL_PX = 750.0  # 6 mm focal length / 8 um pixel pitch
_SEC35_X_RANGE = (-0.6, 0.1)  # m
_SEC35_Y_RANGE = (-0.1, 1.1)  # m
_SEC35_YAW_RANGE = (-45.0, 90.0)  # deg
_SEC35_START = (-0.5, 1.0, 45.0)  # m, m, deg
_SEC35_TARGET = (0.0, 0.0, 0.0)  # m, m, deg
_CONDITION_LABELS = ("9-11", "26", "29", "30", "45", "46")


# --------------------------------------------------------------------------------------------
# check-gains
# --------------------------------------------------------------------------------------------


def _add_check_gains(subparsers) -> None:
    p = subparsers.add_parser(
        "check-gains",
        help="check control gains against the stability conditions for a camera and workspace",
        description=(
            "Estimate the bounds (9)-(12) of the image-to-world distortion factors T_rho, "
            "T_alpha, T_phi, T_0 for a pinhole camera and a workspace of object poses (dense "
            "seeded sampling, and/or along a simulated closed-loop run from --start), then "
            "check conditions (9)-(11), (26), (29), (30), (45), (46) and print A (28), P (31), "
            "the eigenvalues (48) and every condition's margin (lhs - rhs, positive = "
            "satisfied). Defaults reproduce the paper's Sec. 3.5 scenario. Uses the ground-"
            "truth camera: an analysis tool, not part of the uncalibrated controller."
        ),
        epilog=(
            "Exit status: 0 if all counted conditions hold, 1 if some fail (listed), 2 on "
            "invalid input. Note: (30) can never hold (lambda_max(P) >= p22 of (31) gives "
            "4 k_rho T_rho lambda_max(P) > 2); use --ignore 30 to judge the other conditions."
        ),
        formatter_class=_DefaultsFormatter,
    )
    g = p.add_argument_group("gains (eqs. 24-25)")
    g.add_argument("--k-rho", type=float, default=_SEC35_GAINS[0], help="k_rho (1/s)")
    g.add_argument("--k-alpha", type=float, default=_SEC35_GAINS[1], help="k_alpha (1/s)")
    g.add_argument("--k-phi", type=float, default=_SEC35_GAINS[2], help="k_phi (1/s)")

    c = p.add_argument_group("camera (Drake convention: +z forward, +x right, +y down)")
    c.add_argument("--camera-position", type=float, nargs=3, metavar=("X", "Y", "Z"),
                   default=_SEC35_CAMERA_POSITION, help="optical centre in the world (m)")
    c.add_argument("--look-at", type=float, nargs=3, metavar=("X", "Y", "Z"),
                   default=_SEC35_LOOK_AT, help="point on the optical axis (m)")
    c.add_argument("--roll", type=float, default=0.0, help="roll about the optical axis (deg)")
    c.add_argument("--width", type=int, default=_SEC35_IMAGE[0], help="image width (px)")
    c.add_argument("--height", type=int, default=_SEC35_IMAGE[1], help="image height (px)")
    c.add_argument("--fx", type=float, default=_SEC35_FOCAL_PX, help="focal length x (px)")
    c.add_argument("--fy", type=float, default=None,
                   help="focal length y (px) (default: --fx)")
    c.add_argument("--cx", type=float, default=None,
                   help="principal point u (px) (default: width/2 - 0.5)")
    c.add_argument("--cy", type=float, default=None,
                   help="principal point v (px) (default: height/2 - 0.5)")

    w = p.add_argument_group("workspace and task")
    w.add_argument("--x-range", type=float, nargs=2, metavar=("MIN", "MAX"),
                   default=_SEC35_X_RANGE, help="object centre x range (m)")
    w.add_argument("--y-range", type=float, nargs=2, metavar=("MIN", "MAX"),
                   default=_SEC35_Y_RANGE, help="object centre y range (m)")
    w.add_argument("--yaw-range", type=float, nargs=2, metavar=("MIN", "MAX"),
                   default=_SEC35_YAW_RANGE, help="object yaw range (deg)")
    w.add_argument("--target", type=float, nargs=3, metavar=("X", "Y", "YAW"),
                   default=_SEC35_TARGET, help="target pose (m, m, deg)")
    w.add_argument("--start", type=float, nargs=3, metavar=("X", "Y", "YAW"),
                   default=_SEC35_START,
                   help="start pose of the closed-loop run and of rho_bar_+ in (45) (m, m, deg)")
    w.add_argument("--mode", choices=("run", "workspace", "both"), default="both",
                   help="bounds along the run from --start, over the workspace box, or both")

    a = p.add_argument_group("analysis choices (see pushviz_drake.core.stability_bounds)")
    a.add_argument("--samples", type=int, default=20000, help="workspace samples")
    a.add_argument("--seed", type=int, default=0, help="sampling seed")
    a.add_argument("--length-unit", type=float, default=1e-3,
                   help="metres per world length unit; v [px/s] is applied as unit/s "
                   "(paper: mm)")
    a.add_argument("--phi-split", choices=("paper", "offset"), default="paper",
                   help="phi_bar = T_0 rho + T_phi phi as in (22)-(23), or the well-posed "
                   "offset split")
    a.add_argument("--phi-0", type=float, default=1.0, help="threshold phi_0 of (22)-(23) (deg)")
    a.add_argument("--phi-bar-0", type=float, default=1.0,
                   help="threshold phi_bar_0 of (22)-(23) (deg)")
    a.add_argument("--epsilon-alpha", type=float, default=5.0, help="epsilon_alpha of (45) (deg)")
    a.add_argument("--push-radius", type=float, default=0.2,
                   help="r of (43)-(45): distance from G to a pushing point (m)")
    a.add_argument("--rho-bar-plus", type=float, default=None,
                   help="rho_bar_+ of (45) (px) (default: the image distance of --start)")
    a.add_argument("--ignore", nargs="+", default=(), metavar="COND",
                   choices=_CONDITION_LABELS,
                   help="conditions not counted for the exit status (still printed), any of "
                   f"{', '.join(_CONDITION_LABELS)}; e.g. --ignore 30 45")
    p.set_defaults(func=_cmd_check_gains)


def _is_sec35_default(args: argparse.Namespace) -> bool:
    """Whether gains, camera, start, target and length unit are the built-in Sec. 3.5 ones."""
    return (
        (args.k_rho, args.k_alpha, args.k_phi) == _SEC35_GAINS
        and tuple(args.camera_position) == _SEC35_CAMERA_POSITION
        and tuple(args.look_at) == _SEC35_LOOK_AT
        and args.roll == 0.0
        and (args.width, args.height) == _SEC35_IMAGE
        and args.fx == _SEC35_FOCAL_PX
        and args.fy in (None, _SEC35_FOCAL_PX)
        and args.cx is None and args.cy is None
        and tuple(args.start) == _SEC35_START
        and tuple(args.target) == _SEC35_TARGET
        and args.length_unit == 1e-3
    )


def _cmd_check_gains(args: argparse.Namespace) -> int:
    """``pushviz check-gains``: print the StabilityReport(s); exit 0 / 1 / 2."""
    import numpy as np  # noqa: PLC0415

    from pushviz_drake.core.camera_model import (  # noqa: PLC0415
        PinholeCamera,
        plane_to_image_homography,
    )
    from pushviz_drake.core.control_law import Gains  # noqa: PLC0415
    from pushviz_drake.core.paper_sec35 import PAPER_SEC35_REFERENCE  # noqa: PLC0415
    from pushviz_drake.core.stability_analysis import (  # noqa: PLC0415
        analyze_run,
        analyze_workspace,
    )
    from pushviz_drake.core.stability_bounds import (  # noqa: PLC0415
        AnalysisSettings,
        PlanarPose,
        Workspace,
        check_in_front,
    )
    from pushviz_drake.evaluation.stability_report import (  # noqa: PLC0415
        format_stability_report,
    )

    try:
        gains = Gains(k_rho=args.k_rho, k_alpha=args.k_alpha, k_phi=args.k_phi)
        camera = PinholeCamera.from_look_at(
            position=args.camera_position, look_at=args.look_at, roll=math.radians(args.roll),
            width=args.width, height=args.height, fx=args.fx, fy=args.fy, cx=args.cx,
            cy=args.cy,
        )
        H = plane_to_image_homography(camera)
        target = PlanarPose(args.target[0], args.target[1], math.radians(args.target[2]))
        start = PlanarPose(args.start[0], args.start[1], math.radians(args.start[2]))
        workspace = Workspace(
            x_range=tuple(args.x_range), y_range=tuple(args.y_range),
            yaw_range=tuple(math.radians(v) for v in args.yaw_range), target=target,
            start=start,
        )
        settings = AnalysisSettings(
            length_unit=args.length_unit, phi_split=args.phi_split,
            phi_0=math.radians(args.phi_0), phi_bar_0=math.radians(args.phi_bar_0),
            epsilon_alpha=math.radians(args.epsilon_alpha), push_radius=args.push_radius,
            rho_bar_plus=args.rho_bar_plus, num_samples=args.samples, seed=args.seed,
        )
        check_in_front(H, np.array([[target.x, target.y], [start.x, start.y]]))
    except ValueError as exc:
        return _error(str(exc))

    corners = np.array(
        [[x, y, 0.0] for x in workspace.x_range for y in workspace.y_range]
        + [[target.x, target.y, 0.0], [start.x, start.y, 0.0]]
    )
    if not np.all(camera.in_view(corners)):
        print(f"{PROG}: warning: part of the workspace, start or target is outside the "
              f"{camera.width} x {camera.height} image", file=sys.stderr)

    reference = PAPER_SEC35_REFERENCE if _is_sec35_default(args) else None
    reports = []
    try:
        if args.mode in ("run", "both"):
            report, _ = analyze_run(H, start, target, gains, settings, reference=reference)
            reports.append(("run", report))
        if args.mode in ("workspace", "both"):
            reports.append(("workspace", analyze_workspace(H, workspace, gains, settings)))
    except ValueError as exc:
        return _error(str(exc))

    print(f"camera: {camera.width} x {camera.height} px, fx = {camera.fx:g}, fy = "
          f"{camera.fy:g}, (cx, cy) = ({camera.cx:g}, {camera.cy:g}) px, at "
          f"{tuple(float(v) for v in camera.p_WC)} m looking at {tuple(args.look_at)} m, "
          f"roll {args.roll:g} deg")
    for _, report in reports:
        print()
        print(format_stability_report(report))
    ignored = {f"({label})" for label in args.ignore}
    failing = [
        f"{name}: {', '.join(f for f in report.failed if f not in ignored)}"
        for name, report in reports
        if any(f not in ignored for f in report.failed)
    ]
    print()
    if ignored:
        print(f"not counted for the exit status: {', '.join(sorted(ignored))}")
    if failing:
        print("FAIL: conditions not satisfied -- " + "; ".join(failing))
        return 1
    print("OK: all counted conditions hold")
    return 0


# --------------------------------------------------------------------------------------------
# run, demo
# --------------------------------------------------------------------------------------------


def _add_run(subparsers) -> None:
    p = subparsers.add_parser(
        "run",
        help="simulate one scenario file",
        description=(
            "Simulate SCENARIO.yaml headless (the camera's images drive the controller; ground "
            "truth only scores the run) and write the requested outputs. Exit status 0 when the "
            "run meets the scenario's success tolerances, 1 when it does not, 2 on bad input."
        ),
        epilog=(
            "Bad input (a malformed or invalid scenario, a layout the camera cannot see, a "
            "target image without the object, an unwritable output path, gains failing the "
            "stability conditions with --strict-gains) is one line 'pushviz: error: FIELD: "
            "problem' on stderr, exit status 2, and no output file. Outputs are written to "
            "temporary names and renamed into place only when all of them are complete. "
            "Before simulating, the gains are checked against (9)-(11), (26), (29), (45), (46) "
            "along the closed-loop run from the initial to the target pose; failing conditions "
            "are a warning (see pushviz_drake.evaluation.gain_check)."
        ),
        formatter_class=_DefaultsFormatter,
    )
    p.add_argument("scenario", metavar="SCENARIO.yaml", help="scenario file")
    _add_output_options(p)
    p.add_argument("--video", metavar="FILE.mp4",
                   help="write the camera's frames as the controller read them (rendered mode): "
                   ".mp4 (mp4v, lossy) or .mkv/.avi (FFV1, lossless), and their times in "
                   "FILE.csv")
    p.add_argument("--frames", metavar="DIR",
                   help="write the same frames as numbered PNGs (lossless) and DIR/frames.csv "
                   "(DIR must not exist or be empty)")
    p.add_argument("--strict-gains", action="store_true",
                   help="make gains that fail the stability conditions an error (as the "
                   "scenario's controller.strict_gains: true); default: a warning")
    p.set_defaults(func=_cmd_run)


def _add_output_options(p) -> None:
    p.add_argument("--html", metavar="REPLAY.html", help="write a self-contained Meshcat replay")
    p.add_argument("--plot", metavar="FIG.png", help="write a figure like the paper's Figs. 12-14")
    p.add_argument("--json", metavar="RESULT.json", help="write the result metrics as JSON")
    p.add_argument("--meshcat", action="store_true",
                   help="serve a live Meshcat view and print its URL")
    p.add_argument("--quiet", action="store_true", help="no progress line")


def _add_demo(subparsers) -> None:
    p = subparsers.add_parser(
        "demo",
        help="run the paper's first Khepera experiment (Fig. 12) or its dual-arm experiment "
        "(Figs. 15-16) and write its outputs",
        description=(
            "Run examples/khepera_fig12.yaml (two Khepera-like robots) or, with dual_arm, "
            "examples/dual_arm_fig15.yaml (two 7-DOF arms pushing with finger tips), one "
            "uncalibrated camera, rendered images, and write replay.html, figure.png and "
            "result.json into OUT."
        ),
        formatter_class=_DefaultsFormatter,
    )
    p.add_argument("which", nargs="?", default="khepera", choices=tuple(DEMOS),
                   help="which robot setup")
    p.add_argument("--out", default="pushviz-out/demo", help="output folder")
    p.add_argument("--meshcat", action="store_true",
                   help="serve a live Meshcat view and print its URL")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=_cmd_demo)


#: Demo name -> scenario file in examples/.
DEMOS = {"khepera": "khepera_fig12.yaml", "dual_arm": "dual_arm_fig15.yaml"}


def examples_dir():
    """The project's examples/ folder (next to the package in a source checkout)."""
    from pathlib import Path  # noqa: PLC0415

    return Path(__file__).resolve().parents[1] / "examples"


def _cmd_demo(args) -> int:
    from pathlib import Path  # noqa: PLC0415

    scenario = examples_dir() / DEMOS[args.which]
    if not scenario.is_file():
        return _error(f"{scenario}: demo scenario not found (run from a source checkout)")
    out = Path(args.out)
    args.scenario = str(scenario)
    args.html = str(out / "replay.html")
    args.plot = str(out / "figure.png")
    args.json = str(out / "result.json")
    status = _cmd_run(args)
    if status in (0, 1):
        print(f"demo outputs in {out.resolve()}/: replay.html, figure.png, result.json")
    return status


def _new_meshcat():
    """A Meshcat server, without Drake's "listening" log line on stderr (``--meshcat`` prints
    the URL on stdout), so that an input error found later is still the only stderr line."""
    import logging  # noqa: PLC0415

    from pydrake.geometry import Meshcat  # noqa: PLC0415

    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        return Meshcat()
    finally:
        logger.setLevel(level)


def _cmd_run(args) -> int:
    """``pushviz run``: load and check everything, simulate, write the outputs atomically.

    Exit status 0 / 1 (the run's success), 2 on bad input: one line on stderr and no output
    file (see :class:`~pushviz_drake.outputs.OutputFiles`).
    """
    from pathlib import Path  # noqa: PLC0415

    from pushviz_drake.outputs import OutputFiles, OutputPathError  # noqa: PLC0415
    from pushviz_drake.scenario import ScenarioError  # noqa: PLC0415
    from pushviz_drake.scenario_io import load_scenario  # noqa: PLC0415
    from pushviz_drake.viz.video import VIDEO_CODECS, times_path  # noqa: PLC0415

    video, frames = getattr(args, "video", None), getattr(args, "frames", None)
    requested = {"--html": args.html, "--plot": args.plot, "--json": args.json,
                 "--video": video, "--frames": frames}
    if video:
        if Path(video).suffix.lower() not in VIDEO_CODECS:
            return _error(f"--video: {video} must end in .mp4 (mp4v, lossy) or .mkv/.avi "
                          "(FFV1, lossless)")
        requested["--video (frame times)"] = str(times_path(video))
    try:
        scenario = load_scenario(args.scenario)
        outputs = OutputFiles(requested, folders=("--frames",))
    except (ScenarioError, OutputPathError) as e:
        return _error(str(e))
    if scenario.mode == "kinematic" and (args.meshcat or args.html):
        return _error("--meshcat/--html: kinematic mode has no plant to show (use --plot)")
    if (video or frames) and scenario.mode != "rendered":
        return _error(f"--video/--frames: {scenario.mode} mode renders no camera images (the "
                      "scenario's mode must be rendered)")
    from pushviz_drake.evaluation.gain_check import check_scenario_gains  # noqa: PLC0415

    gain_check = check_scenario_gains(scenario)
    if not gain_check.ok and (getattr(args, "strict_gains", False)
                              or scenario.controller.strict_gains):
        source = "--strict-gains" if getattr(args, "strict_gains", False) else \
            "controller.strict_gains"
        return _error(f"controller.k_rho/k_alpha/k_phi ({source}): {gain_check.summary()}")

    def before_simulation():  # once every input check has passed
        if not gain_check.ok:
            print(f"{PROG}: warning: {gain_check.summary()}", file=sys.stderr, flush=True)
        if not args.quiet:
            print(f"running {scenario.name} ({scenario.robots}, {scenario.mode} mode, up to "
                  f"{scenario.duration:g} s simulated)", file=sys.stderr, flush=True)

    meshcat = None
    if args.meshcat or args.html:
        meshcat = _new_meshcat()
        if args.meshcat:
            print(f"Meshcat: {meshcat.web_url()}", flush=True)
    try:
        return _simulate_and_write(args, scenario, outputs, meshcat, before_simulation)
    finally:
        outputs.discard()


def _simulate_and_write(args, scenario, outputs, meshcat, before_simulation) -> int:
    import json  # noqa: PLC0415

    from pushviz_drake.perception.images import TargetImageError  # noqa: PLC0415
    from pushviz_drake.run import run_scenario  # noqa: PLC0415
    from pushviz_drake.viz.video import FramesWriter, VideoWriter  # noqa: PLC0415

    sinks = []  # --video and --frames, streamed to their temporary paths
    if outputs.requested("--video"):
        sinks.append(VideoWriter(outputs.temp("--video"), fps=scenario.camera.rate_hz,
                                 times_file=outputs.temp("--video (frame times)")))
    if outputs.requested("--frames"):
        sinks.append(FramesWriter(outputs.temp("--frames")))

    def on_frame(t, rgb):
        for sink in sinks:
            sink.write(t, rgb)

    try:
        result = run_scenario(scenario, meshcat=meshcat, record=bool(args.html),
                              progress=not args.quiet, before_simulation=before_simulation,
                              on_frame=on_frame if sinks else None)
    except (TargetImageError, ValueError) as e:  # ScenarioError is a ValueError
        return _error(str(e))
    finally:
        for sink in sinks:
            sink.close()
    m, why = result.metrics, f" ({result.stop_reason})" if result.stop_reason else ""
    converged = "-" if m["converged_time_s"] is None else f"{m['converged_time_s']:.1f}"
    if result.termination == "infeasible":  # (the robots did not move)
        print(f"{PROG}: {scenario.name}: {result.selection_message}", file=sys.stderr)
    print(
        f"{scenario.name}: {'SUCCESS' if m['success'] else 'FAILURE'}  position error "
        f"{100 * m['final_position_error_m']:.2f} cm, yaw error {m['final_yaw_error_deg']:.2f}"
        f" deg, {result.termination}{why}, converged at {converged} s, "
        f"{m['sim_time_s']:.1f} s simulated in {m['wall_time_s']:.1f} s"
    )
    try:
        if meshcat is not None:
            from pushviz_drake.viz.meshcat import add_traces, write_replay_html  # noqa: PLC0415

            add_traces(meshcat, result)
            if args.html:
                write_replay_html(meshcat, outputs.temp("--html"))
        if args.plot:
            from pushviz_drake.station import initial_image  # noqa: PLC0415
            from pushviz_drake.viz.plots import plot_run  # noqa: PLC0415

            plot_run(result, outputs.temp("--plot"), footprint=result.footprint,
                     initial_image=initial_image(scenario))
        if args.json:
            outputs.temp("--json").write_text(json.dumps(m, indent=2) + "\n", encoding="utf-8")
        written = outputs.commit()
    except OSError as e:
        return _error(f"writing the outputs: {' '.join(str(e).split())}")
    for path in written:
        print(f"wrote {path}")
    if args.meshcat:
        input("Meshcat is still serving; press Enter to quit. ")
    return 0 if m["success"] else 1


def _add_bench(subparsers) -> None:
    p = subparsers.add_parser(
        "bench",
        help="run a suite of scenarios in parallel and summarise success and errors",
        description=(
            "Run every scenario of SUITE.yaml (a list of scenario files or a seeded generator, "
            "see pushviz_drake.evaluation.suite) in parallel workers. Each finished scenario "
            "leaves OUT/results/NAME.json at once; Ctrl-C keeps them, and running again with "
            "the same --out resumes. At the end: OUT/results.csv, OUT/results.json and "
            "OUT/summary.png. Exit status 0 when every scenario succeeded, 1 when some did "
            "not, 2 on bad input, 130 when interrupted."
        ),
        formatter_class=_DefaultsFormatter,
    )
    p.add_argument("suite", metavar="SUITE.yaml", help="suite file")
    p.add_argument("--jobs", type=int, default=2, help="parallel workers")
    p.add_argument("--mode", choices=("rendered", "projected", "kinematic"), default=None,
                   help="run every scenario in this mode (default: each scenario's own)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="set a field in every scenario, e.g. controller.planner=auto")
    p.add_argument("--out", default=None, help="output folder (default: pushviz-out/SUITE)")
    p.add_argument("--executor", choices=("process", "ray"), default="process",
                   help="local worker processes, or Ray tasks")
    p.add_argument("--ray-address", default=None,
                   help="Ray cluster address (default: start a local Ray instance)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_bench)


def _cmd_bench(args) -> int:
    import signal  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    from pushviz_drake.evaluation.batch import run_batch, summarize  # noqa: PLC0415
    from pushviz_drake.evaluation.suite import load_suite  # noqa: PLC0415
    from pushviz_drake.scenario import ScenarioError  # noqa: PLC0415
    from pushviz_drake.scenario_io import apply_overrides  # noqa: PLC0415

    try:
        name, scenarios = load_suite(args.suite)
        scenarios = [apply_overrides(s, args.set) for s in scenarios]
        out = Path(args.out or f"pushviz-out/{name}")
        if not args.quiet:
            print(f"suite {name}: {len(scenarios)} scenarios, {args.jobs} "
                  f"{'Ray task slots' if args.executor == 'ray' else 'workers'}, output in "
                  f"{out}", file=sys.stderr, flush=True)
        # SIGTERM (a scheduler or kill) ends the batch as Ctrl-C does: results are kept.
        previous = signal.signal(signal.SIGTERM, raise_interrupt)
        try:
            report = run_batch(scenarios, out, jobs=args.jobs, mode=args.mode,
                               executor=args.executor, ray_address=args.ray_address,
                               progress=not args.quiet)
        finally:
            signal.signal(signal.SIGTERM, previous)
    except ScenarioError as e:
        return _error(str(e))
    s = summarize(report.records)
    print(
        f"{name}: {s['successes']}/{s['scenarios']} succeeded "
        f"({100 * s['success_rate']:.1f} %), {s['could_not_run']} could not run; median "
        f"final error {100 * s['median_position_error_m']:.2f} cm, "
        f"{s['median_yaw_error_deg']:.2f} deg; median path / Dubins "
        f"{s['median_path_ratio']:.2f}; {report.ran} run now, {report.skipped} resumed, "
        f"{report.wall_time:.0f} s"
    )
    print(f"wrote {out / 'results.csv'}, {out / 'results.json'}, {out / 'summary.png'}")
    if report.interrupted:
        print(f"interrupted: {len(report.records)} of {len(scenarios)} results kept; run "
              "the same command again to resume", file=sys.stderr)
        return 130
    return 0 if s["successes"] == s["scenarios"] else 1


# --------------------------------------------------------------------------------------------
# Entry point
# --------------------------------------------------------------------------------------------


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description=(
            "Parking objects by pushing using uncalibrated visual servoing, in Drake: tools "
            "around the paper's control scheme."
        ),
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    _add_check_gains(subparsers)
    _add_run(subparsers)
    _add_demo(subparsers)
    _add_bench(subparsers)
    add_snapshot(subparsers)
    add_servo(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``pushviz`` with ``argv`` (default: sys.argv[1:]) and return the exit status."""
    parser = _build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or an argparse usage error (2)
        return int(exc.code) if isinstance(exc.code, int) else 2
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
