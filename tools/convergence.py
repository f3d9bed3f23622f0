"""Convergence study of the projected mode's physics: the default plant settings against a
fine reference, on the paper's four experiments and the paper-like 20.

    python tools/convergence.py [--out DIR] [--jobs 2] [--candidate NAME:STEP:HINT:SAMPLED]
                                [--markdown FILE] [--fresh] [--only NAME ...]

Every scenario of ``examples/suites/paper.yaml`` and ``examples/suites/khepera_paper_like_20.yaml``
runs in projected mode (the whole closed loop: controller, adapter and plant) once with each
physics setting:

- ``reference``: 2 ms plant steps, 4 mm pusher surface meshes (half the default hint; the
  object's compliant ``Box`` or ``Convex`` mesh and the table's rigid ``Box`` have no resolution
  hint Drake would use), sampled output ports (the plant settings before the speed-ups);
- ``defaults``: the ``Scenario``'s ``plant`` defaults and
  :data:`pushviz_drake.scene.contact.PUSHER_RESOLUTION_HINT`;
- any ``--candidate`` (name, time step s, pusher hint m, sampled output ports 0 or 1).

It prints, per scenario, whether each setting parks the object (the run's ``success``) and
the final object pose's distance (mm) and yaw difference (deg) from the reference, then the
acceptance: every scenario within ``POSITION_TOLERANCE_MM`` and ``YAW_TOLERANCE_DEG`` of the
reference and the same scenarios successful. Exit status 0 when every compared setting
passes, 1 otherwise.

Each run leaves ``DIR/SETTING/NAME.json`` (final pose, success, timings; ``DIR`` is
``pushviz-out/convergence`` by default); a rerun with the same folder reuses a record whose
scenario and setting are unchanged (``--fresh`` reruns all), and counts the reused records
that another version of the package's source made.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import hashlib
import json
import math
import multiprocessing
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SUITES = (ROOT / "examples/suites/paper.yaml", ROOT / "examples/suites/khepera_paper_like_20.yaml")
#: Acceptance: final position (mm) and yaw (deg) within these of the fine reference.
POSITION_TOLERANCE_MM = 3.0
YAW_TOLERANCE_DEG = 0.3


@dataclass(frozen=True)
class PhysicsSetting:
    """The plant settings a run is made with (the rest of the scenario is unchanged)."""

    name: str
    time_step: float
    pusher_resolution_hint: float
    use_sampled_output_ports: bool


REFERENCE = PhysicsSetting("reference", 0.002, 0.004, True)


def default_setting() -> PhysicsSetting:
    """The package's defaults: the Scenario's ``plant`` field and the pusher mesh hint."""
    from pushviz_drake.scenario import Scenario
    from pushviz_drake.scene.contact import PUSHER_RESOLUTION_HINT

    plant = Scenario().plant
    return PhysicsSetting("defaults", float(plant.time_step), float(PUSHER_RESOLUTION_HINT),
                          bool(plant.use_sampled_output_ports))


def parse_candidate(text: str) -> PhysicsSetting:
    """``NAME:STEP:HINT:SAMPLED`` (s, m, 0 or 1) -> PhysicsSetting."""
    try:
        name, step, hint, sampled = text.split(":")
        return PhysicsSetting(name, float(step), float(hint), bool(int(sampled)))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--candidate: expected NAME:STEP:HINT:SAMPLED, got {text!r}") from None


def source_hash() -> str:
    """A short hash of the package's Python source (records say which code made them)."""
    digest = hashlib.sha256()
    for path in sorted((ROOT / "pushviz_drake").rglob("*.py")):
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def load_scenarios():
    """The suites' scenarios in projected mode, in suite order."""
    from pushviz_drake.evaluation.suite import load_suite
    from pushviz_drake.scenario import replace

    scenarios = []
    for path in SUITES:
        _, suite = load_suite(path)
        scenarios += [replace(s, mode="projected") for s in suite]
    for scenario in scenarios:
        scenario.controller.planner = "paper"  # the physics of the paper's single leg
    return scenarios


def with_setting(scenario, setting: PhysicsSetting):
    """A copy of ``scenario`` with ``setting``'s plant fields."""
    from pushviz_drake.scenario import replace

    s = replace(scenario)
    s.plant.time_step = setting.time_step
    s.plant.use_sampled_output_ports = setting.use_sampled_output_ports
    return s


def run_one(job) -> dict:
    """Run one (scenario, setting) in this (worker) process and return its record."""
    scenario, setting = job
    from pushviz_drake.run import run_scenario
    from pushviz_drake.scene import contact

    # The pusher mesh hint is a module setting read when the plant is built; each worker
    # runs one job at a time, so setting it here is local to this job.
    contact.PUSHER_RESOLUTION_HINT = setting.pusher_resolution_hint
    cpu = time.process_time()
    result = run_scenario(with_setting(scenario, setting))
    final = result.object_poses[-1]
    return {
        "name": scenario.name, "setting": asdict(setting),
        "success": bool(result.metrics["success"]), "termination": result.termination,
        "final_pose": [float(final[0]), float(final[1]), math.degrees(float(final[2]))],
        "sim_time_s": float(result.sim_time), "cpu_s": time.process_time() - cpu,
    }


def _record_path(out: Path, setting: PhysicsSetting, name: str) -> Path:
    return out / setting.name / f"{name}.json"


def _job_key(scenario, setting: PhysicsSetting) -> str:
    from pushviz_drake.evaluation.batch import scenario_hash

    return scenario_hash(with_setting(scenario, setting)) + f"/{setting.pusher_resolution_hint!r}"


