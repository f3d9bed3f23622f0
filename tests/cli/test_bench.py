"""pushviz bench end to end: a tiny projected suite through the CLI, interrupted and resumed;
the Ray executor on a local instance; suite files and the generator."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgba

from pushviz_drake.cli import main
from pushviz_drake.evaluation.batch import run_batch, summarize
from pushviz_drake.evaluation.suite import load_suite
from pushviz_drake.evaluation.summary import plot_summary
from pushviz_drake.scenario import ScenarioError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PAPER = [EXAMPLES / f"khepera_fig1{i}.yaml" for i in (2, 3, 4)]


def _suite(tmp_path, name="tiny", files=PAPER):
    path = tmp_path / f"{name}.yaml"
    path.write_text(f"name: {name}\nscenarios: [{', '.join(str(f) for f in files)}]\n")
    return path


def _results(out):
    return sorted((out / "results").glob("*.json"))


#: How long to wait (s) for the runner's first result: generous, a busy machine is only slower;
#: the wait ends as soon as the file is there.
RESULT_DEADLINE = 900


def _wait_for_a_result(out, process):
    """Poll until the first result file appears (or the runner exits)."""
    deadline = time.monotonic() + RESULT_DEADLINE
    while not _results(out) and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.2)
    assert _results(out), "no scenario finished before the deadline"


def _default_signals():
    """In the runner before it starts: Ctrl-C as in a terminal's foreground (a shell starts
    background jobs with SIGINT ignored, and Python then never raises KeyboardInterrupt)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.slow
