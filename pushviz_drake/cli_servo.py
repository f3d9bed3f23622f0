"""``pushviz servo SCENARIO.yaml --video ... --target ... --out DIR``: the controller half
alone on footage (the logic is :mod:`pushviz_drake.servo`)."""

from __future__ import annotations

from pushviz_drake.cli_support import DefaultsFormatter, error


def add_servo(subparsers) -> None:
    p = subparsers.add_parser(
        "servo", help="run the controller alone on camera footage (no plant, no ground truth)",
        description="Run the controller half on footage. SCENARIO.yaml gives the object's "
        "geometry, the robot kind and the controller settings. Writes OUT/servo.csv (per "
        "frame k at k / rate: features, rho_bar, alpha_bar, phi_bar, phase, the commands) and "
        "OUT/servo.mp4 (annotated). See docs/footage.md.", formatter_class=DefaultsFormatter)
    p.add_argument("scenario", metavar="SCENARIO.yaml", help="scenario file")
    p.add_argument("--video", required=True, metavar="FILE|FOLDER|DEVICE",
                   help="video file, folder of numbered PNGs, or camera device number")
    p.add_argument("--target", required=True, metavar="TARGET.png",
                   help="the object at its target pose, from the same camera")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--rate-hz", type=float, default=None,
                   help="frame rate (default: the video's own, else the scenario's camera)")
    p.add_argument("--max-frames", type=int, default=None, help="stop after this many frames")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=_cmd_servo)


def _cmd_servo(args) -> int:
    from pushviz_drake.servo import ServoInputError, servo_command  # noqa: PLC0415

    try:
        summary = servo_command(args.scenario, video=args.video, target=args.target,
                                out_dir=args.out, rate_hz=args.rate_hz,
                                max_frames=args.max_frames, progress=not args.quiet)
    except ServoInputError as e:
        return error(str(e))
    print(f"{summary.frames} frames at {summary.rate_hz:g} Hz; wrote "
          f"{', '.join(str(p) for p in summary.written)}")
    return 0
