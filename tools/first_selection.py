"""The first selection of every scenario in a suite, read against the simulation's poses: which
face the run starts by pushing, how far off the target's bearing that push goes, and where
its pushing points lie on the table.

    python tools/first_selection.py examples/suites/dual_arm_random_90_50.yaml [--first N]

Each scenario is simulated for its first camera frames only (projected mode), so that the
controller makes its first selection from the first image, as in a full run. The table
then uses what the controller never sees, the scenario's poses (world frame, metres): the
start yaw error, the pushed face's motion direction in the world and its angle from the
straight line to the target, and the pushing points P_L and P_R in the world. For the dual
arm this shows which draws start on a face whose pushing points lie beyond the arms'
reach (docs/evaluation.md, the 90 deg suite).

Prints a markdown table (and writes it to ``--markdown``).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pushviz_drake.core.angles import rotate, wrap_angle  # noqa: E402
from pushviz_drake.evaluation.suite import load_suite  # noqa: E402
from pushviz_drake.run import run_scenario  # noqa: E402

#: Simulated time (s) per scenario: enough for the first frames and the first selection.
FIRST_FRAMES_S = 0.2


def first_selection_row(scenario) -> dict:
    """The first selection of ``scenario`` (run in projected mode for ``FIRST_FRAMES_S``) and
    its geometry in the world."""
    run = run_scenario(dataclasses.replace(scenario, mode="projected", duration=FIRST_FRAMES_S))
    start, target = scenario.object.initial_pose, scenario.object.target_pose
    yaw = math.radians(start.yaw_deg)
    at = np.array([start.x, start.y])
    row = {"name": scenario.name,
           "yaw_error_deg": math.degrees(wrap_angle(math.radians(start.yaw_deg
                                                                 - target.yaw_deg))),
           "message": run.selection_message}
    selection = run.selection
    if selection is None:
        return row
    direction = rotate(selection.y_O, yaw)
    way = np.array([target.x, target.y]) - at
    cosine = float(direction @ way / max(np.linalg.norm(way), 1e-12))
    row.update(y_O=selection.y_O, direction=direction,
               off_bearing_deg=math.degrees(math.acos(np.clip(cosine, -1.0, 1.0))),
               points=[rotate(p, yaw) + at for p in (selection.push.P_L, selection.push.P_R)])
    return row


def table(rows) -> str:
    lines = ["| scenario | start yaw error (deg) | pushed direction, object frame | pushed "
             "direction, world | off the target's bearing (deg) | P_L, world (m) | P_R, "
             "world (m) | selector |",
             "|---|---|---|---|---|---|---|---|"]

    def vec(v):
        return f"({v[0]:.2f}, {v[1]:.2f})"

    for r in rows:
        if "y_O" not in r:
            lines.append(f"| {r['name']} | {r['yaw_error_deg']:.1f} | - | - | - | - | - | "
                         f"{r['message']} |")
            continue
        lines.append(f"| {r['name']} | {r['yaw_error_deg']:.1f} | {vec(r['y_O'])} | "
                     f"{vec(r['direction'])} | {r['off_bearing_deg']:.1f} | "
                     f"{vec(r['points'][0])} | {vec(r['points'][1])} | {r['message']} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("suite", help="suite file")
    parser.add_argument("--first", type=int, default=0, help="only the suite's first N")
    parser.add_argument("--markdown", type=Path, help="also write the table here")
    args = parser.parse_args(argv)
    _, scenarios = load_suite(args.suite)
    if args.first:
        scenarios = scenarios[: args.first]
    rows = []
    for k, scenario in enumerate(scenarios, 1):
        print(f"[{k}/{len(scenarios)}] {scenario.name}", file=sys.stderr, flush=True)
        rows.append(first_selection_row(scenario))
    text = table(rows)
    if args.markdown:
        args.markdown.write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
