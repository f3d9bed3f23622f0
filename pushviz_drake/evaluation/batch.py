"""The batch runner behind ``pushviz bench``: many scenarios, in parallel, resumable.

Each scenario runs in a worker (a local process pool by default, or Ray tasks) and leaves one
JSON file ``results/NAME.json`` in the output folder as soon as it finishes, with the run's
metrics (see :func:`~pushviz_drake.evaluation.metrics.run_metrics`), the object's path, the
start's yaw error and a hash of the scenario. A rerun with the same output folder skips every
scenario whose file exists with the same hash, so an interrupted batch resumes where it
stopped. At the end (also after an interrupt) the finished results are collected into
``results.csv``, ``results.json`` and ``summary.png`` (:mod:`pushviz_drake.evaluation.summary`).
"""

from __future__ import annotations

import concurrent.futures
import csv
import hashlib
import json
import math
import multiprocessing
import os
import resource
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pushviz_drake.scenario import Scenario, ScenarioError

EXECUTORS = ("process", "ray")
#: Object path points kept per result (for the summary's grid of paths).
PATH_POINTS = 120
#: CSV columns, in order (a result's other keys go to the JSON only).
CSV_COLUMNS = (
    "name", "mode", "success", "termination", "final_position_error_m", "final_yaw_error_deg",
    "converged_time_s", "initial_yaw_error_deg", "object_path_length_m",
    "reference_path_length_m", "dubins_length_m", "path_ratio", "reselections",
    "planner", "legs", "face_switches", "replans", "repositioning_m", "planning_time_s",
    "multiface_length_m", "multiface_path_ratio",
    "contact_loss_s", "sim_time_s", "wall_time_s", "error",
)


def scenario_hash(scenario: Scenario) -> str:
    """A short hash of everything in the scenario (resume skips a result with the same hash)."""
    from pydrake.common.yaml import yaml_dump_typed  # noqa: PLC0415

    return hashlib.sha256(yaml_dump_typed(scenario).encode()).hexdigest()[:16]


def run_job(scenario: Scenario) -> dict:
    """Run one scenario and return its result record. Never raises for a scenario problem:
    a scenario the system cannot run gives a failed record with its one-line ``error``."""
    from pushviz_drake.perception.images import TargetImageError  # noqa: PLC0415
    from pushviz_drake.run import run_scenario  # noqa: PLC0415

    start = time.perf_counter()
    o = scenario.object
    initial_error = (o.initial_pose.yaw_deg - o.target_pose.yaw_deg + 180.0) % 360.0 - 180.0
    record = {"name": scenario.name, "mode": scenario.mode, "hash": scenario_hash(scenario),
              "initial_yaw_error_deg": abs(initial_error)}
    try:
        result = run_scenario(scenario)
    except (ScenarioError, TargetImageError, ValueError) as e:
        return _failed(record, " ".join(str(e).split()), start)
    except Exception as e:  # one broken run must not end a batch of hundreds
        return _failed(record, f"{type(e).__name__}: {' '.join(str(e).split())}", start)
    record.update(result.metrics)
    # This worker process's peak resident memory so far (MB): the memory a worker needs.
    record["worker_peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    keep = np.linspace(0, len(result.object_poses) - 1, min(PATH_POINTS, len(result.object_poses)))
    record["object_path"] = np.round(result.object_poses[keep.astype(int), :2], 4).tolist()
    record["target"] = [o.target_pose.x, o.target_pose.y, o.target_pose.yaw_deg]
    record["error"] = ""
    return record


def _failed(record: dict, error: str, start: float) -> dict:
    record.update(success=False, termination="error", error=error,
                  wall_time_s=time.perf_counter() - start)
    return record


@dataclass
class BatchReport:
    """What a batch did: every finished record (old and new) and the counts."""

    records: list
    ran: int
    skipped: int
    interrupted: bool
    wall_time: float


def _result_path(out: Path, name: str) -> Path:
    return out / "results" / f"{name}.json"


def _load_existing(out: Path, scenario: Scenario) -> dict | None:
    path = _result_path(out, scenario.name)
    if not path.is_file():
        return None
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return None
    return record if record.get("hash") == scenario_hash(scenario) else None


def _write_atomically(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".part")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


class Progress:
    """``[ 12/200]  6%  ok 10  fail 2  elapsed 1m05s  ETA 17m50s`` on stderr, one line."""

    def __init__(self, total: int, *, enabled: bool = True):
        self.total, self.enabled = total, enabled
        self.done = self.ok = 0
        self.start = time.perf_counter()

    def update(self, record: dict) -> None:
        self.done += 1
        self.ok += bool(record.get("success"))
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        eta = elapsed / self.done * (self.total - self.done)
        width = len(str(self.total))
        print(
            f"\r[{self.done:{width}d}/{self.total}] {100 * self.done / self.total:3.0f}%  "
            f"ok {self.ok}  fail {self.done - self.ok}  elapsed {_clock(elapsed)}  "
            f"ETA {_clock(eta)}   ",
            end="", file=sys.stderr, flush=True,
        )

    def close(self) -> None:
        if self.enabled and self.done:
            print(file=sys.stderr)


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 60}m{seconds % 60:02d}s" if seconds >= 60 else f"{seconds}s"


