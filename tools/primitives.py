"""The planner's primitives measured in the plant (projected mode: contact physics, exact image
points): how tight a one-face push turns the object, and how still G stays in a turn in place.

    python tools/primitives.py [--jobs 2] [--markdown FILE]

- **One face** (``planner: paper``): tasks whose single leg turns as hard as the law's limit
  (43)-(44) lets it, the sliding radius D / mu. The turning radius of G is measured along the
  path as arc length over heading change in windows of ``WINDOW_M`` of arc while pushing; the
  table gives the smallest and the 10th percentile, beside D / mu and the radius the planner
  plans with (``controller.turn_radius_factor`` times D / mu).
- **Turn in place** (``planner: auto``): tasks whose plan turns the object on the spot. Per
  turn: the angle turned, how far G moved from where the turn began (the largest distance
  while the turn leg lasted), that over the angle (the turn's effective radius, m/rad), and
  the time the robots spent pushing it and its mean rate.

Prints markdown tables (and writes them to ``--markdown``).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pushviz_drake.core.angles import wrap_angle  # noqa: E402
from pushviz_drake.core.approach import Phase  # noqa: E402

#: Arc (m of G's path) over which one turning radius is measured.
WINDOW_M = 0.1
#: (name, start, target) of the one-face tasks: the paper's three Khepera tasks (Figs. 12-14),
#: whose law turns at its limit at first.
ONE_FACE = (
    ("fig12", (-0.35, 0.2, 110.0), (0.3, 0.1, 90.0)),
    ("fig13", (-0.33, 0.04, 67.0), (0.3, 0.1, 90.0)),
    ("fig14", (-0.24, 0.10, 119.0), (0.3, 0.1, 90.0)),
)
#: (name, start, target) of the turn-in-place tasks (each plan turns at or near the start).
TURNS = (
    ("half turn", (0.0, 0.0, 0.0), (0.0, 0.0, 180.0)),
    ("side 90", (0.0, 0.15, 0.0), (0.0, -0.1, 90.0)),
)


def _scenario(planner: str, start, target, duration: float):
    from pushviz_drake.scenario import Pose2d  # noqa: PLC0415
    from pushviz_drake.scenario_io import load_scenario  # noqa: PLC0415

    s = load_scenario(ROOT / "examples" / "khepera_fig12.yaml")
    s.mode, s.duration = "projected", duration
    s.controller.planner = planner
    s.object.initial_pose, s.object.target_pose = Pose2d(*start), Pose2d(*target)
    return s


def turning_radii(poses: np.ndarray, window: float = WINDOW_M) -> np.ndarray:
    """Radii (m) of G's path (N, 3 poses): for each sample, the arc to the first sample
    ``window`` further on over the heading change there (inf when it does not turn)."""
    steps = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    ends = np.searchsorted(arc, arc + window)
    valid = ends < len(arc)
    i, j = np.flatnonzero(valid), ends[valid]
    turned = np.abs(wrap_angle(poses[j, 2] - poses[i, 2]))
    return np.where(turned > 1e-9, (arc[j] - arc[i]) / np.maximum(turned, 1e-12), np.inf)


def _one_face(case):
    from pushviz_drake.run import run_scenario  # noqa: PLC0415

    name, start, target = case
    s = _scenario("paper", start, target, 120.0)
    r = run_scenario(s)
    pushing = r.column("phase") == Phase.PUSH
    radii = turning_radii(r.object_poses[pushing])
    selection = r.selection
    return dict(name=name, success=bool(r.metrics["success"]),
                sliding=float(selection.sliding_radius),
                planned=float(selection.sliding_radius * s.controller.turn_radius_factor),
                smallest=float(np.min(radii)) if len(radii) else math.nan,
                p10=float(np.percentile(radii, 10)) if len(radii) else math.nan)


def _turns(case):
    from pushviz_drake.run import run_scenario  # noqa: PLC0415

    name, start, target = case
    r = run_scenario(_scenario("auto", start, target, 300.0))
    records = r.manoeuvre.legs if r.manoeuvre is not None else ()
    rows = []
    for k, record in enumerate(records):
        if not record.turn:
            continue
        end = records[k + 1].start_time if k + 1 < len(records) else r.times[-1]
        during = (r.times >= record.start_time) & (r.times < end)
        poses = r.object_poses[during]
        angle = abs(float(wrap_angle(poses[-1, 2] - poses[0, 2])))
        drift = float(np.max(np.hypot(*(poses[:, :2] - poses[0, :2]).T)))
        pushing = float(np.sum(r.column("phase")[during] == Phase.PUSH)) / r.scenario.camera.rate_hz
        rows.append(dict(name=name, success=bool(r.metrics["success"]),
                         angle=math.degrees(angle), drift=drift,
                         per_rad=drift / angle if angle > 1e-6 else math.nan,
                         pushing=pushing,
                         rate=math.degrees(angle) / pushing if pushing > 0 else math.nan))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--markdown", type=Path)
    args = parser.parse_args(argv)
    with concurrent.futures.ProcessPoolExecutor(args.jobs) as pool:
        faces = list(pool.map(_one_face, ONE_FACE))
        turns = [row for rows in pool.map(_turns, TURNS) for row in rows]
    lines = ["| one-face task | parked | D/mu (m) | planned (m) | smallest (m) | 10th pct (m) |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {f['name']} | {'yes' if f['success'] else 'no'} | {f['sliding']:.3f} | "
              f"{f['planned']:.3f} | {f['smallest']:.3f} | {f['p10']:.3f} |" for f in faces]
    lines += ["", "| turn-in-place task | parked | turned (deg) | G drift (mm) | drift/angle "
              "(mm/rad) | pushing (s) | rate (deg/s) |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {t['name']} | {'yes' if t['success'] else 'no'} | {t['angle']:.1f} | "
              f"{1000 * t['drift']:.1f} | {1000 * t['per_rad']:.1f} | {t['pushing']:.1f} | "
              f"{t['rate']:.1f} |" for t in turns]
    text = "\n".join(lines)
    print(text)
    if args.markdown:
        args.markdown.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