@pytest.mark.timeout(3 * RESULT_DEADLINE)
def test_a_tiny_projected_suite_is_interrupted_and_resumed(tmp_path, capsys):
    suite, out = _suite(tmp_path), tmp_path / "out"
    command = [sys.executable, "-m", "pushviz_drake.cli", "bench", str(suite), "--jobs", "1",
               "--mode", "projected", "--out", str(out)]
    process = subprocess.Popen(command, start_new_session=True, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, preexec_fn=_default_signals)
    _wait_for_a_result(out, process)
    os.killpg(process.pid, signal.SIGINT)  # Ctrl-C: the whole process group
    _, stderr = process.communicate(timeout=RESULT_DEADLINE)
    assert process.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    kept = _results(out)
    assert 1 <= len(kept) < 3
    first = {p.name: p.stat().st_mtime_ns for p in kept}
    assert len((out / "results.csv").read_text().splitlines()) == 1 + len(kept)

    # Rerun with the same --out: the finished ones are kept, the rest run.
    assert main(["bench", str(suite), "--jobs", "2", "--mode", "projected", "--out",
                 str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert f"{len(kept)} resumed" in printed and "3/3 succeeded" in printed
    assert {p.name: p.stat().st_mtime_ns for p in _results(out) if p.name in first} == first
    records = json.loads((out / "results.json").read_text())
    assert [r["name"] for r in records] == ["khepera_fig12", "khepera_fig13", "khepera_fig14"]
    for r in records:
        assert r["mode"] == "projected" and r["success"], r
        assert r["final_position_error_m"] < 0.02 and r["final_yaw_error_deg"] < 2.0
        assert r["path_ratio"] >= 1.0 - 1e-3

    # A third run has nothing left to do.
    assert main(["bench", str(suite), "--mode", "projected", "--out", str(out), "--quiet"]) == 0
    assert "0 run now, 3 resumed" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.timeout(3 * RESULT_DEADLINE)
def test_sigterm_to_the_runner_keeps_the_run_under_way(tmp_path):
    suite, out = _suite(tmp_path), tmp_path / "out"
    command = [sys.executable, "-m", "pushviz_drake.cli", "bench", str(suite), "--jobs", "1",
               "--mode", "projected", "--out", str(out), "--quiet"]
    process = subprocess.Popen(command, start_new_session=True, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, preexec_fn=_default_signals)
    _wait_for_a_result(out, process)
    process.send_signal(signal.SIGTERM)  # the runner only, not its worker
    _, stderr = process.communicate(timeout=RESULT_DEADLINE)
    assert process.returncode == 130, stderr
    # The second scenario was under way: it finished and was kept; the third never started.
    assert [p.stem for p in _results(out)] == ["khepera_fig12", "khepera_fig13"]


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_ray_executor_gives_the_process_pool_results(tmp_path):
    ray = pytest.importorskip("ray", reason="Ray is not installed")
    assert ray is not None
    _, scenarios = load_suite(_suite(tmp_path))
    local = run_batch(scenarios, tmp_path / "process", jobs=2, mode="kinematic",
                      progress=False, summary=False)
    remote = run_batch(scenarios, tmp_path / "ray", jobs=2, mode="kinematic", executor="ray",
                       progress=False, summary=False)
    assert len(remote.records) == 3 and remote.ran == 3
    for a, b in zip(local.records, remote.records, strict=True):
        a, b = dict(a), dict(b)
        for machine_dependent in ("wall_time_s", "worker_peak_rss_mb", "planning_time_s"):
            a.pop(machine_dependent)
            b.pop(machine_dependent)
        assert a == b


def test_generated_suites_are_reproducible_and_runnable(tmp_path):
    text = (f"name: gen\ngenerator:\n  base: {PAPER[0]}\n  count: 12\n  seed: 5\n"
            "  yaw_error_deg: [-180, 180]\n")
    (tmp_path / "gen.yaml").write_text(text)
    name, first = load_suite(tmp_path / "gen.yaml")
    _, second = load_suite(tmp_path / "gen.yaml")
    assert name == "gen" and len(first) == 12
    assert [s.object.initial_pose for s in first] == [s.object.initial_pose for s in second]
    assert len({tuple(s.camera.position) for s in first}) == 12
    assert all(s.camera.fx != s.camera.fy for s in first)
    errors = [abs((s.object.initial_pose.yaw_deg - s.object.target_pose.yaw_deg + 180) % 360
                  - 180) for s in first]
    assert max(errors) > 90.0


def test_the_shipped_suites_load_with_their_sizes():
    """The suites of examples/suites: the paper's, 200 random Khepera, 20 paper-like Khepera
    and 50 random dual-arm scenarios, every one runnable (check_layout passed)."""
    sizes = {"paper": 4, "khepera_random_200": 200, "khepera_paper_like_20": 20,
             "dual_arm_random_50": 50}
    for name, size in sizes.items():
        suite_name, scenarios = load_suite(EXAMPLES / "suites" / f"{name}.yaml")
        assert suite_name == name and len(scenarios) == size
    _, arms = load_suite(EXAMPLES / "suites" / "dual_arm_random_50.yaml")
    assert {s.robots for s in arms} == {"dual_arm"}
    assert len({tuple(s.camera.position) for s in arms}) == 50
    assert len({(s.object.initial_pose.x, s.object.target_pose.y) for s in arms}) == 50
    # The arms start at their home pose: the base's robot starts are left as they were.
    assert len({(s.pushers.left_start.x, s.pushers.right_start.x) for s in arms}) == 1


@pytest.mark.parametrize(
    "text, problem",
    [
        ("name: x\n", "no scenarios"),
        ("name: x\nscenarioz: []\n", "scenarioz"),
        (f"name: x\nscenarios: [{PAPER[0]}, {PAPER[0]}]\n", "unique"),
        ("name: x\ngenerator: {count: 3}\n", "generator.base"),
    ],
)
def test_bad_suites_are_one_line_errors(tmp_path, capsys, text, problem):
    (tmp_path / "bad.yaml").write_text(text)
    with pytest.raises(ScenarioError, match=problem):
        load_suite(tmp_path / "bad.yaml")
    assert main(["bench", str(tmp_path / "bad.yaml"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and problem in err[0]


def test_summary_of_hand_made_records(tmp_path, saved_figures):
    records = [
        {"success": True, "termination": "converged", "final_position_error_m": 0.01,
         "final_yaw_error_deg": 0.5, "path_ratio": 1.2, "reselections": 0},
        {"success": False, "termination": "stopped", "final_position_error_m": 0.30,
         "final_yaw_error_deg": 20.0, "path_ratio": 3.0, "reselections": 3},
        {"success": True, "termination": "converged", "final_position_error_m": 0.02,
         "final_yaw_error_deg": 1.5, "path_ratio": 1.0, "reselections": 1},
        {"success": False, "termination": "error", "error": "object.initial_pose: ..."},
    ]
    s = summarize(records)
    assert s["scenarios"] == 4 and s["successes"] == 2 and s["success_rate"] == 0.5
    assert s["could_not_run"] == 1 and s["stalled_or_stopped"] == 1
    assert s["median_position_error_m"] == pytest.approx(0.02)
    assert s["median_yaw_error_deg"] == pytest.approx(1.5)
    assert s["median_path_ratio"] == pytest.approx(1.1)  # successful runs only

    # The summary figure shows these records: the count in its title, and one path per run in
    # the grid, drawn from its start to its end, green if it parked and red if not.
    paths = {"run_a": [[0.0, 0.0], [0.3, 0.1]], "run_b": [[0.1, 0.2], [-0.2, 0.4], [-0.1, 0.5]]}
    named = [dict(r, name=name, object_path=path, target=[*path[-1], 90.0])
             for r, (name, path) in zip(records[:2], paths.items(), strict=True)]
    plot_summary(named, tmp_path / "summary.png")
    (figure,) = saved_figures
    assert figure.get_suptitle().startswith("2 scenarios (?): 1 parked within 2 cm and 2 deg")
    for name, success in (("a", True), ("b", False)):
        (cell,) = [ax for ax in figure.axes if ax.get_title() == name]
        path = cell.get_lines()[0]
        np.testing.assert_allclose(path.get_xydata(), paths[f"run_{name}"])
        assert to_rgba(path.get_color()) == to_rgba("tab:green" if success else "tab:red")
