"""The projected mode's speed levers, one at a time, on the Fig. 12 run.

    python tools/speed_levers.py [--baseline DIR] [--repeats 3] [--markdown FILE]

Runs ``examples/khepera_fig12.yaml`` in projected mode, each run in a fresh process, for a
ladder of settings, each row adding one lever to the row before it:

1. ``baseline``: the code in ``--baseline DIR`` (a checkout of the code before the speed-ups,
   e.g. ``git worktree add /tmp/before COMMIT``) with the plant settings it had then (10 ms
   steps, 8 mm pusher meshes, sampled output ports); left out without ``--baseline``;
2. ``python``: this checkout's code with those same plant settings (the vectorised feature
   source and projected camera, the shared corner values);
3. ``unsampled``: the plant's output ports computed on demand instead of sampled at every
   step (``use_sampled_output_ports: false``);
4. ``mesh 16 mm``: the pushers' rigid surface meshes at a 16 mm resolution hint (a
   candidate, not the default: see docs/convergence.md);
5. ``step 20 ms``: 20 ms plant steps on top of that (a candidate, not the default).

The rounds go through the rows in turn ``--repeats`` times, so a slow spell of a shared
machine falls on every row alike; each row's figure is the median CPU time of its runs
(``time.process_time`` from the scenario to the result: build, simulation and metrics). It
prints, per row, the CPU time, the ratio to the row before and to the first row, the real-time
factor over CPU time, and the final object pose's difference from the first row.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "examples" / "khepera_fig12.yaml"
PYTHON = sys.executable

#: (name, code: "baseline" or "this", time step s, pusher hint m, sampled output ports)
LADDER = (
    ("baseline", "baseline", 0.01, 0.008, True),
    ("python", "this", 0.01, 0.008, True),
    ("unsampled", "this", 0.01, 0.008, False),
    ("mesh 16 mm", "this", 0.01, 0.016, False),
    ("step 20 ms", "this", 0.02, 0.016, False),
)

_RUN = """
import json, math, sys, time
from pushviz_drake.run import run_scenario
from pushviz_drake.scenario_io import load_scenario
from pushviz_drake.scene import contact
path, step, hint, sampled = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
contact.PUSHER_RESOLUTION_HINT = hint
s = load_scenario(path)
s.mode = "projected"
s.controller.planner = "paper"
s.plant.time_step = step
s.plant.use_sampled_output_ports = sampled == "1"
cpu = time.process_time()
r = run_scenario(s)
cpu = time.process_time() - cpu
x, y, yaw = (float(v) for v in r.object_poses[-1])
print(json.dumps(dict(cpu=cpu, sim=float(r.sim_time), success=bool(r.metrics["success"]),
                      pose=[x, y, math.degrees(yaw)])))
"""


def run_once(code_dir: Path, step: float, hint: float, sampled: bool) -> dict:
    """One Fig. 12 projected run in a fresh process with ``code_dir`` on the path."""
    env = dict(os.environ, PYTHONPATH=str(code_dir))
    out = subprocess.run(
        [PYTHON, "-c", _RUN, str(SCENARIO), repr(step), repr(hint), "1" if sampled else "0"],
        env=env, cwd=code_dir, capture_output=True, text=True, check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", type=Path, help="a checkout of the code before")
    parser.add_argument("--repeats", type=int, default=3, help="rounds over the ladder")
    parser.add_argument("--markdown", type=Path, help="also write the table to this file")
    args = parser.parse_args(argv)
    rows = [row for row in LADDER if row[1] == "this" or args.baseline is not None]
    runs: dict[str, list[dict]] = {row[0]: [] for row in rows}
    for k in range(args.repeats):
        for name, code, step, hint, sampled in rows:
            code_dir = args.baseline if code == "baseline" else ROOT
            record = run_once(code_dir.resolve(), step, hint, sampled)
            runs[name].append(record)
            print(f"  round {k + 1}/{args.repeats} {name:<12} {record['cpu']:6.2f} s CPU",
                  file=sys.stderr, flush=True)
    lines = [
        "| lever (added to the row above) | CPU (s) | vs row above | vs first row | "
        "real time / CPU | final position vs first row (mm) | yaw (deg) | parked |",
        "|---|---|---|---|---|---|---|---|",
    ]
    first = previous = None
    for name, *_ in rows:
        cpu = statistics.median(r["cpu"] for r in runs[name])
        record = runs[name][0]
        if first is None:
            first = (cpu, record)
        dp = 1000.0 * math.dist(record["pose"][:2], first[1]["pose"][:2])
        dyaw = abs(record["pose"][2] - first[1]["pose"][2])
        step_ratio = "" if previous is None else f"{cpu / previous:.2f}"
        lines.append(
            f"| {name} | {cpu:.2f} | {step_ratio} | {cpu / first[0]:.2f} | "
            f"{record['sim'] / cpu:.1f} | {dp:.3f} | {dyaw:.4f} | "
            f"{'yes' if record['success'] else 'no'} |"
        )
        previous = cpu
    print("\n".join(lines))
    if args.markdown:
        args.markdown.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
