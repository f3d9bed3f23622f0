"""``pushviz snapshot SCENARIO.yaml -o FILE.png``: the scenario camera's rendered image (the
logic is :mod:`pushviz_drake.snapshot`)."""

from __future__ import annotations

import argparse

from pushviz_drake.cli_support import DefaultsFormatter, error


def add_snapshot(subparsers) -> None:
    p = subparsers.add_parser(
        "snapshot",
        help="write the scenario camera's rendered image (a target image) as a PNG",
        description=(
            "Render what SCENARIO.yaml's camera sees with the object at its target pose "
            "(default, without the robots: the target image the run renders itself, usable "
            "as object.target_image) or at its initial pose (with the robots at their starts "
            "by default) and write it as a lossless PNG. No image faults are applied."
        ),
        formatter_class=DefaultsFormatter,
    )
    p.add_argument("scenario", metavar="SCENARIO.yaml", help="scenario file")
    p.add_argument("--pose", choices=("target", "initial"), default="target",
                   help="the object's pose in the image")
    p.add_argument("--robots", action=argparse.BooleanOptionalAction, default=None,
                   help="show the robots at their start poses (default: only with "
                   "--pose initial)")
    p.add_argument("-o", "--output", metavar="FILE.png", required=True, help="the PNG to write")
    p.set_defaults(func=_cmd_snapshot)


def _cmd_snapshot(args) -> int:
    """``pushviz snapshot``: render, then write the PNG all or nothing; exit 0 or 2."""
    from pushviz_drake.outputs import OutputFiles, OutputPathError  # noqa: PLC0415
    from pushviz_drake.perception.images import TargetImageError  # noqa: PLC0415
    from pushviz_drake.scenario import ScenarioError  # noqa: PLC0415
    from pushviz_drake.scenario_io import load_scenario  # noqa: PLC0415
    from pushviz_drake.snapshot import snapshot, write_png  # noqa: PLC0415

    if not args.output.lower().endswith(".png"):
        return error(f"--output: {args.output} must end in .png (a lossless image)")
    try:
        scenario = load_scenario(args.scenario)
        outputs = OutputFiles({"--output": args.output})
        image = snapshot(scenario, pose=args.pose, robots=args.robots)
    except (ScenarioError, OutputPathError, TargetImageError) as e:
        return error(str(e))
    try:
        write_png(image, outputs.temp("--output"))
        (written,) = outputs.commit()
    except OSError as e:
        return error(f"--output: {' '.join(str(e).split())}")
    finally:
        outputs.discard()
    print(f"wrote {written} ({image.shape[1]} x {image.shape[0]} px, object at its "
          f"{args.pose} pose)")
    return 0