def _process_results(scenarios, jobs):
    """Yield records as the local process pool finishes them."""
    context = multiprocessing.get_context("spawn")  # pydrake is not fork-safe
    pool = concurrent.futures.ProcessPoolExecutor(max_workers=jobs, mp_context=context)
    queue = list(scenarios)
    running: set = set()
    try:
        # At most ``jobs`` runs handed out at a time, so an interrupt leaves nothing queued.
        while queue or running:
            while queue and len(running) < jobs:
                running.add(pool.submit(run_job, queue.pop(0)))
            done, running = concurrent.futures.wait(
                running, return_when=concurrent.futures.FIRST_COMPLETED
            )
            for future in done:
                yield future.result()
    except KeyboardInterrupt:
        # Runs under way finish and are kept, unless the workers were interrupted too (Ctrl-C
        # in a terminal reaches the whole process group; their runs then end at once and
        # are dropped).
        for future in running:
            try:
                record = future.result()
            except Exception:  # noqa: BLE001 - an interrupted run has no record
                continue
            yield record
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _ray_results(scenarios, jobs, address):
    """Yield records as Ray tasks finish them (``address``: a cluster, or None to start a
    local instance with ``jobs`` CPUs)."""
    try:
        import ray  # noqa: PLC0415
    except ImportError:
        raise ScenarioError("--executor ray: Ray is not installed (pip install ray)") from None
    started_here = not ray.is_initialized()
    if started_here:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False)
    remote = ray.remote(num_cpus=1)(run_job)
    pending = [remote.remote(s) for s in scenarios]
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
    except BaseException:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
    finally:
        if started_here:
            ray.shutdown()


def run_batch(
    scenarios: list[Scenario],
    out: str | Path,
    *,
    jobs: int = 2,
    mode: str | None = None,
    executor: str = "process",
    ray_address: str | None = None,
    progress: bool = True,
    summary: bool = True,
) -> BatchReport:
    """Run ``scenarios`` (each in ``mode`` when given) into folder ``out``; see the module
    docstring. ``jobs``: parallel workers. Returns every finished record, in suite order."""
    from pushviz_drake.scenario import MODES, replace  # noqa: PLC0415

    if executor not in EXECUTORS:
        raise ScenarioError(f"--executor: must be one of {EXECUTORS}, got {executor!r}")
    if mode is not None:
        if mode not in MODES:
            raise ScenarioError(f"--mode: must be one of {MODES}, got {mode!r}")
        scenarios = [replace(s, mode=mode) for s in scenarios]
    if jobs < 1:
        raise ScenarioError(f"--jobs: must be at least 1, got {jobs}")
    out = Path(out)
    (out / "results").mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    records: dict[str, dict] = {}
    todo = []
    for s in scenarios:
        existing = _load_existing(out, s)
        if existing is None:
            todo.append(s)
        else:
            records[s.name] = existing
    skipped = len(records)
    if progress and skipped:
        print(f"resuming: {skipped} of {len(scenarios)} results already in {out}",
              file=sys.stderr)
    bar = Progress(len(todo), enabled=progress)
    interrupted = False
    if todo:
        stream = (
            _ray_results(todo, jobs, ray_address) if executor == "ray"
            else _process_results(todo, jobs)
        )
        try:
            for record in stream:
                _write_atomically(_result_path(out, record["name"]), json.dumps(record) + "\n")
                records[record["name"]] = record
                bar.update(record)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            bar.close()
    ordered = [records[s.name] for s in scenarios if s.name in records]
    if ordered:
        write_tables(ordered, out)
        if summary:
            from pushviz_drake.evaluation.summary import plot_summary  # noqa: PLC0415

            plot_summary(ordered, out / "summary.png")
    return BatchReport(records=ordered, ran=len(ordered) - skipped, skipped=skipped,
                       interrupted=interrupted, wall_time=time.perf_counter() - start)


def write_tables(records: list[dict], out: Path) -> None:
    """``results.csv`` (CSV_COLUMNS) and ``results.json`` (every key but the paths)."""
    with open(out / "results.csv", "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(records)
    slim = [{k: v for k, v in r.items() if k != "object_path"} for r in records]
    _write_atomically(out / "results.json", json.dumps(slim, indent=1) + "\n")


def summarize(records: list[dict]) -> dict:
    """Success rate and medians over ``records`` (failed runs included in the error medians;
    scenarios that could not run are counted as failures and left out of the medians; the
    path ratio's median is over the successful runs)."""
    ran = [r for r in records if r.get("termination") != "error"]

    def median(key):
        values = [r[key] for r in ran if r.get(key) is not None]
        return float(np.median(values)) if values else math.nan

    n = len(records)
    ratios = [r["path_ratio"] for r in ran if r.get("success") and r.get("path_ratio")]
    multiface = [r["multiface_path_ratio"] for r in ran
                 if r.get("success") and r.get("multiface_path_ratio")]
    return {
        "scenarios": n,
        "successes": sum(bool(r.get("success")) for r in records),
        "success_rate": sum(bool(r.get("success")) for r in records) / n if n else math.nan,
        "could_not_run": n - len(ran),
        "median_position_error_m": median("final_position_error_m"),
        "median_yaw_error_deg": median("final_yaw_error_deg"),
        "median_path_ratio": float(np.median(ratios)) if ratios else math.nan,
        "median_reselections": median("reselections"),
        "median_multiface_path_ratio": float(np.median(multiface)) if multiface else math.nan,
        "median_face_switches": median("face_switches"),
        "median_planning_time_s": median("planning_time_s"),
        "infeasible": sum(r.get("termination") == "infeasible" for r in ran),
        "stalled_or_stopped": sum(r.get("termination") == "stopped" for r in ran),
        "sim_time_s": float(sum(r.get("sim_time_s") or 0.0 for r in ran)),
        "worker_wall_time_s": float(sum(r.get("wall_time_s") or 0.0 for r in records)),
    }
