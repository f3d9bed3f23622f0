"""Record and compare the kinematic runs of suites: a check that a change to the kinematic loop
keeps its answers.

    python tools/kinematic_compare.py record OUT.json [SUITE ...]
    python tools/kinematic_compare.py compare BEFORE.json AFTER.json [--tol-m 1e-6] [--tol-rad 1e-6]

``record`` runs every scenario of each suite (default: the random 200, the paper-like 20 and
the dual-arm random 50) in kinematic mode, in this process, and writes per scenario its
success, termination, frame count and final object pose (x, y m, yaw rad) to ``OUT.json``.
Run it once on the code before a change and once after. ``compare`` prints, per suite, how many
runs end bit for bit where they did, how many within the tolerances (position in m, yaw in rad)
and how many changed success, termination or frame count, and the largest differences; it
exits 1 when a run changed success or ended outside the tolerances.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SUITES = [
    ROOT / "examples" / "suites" / name
    for name in ("khepera_random_200.yaml", "khepera_paper_like_20.yaml", "dual_arm_random_50.yaml")
]


def record(suites: list[Path]) -> dict:
    """{suite name: [{name, success, termination, frames, pose or error}, ...]}."""
    from pushviz_drake.evaluation.suite import load_suite
    from pushviz_drake.run import run_scenario

    out = {}
    for path in suites:
        name, scenarios = load_suite(path)
        rows = []
        for scenario in scenarios:
            scenario.mode = "kinematic"
            scenario.controller.planner = "paper"
            try:
                result = run_scenario(scenario)
            except Exception as error:  # a run that cannot start is recorded as such
                rows.append(dict(name=scenario.name, error=f"{type(error).__name__}: {error}"))
                continue
            rows.append(dict(
                name=scenario.name,
                success=bool(result.metrics["success"]),
                termination=result.termination,
                frames=int(result.frames),
                pose=[float(q) for q in result.object_poses[-1]],
            ))
        out[name] = rows
    return out


def compare(before: dict, after: dict, tol_m: float, tol_rad: float) -> tuple[list[str], bool]:
    """Lines of the comparison and whether every run kept its success and ended within the
    tolerances."""
    lines = ["| suite | runs | bit for bit | within tolerance | success changed "
             "| termination or frames changed | max position diff (m) | max yaw diff (rad) |",
             "|---|---|---|---|---|---|---|---|"]
    ok = True
    for suite, rows in before.items():
        other = {r["name"]: r for r in after.get(suite, [])}
        same = within = success = steps = 0
        dp = dyaw = 0.0
        for r in rows:
            a = other.get(r["name"])
            if a is None or ("error" in r) != ("error" in a):
                ok = False
                success += 1
                continue
            if "error" in r:
                same += r["error"] == a["error"]
                within += 1
                continue
            d_pos = math.hypot(a["pose"][0] - r["pose"][0], a["pose"][1] - r["pose"][1])
            d_yaw = abs(math.remainder(a["pose"][2] - r["pose"][2], 2.0 * math.pi))
            dp, dyaw = max(dp, d_pos), max(dyaw, d_yaw)
            same += a["pose"] == r["pose"]
            within += d_pos <= tol_m and d_yaw <= tol_rad
            success += a["success"] != r["success"]
            steps += a["termination"] != r["termination"] or a["frames"] != r["frames"]
        ok = ok and success == 0 and within == len(rows)
        lines.append(f"| {suite} | {len(rows)} | {same} | {within} | {success} | {steps} "
                     f"| {dp:.3g} | {dyaw:.3g} |")
    return lines, ok


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="run the suites in kinematic mode and write OUT")
    rec.add_argument("out", type=Path)
    rec.add_argument("suites", type=Path, nargs="*", default=SUITES)
    cmp = sub.add_parser("compare", help="compare two records")
    cmp.add_argument("before", type=Path)
    cmp.add_argument("after", type=Path)
    cmp.add_argument("--tol-m", type=float, default=1e-6)
    cmp.add_argument("--tol-rad", type=float, default=1e-6)
    args = parser.parse_args(argv)
    if args.command == "record":
        args.out.write_text(json.dumps(record(args.suites), indent=1))
        return 0
    lines, ok = compare(json.loads(args.before.read_text()), json.loads(args.after.read_text()),
                        args.tol_m, args.tol_rad)
    print("\n".join(lines))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
