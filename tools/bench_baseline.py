"""This checkout's Fig. 12 runs against an older checkout's, side by side in one run.

    python tools/bench_baseline.py DIR [--rounds 3]

``DIR``: a checkout of the older code (``git worktree add /tmp/base COMMIT``; the speed
issue's baseline is the code of the 2026-12-14 BENCHMARKS.md, commit 6a24786). The Fig. 12
scenario runs in projected and kinematic mode (the paper's single leg), each run in a fresh
process. The older and this checkout alternate for ``--rounds`` rounds, so a slow spell of a
shared machine falls on both. A kinematic process runs the scenario ``RUN_REPEATS`` times
and keeps the median. Each figure is the median over the rounds of simulated seconds per
wall second, and the factor is this checkout's over the older one's: a ratio measured on one
machine at one time, which holds between machines where the figures themselves do not.
``python tools/benchmark.py --baseline DIR`` adds the table to BENCHMARKS.md.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The speed issue's factors over the baseline (on a machine slower than the one its
#: BENCHMARKS.md names).
TARGETS = {"projected": 2.2, "kinematic": 3.5}
#: Runs of the Fig. 12 scenario per mode, in one process: a kinematic run takes milliseconds,
#: so its factor is the median of several (the first is also reported).
RUN_REPEATS = {"rendered": 1, "projected": 1, "kinematic": 21}

# The paper's single leg, each run's own wall time (scenario to result). Works with the older
# layout too (run_scenario in diagram.py, load_scenario in scenario.py).
_RUN_CHILD = """
import json, resource, statistics, sys
try:
    from pushviz_drake.run import run_scenario
    from pushviz_drake.scenario_io import load_scenario
except ImportError:
    from pushviz_drake.diagram import run_scenario
    from pushviz_drake.scenario import load_scenario
s = load_scenario(sys.argv[1]); s.mode = sys.argv[2]; s.controller.planner = "paper"
walls = []
for _ in range(int(sys.argv[3])):
    r = run_scenario(s)
    walls.append(r.metrics["wall_time_s"])
m = r.metrics
print(json.dumps(dict(sim=m["sim_time_s"], wall=statistics.median(walls), first=walls[0],
                      runs=len(walls), success=m["success"],
                      peak_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
                      final=[float(x) for x in r.object_poses[-1]])))
"""


def fig12_runs(mode: str, root: Path = ROOT) -> dict:
    """``RUN_REPEATS[mode]`` Fig. 12 runs of the checkout ``root`` in one fresh process:
    simulated and median wall time (s), the first run's, success, peak RSS (MB), the final
    object pose."""
    env = dict(os.environ, PYTHONPATH=str(root))
    out = subprocess.run(
        [sys.executable, "-c", _RUN_CHILD, str(root / "examples" / "khepera_fig12.yaml"), mode,
         str(RUN_REPEATS[mode])], cwd=root, env=env, check=True, capture_output=True,
        text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def compare(baseline: Path, rounds: int = 3) -> list[dict]:
    """Per mode: the baseline's and this checkout's real-time factors (medians over the
    rounds), their ratio and the distance (mm) between the two runs' final object positions."""
    rows = []
    for mode in ("projected", "kinematic"):
        pairs = []
        for k in range(rounds):
            print(f"{mode}: round {k + 1} of {rounds}, baseline then this checkout ...",
                  file=sys.stderr)
            pairs.append((fig12_runs(mode, baseline), fig12_runs(mode)))
        old = statistics.median(a["sim"] / a["wall"] for a, _ in pairs)
        new = statistics.median(b["sim"] / b["wall"] for _, b in pairs)
        a, b = pairs[-1]
        moved = 1e3 * float(sum((x - y) ** 2 for x, y in zip(a["final"][:2], b["final"][:2],
                                                               strict=True)) ** 0.5)
        rows.append(dict(mode=mode, baseline=old, this=new, factor=new / old,
                         target=TARGETS[mode], moved_mm=moved))
    return rows


def baseline_lines(rows: list[dict], baseline: Path) -> list[str]:
    """The Markdown table of :func:`compare`."""
    lines = [
        f"Fig. 12, the paper's single leg, this checkout against `{baseline}` (commit "
        f"{_commit(baseline)}), alternating in fresh processes; real-time factors are medians "
        "over the rounds.",
        "",
        "| mode | baseline real-time factor | this checkout | factor | target factor "
        "| final position apart (mm) |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        met = "met" if r["factor"] >= r["target"] else "not met"
        lines.append(f"| {r['mode']} | {r['baseline']:.1f} | {r['this']:.1f} "
                     f"| {r['factor']:.2f} | {r['target']} ({met}) | {r['moved_mm']:.3f} |")
    return lines


def _commit(root: Path) -> str:
    try:
        return subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                              check=True, capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("baseline", type=Path, help="a checkout of the older code")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args(argv)
    if not (args.baseline / "pushviz_drake").is_dir():
        parser.error(f"{args.baseline}: not a checkout of this project (no pushviz_drake/)")
    print("\n".join(baseline_lines(compare(args.baseline, args.rounds), args.baseline)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
