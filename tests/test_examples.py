"""Every example runs: each scenario file (briefly, in its own mode: the Khepera ones
rendered) and the hand-built diagram, which builds exactly what the CLI runs."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.run import run_scenario
from pushviz_drake.scenario_io import load_scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCENARIOS = sorted(EXAMPLES.glob("*.yaml"))
#: Simulated seconds per smoke run: enough for the first frames, the selection and the start
#: of the approach.
SMOKE_DURATION = 2.0


def test_there_are_the_three_paper_scenarios():
    assert {p.stem for p in SCENARIOS} >= {"khepera_fig12", "khepera_fig13", "khepera_fig14"}


@pytest.mark.timeout(600)
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_example_scenario_runs(path):
    scenario = load_scenario(path)
    if scenario.robots == "khepera":
        assert scenario.mode == "rendered"
    scenario.duration = SMOKE_DURATION
    result = run_scenario(scenario)
    assert result.selection_message == "selected (one leg)"  # the paper's own leg
    rho = result.column("rho_bar")
    assert math.isfinite(rho[-1]) and rho[-1] > 0
    # The robots are moving towards their pushing points (the approach has begun).
    moved = abs(result.pusher_poses[-1, :, :2] - result.pusher_poses[0, :, :2]).max()
    assert moved > 0.01


def _hand_built():
    spec = importlib.util.spec_from_file_location("build_by_hand", EXAMPLES / "build_by_hand.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
@pytest.mark.timeout(600)
@pytest.mark.parametrize(
    "example",
    ["khepera_fig12.yaml", pytest.param("dual_arm_fig15.yaml", marks=pytest.mark.long)],
)
def test_the_hand_built_diagram_is_the_system_the_cli_runs(example):
    """examples/build_by_hand.py, run for as long as run_scenario ran (to convergence and
    the settling second), logs the same servo telemetry and the same true poses at every
    frame, to the last bit (projected mode)."""
    scenario = load_scenario(EXAMPLES / example)
    scenario.mode = "projected"
    result = run_scenario(scenario)
    assert result.termination == "converged"
    logs = _hand_built().simulate(
        scenario, duration=result.sim_time, log_period=1.0 / scenario.camera.rate_hz
    )
    np.testing.assert_array_equal(logs["servo"].sample_times(), result.times)
    np.testing.assert_array_equal(logs["servo"].data().T, result.controller)
    truth = logs["truth"].data().T
    np.testing.assert_array_equal(truth[:, :3], result.object_poses)
    np.testing.assert_array_equal(truth[:, 3:].reshape(result.pusher_poses.shape),
                                  result.pusher_poses)


@pytest.mark.timeout(600)
def test_the_hand_built_dual_arm_diagram_starts_at_the_papers_image_state(capsys):
    assert _hand_built().main(
        [str(EXAMPLES / "dual_arm_fig15.yaml"), "--duration", str(SMOKE_DURATION)]
    ) == 0
    out = capsys.readouterr().out
    assert "final error:" in out
    rho = float(out.splitlines()[1].split("rho_bar =")[1].split("px")[0])
    assert rho == pytest.approx(127.0, abs=2.0)  # the paper's initial image state


def test_the_fig7_script_shows_the_chosen_direction_beating_an_arbitrary_one(
    tmp_path, capsys, saved_figures
):
    spec = importlib.util.spec_from_file_location("paper_fig7", EXAMPLES / "paper_fig7.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = tmp_path / "fig7.png"
    results = module.main(["--out", str(out)])
    # Each panel of the figure draws its run's object path.
    (figure,) = saved_figures
    for (row, column), r in results.items():
        (path,) = [line for line in figure.axes[2 * row + column].get_lines()
                   if line.get_label() == "object centre"]
        np.testing.assert_array_equal(path.get_xydata(), r.poses[:, :2])
    printed = capsys.readouterr().out
    assert printed.count("converged") >= 5 and "Dubins" in printed
    # Rows (a) and (b), the chosen direction, park from 0 and 90 deg, in either camera.
    for row in (0, 1):
        for column in (0, 1):
            r = results[(row, column)]
            assert r.converged and r.position_error < 0.02, (row, column)
            assert abs(math.degrees(r.yaw_error)) < 2.0
    # Row (c): the arbitrary direction takes a longer path from 0 deg and does not park from
    # 90 deg.
    straight = module.path_length(results[(0, 0)].poses[:, :2])
    assert module.path_length(results[(2, 0)].poses[:, :2]) > 1.1 * straight
    assert not results[(2, 1)].converged


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_the_readme_python_example_runs_the_approach(monkeypatch):
    """The README's station + controller example, as printed: after its 10 simulated seconds
    both robots have driven at least 10 cm closer to the box (the approach is under way). The
    imports of its run_scenario example hold too."""
    import re

    readme = (EXAMPLES.parent / "README.md").read_text()
    run_example, code = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    imports = "\n".join(line for line in run_example.splitlines() if line.startswith("from "))
    exec(compile(imports, "README.md", "exec"), {})  # noqa: S102
    monkeypatch.chdir(EXAMPLES.parent)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102
    station, simulator = namespace["station"], namespace["simulator"]
    assert simulator.get_context().get_time() == pytest.approx(10.0)
    poses = station.diagram.GetOutputPort("ground_truth.planar_poses").Eval(
        station.diagram.GetMyContextFromRoot(simulator.get_context())
    )
    scenario = namespace["scenario"]
    box = np.array([scenario.object.initial_pose.x, scenario.object.initial_pose.y])
    starts = [scenario.pushers.left_start, scenario.pushers.right_start]
    for i, start in enumerate(starts):
        before = np.linalg.norm(np.array([start.x, start.y]) - box)
        after = np.linalg.norm(poses[3 + 3 * i: 5 + 3 * i] - box)
        assert before - after > 0.10, f"robot {i}: {before:.3f} m -> {after:.3f} m from the box"