def run_all(scenarios, settings, *, out: Path, jobs: int, fresh: bool) -> dict:
    """Records by (setting name, scenario name); runs what ``out`` does not hold already."""
    code = source_hash()
    records, todo, other_source = {}, [], 0
    for setting in settings:
        for s in scenarios:
            path = _record_path(out, setting, s.name)
            key = _job_key(s, setting)
            if not fresh and path.exists():
                record = json.loads(path.read_text())
                if record.get("key") == key:
                    other_source += record.get("source") != code
                    records[setting.name, s.name] = record
                    continue
            todo.append((s, setting, key))
    print(f"{len(todo)} runs to make, {len(records)} reused ({other_source} of them made by "
          f"another version of the package's source), {jobs} workers", file=sys.stderr)
    start = time.perf_counter()
    context = multiprocessing.get_context("spawn")  # pydrake is not fork-safe
    with concurrent.futures.ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
        futures = {pool.submit(run_one, (s, setting)): (s, setting, key)
                   for s, setting, key in todo}
        for k, future in enumerate(concurrent.futures.as_completed(futures), 1):
            s, setting, key = futures[future]
            record = future.result()
            record.update(key=key, source=code)
            path = _record_path(out, setting, s.name)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(record) + "\n")
            records[setting.name, s.name] = record
            print(f"  [{k}/{len(todo)}] {setting.name:<10} {s.name:<34} "
                  f"{'parked' if record['success'] else 'not parked':<10} "
                  f"{record['sim_time_s']:6.1f} s simulated in {record['cpu_s']:6.1f} s CPU "
                  f"(elapsed {time.perf_counter() - start:6.0f} s)", file=sys.stderr, flush=True)
    return records


def differences(reference: dict, other: dict) -> tuple[float, float]:
    """(position mm, |yaw| deg) between two records' final poses."""
    (x0, y0, a0), (x1, y1, a1) = reference["final_pose"], other["final_pose"]
    yaw = abs((a1 - a0 + 180.0) % 360.0 - 180.0)
    return 1000.0 * math.hypot(x1 - x0, y1 - y0), yaw


def table(scenarios, settings, records) -> tuple[list[str], dict]:
    """Markdown table lines and, per compared setting, whether it passes."""
    compared = settings[1:]
    head = "| scenario | reference parked |"
    rule = "|---|---|"
    for s in compared:
        head += f" {s.name} parked | {s.name} position (mm) | {s.name} yaw (deg) |"
        rule += "---|---|---|"
    lines = [head, rule]
    passes = {s.name: True for s in compared}
    worst = {s.name: (0.0, 0.0) for s in compared}
    cpu = {s.name: 0.0 for s in settings}
    for scenario in scenarios:
        ref = records[REFERENCE.name, scenario.name]
        cpu[REFERENCE.name] += ref["cpu_s"]
        row = f"| {scenario.name} | {'yes' if ref['success'] else 'no'} |"
        for s in compared:
            rec = records[s.name, scenario.name]
            cpu[s.name] += rec["cpu_s"]
            dp, dy = differences(ref, rec)
            ok = dp <= POSITION_TOLERANCE_MM and dy <= YAW_TOLERANCE_DEG and (
                rec["success"] == ref["success"])
            passes[s.name] &= ok
            worst[s.name] = (max(worst[s.name][0], dp), max(worst[s.name][1], dy))
            mark = "" if ok else " **x**"
            row += f" {'yes' if rec['success'] else 'no'} | {dp:.3f}{mark} | {dy:.4f} |"
        lines.append(row)
    lines.append("")
    for s in settings:
        lines.append(f"- `{s.name}`: time step {s.time_step * 1000:g} ms, pusher mesh hint "
                     f"{s.pusher_resolution_hint * 1000:g} mm, sampled output ports "
                     f"{'on' if s.use_sampled_output_ports else 'off'}; "
                     f"{cpu[s.name]:.0f} s CPU over the {len(scenarios)} runs")
    for s in compared:
        parked = sum(records[s.name, sc.name]["success"] for sc in scenarios)
        lines.append(f"- `{s.name}` against `reference`: largest difference "
                     f"{worst[s.name][0]:.3f} mm, {worst[s.name][1]:.4f} deg; {parked} of "
                     f"{len(scenarios)} parked; "
                     f"{'PASS' if passes[s.name] else 'FAIL'} (limits "
                     f"{POSITION_TOLERANCE_MM:g} mm, {YAW_TOLERANCE_DEG:g} deg, the same "
                     "scenarios parked)")
    return lines, passes


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("pushviz-out/convergence"),
                        help="folder for the per-run records (default: pushviz-out/convergence)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--candidate", type=parse_candidate, action="append", default=[],
                        help="another setting to compare, NAME:STEP:HINT:SAMPLED")
    parser.add_argument("--markdown", type=Path, help="also write the table to this file")
    parser.add_argument("--fresh", action="store_true", help="rerun even where records exist")
    parser.add_argument("--only", nargs="*", help="only these scenario names")
    args = parser.parse_args(argv)
    scenarios = load_scenarios()
    if args.only:
        scenarios = [s for s in scenarios if s.name in set(args.only)]
    settings = [REFERENCE, default_setting(), *args.candidate]
    records = run_all(scenarios, settings, out=args.out, jobs=args.jobs, fresh=args.fresh)
    lines, passes = table(scenarios, settings, records)
    print("\n".join(lines))
    if args.markdown:
        args.markdown.write_text("\n".join(lines) + "\n")
    return 0 if all(passes.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
