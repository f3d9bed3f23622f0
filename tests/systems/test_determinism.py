"""The same scenario gives the same run, bit for bit, in projected and in rendered mode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.run import run_scenario
from pushviz_drake.scenario_io import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: Long enough for the approach and the first seconds of pushing.
DURATION = 12.0


@pytest.mark.timeout(600)
def test_projected_runs_repeat_exactly():
    def run():
        scenario = load_scenario(EXAMPLES / "khepera_fig12.yaml")
        scenario.mode = "projected"
        scenario.duration = DURATION
        return run_scenario(scenario)

    first, second = run(), run()
    assert np.array_equal(first.object_poses, second.object_poses)
    assert np.array_equal(first.pusher_poses, second.pusher_poses)
    assert np.array_equal(first.controller, second.controller, equal_nan=True)
    assert np.array_equal(first.adapter, second.adapter, equal_nan=True)
    drop = {"wall_time_s", "planning_time_s"}
    assert {k: v for k, v in first.metrics.items() if k not in drop} == {
        k: v for k, v in second.metrics.items() if k not in drop
    }
    # The box has been pushed (the comparison covers contact, not only the approach).
    assert np.linalg.norm(first.object_poses[-1, :2] - first.object_poses[0, :2]) > 0.05


#: Simulated seconds of the rendered runs: the approach and the first contact with the box.
RENDERED_DURATION = 8.0


@pytest.mark.timeout(1200)
def test_rendered_runs_repeat_exactly_across_processes(tmp_path):
    """Two ``pushviz run`` processes on the Fig. 12 example in rendered mode (VTK images and
    OpenCV features) write the same result JSON, bit for bit (the wall time aside): rendering,
    extraction and the simulation are deterministic on one machine and library build."""
    import json
    import subprocess
    import sys

    text = (EXAMPLES / "khepera_fig12.yaml").read_text()
    assert "mode: rendered" in text
    scenario = tmp_path / "fig12_short.yaml"
    scenario.write_text(text.replace("duration: 90", f"duration: {RENDERED_DURATION:g}"))

    def run(index):
        out = tmp_path / f"result{index}.json"
        # No timeout of its own: the test's (pytest-timeout) catches a hung run, and a busy
        # machine is only slower.
        done = subprocess.run(
            [sys.executable, "-m", "pushviz_drake.cli", "run", str(scenario), "--json",
             str(out), "--quiet"],
            check=False, capture_output=True, text=True,
        )
        assert out.is_file(), done.stderr
        result = json.loads(out.read_text())
        result.pop("wall_time_s")
        result.pop("planning_time_s")
        return result

    first, second = run(1), run(2)
    assert first == second
    assert first["mode"] == "rendered" and first["sim_time_s"] == pytest.approx(RENDERED_DURATION)
    # The box has been reached and pushed, so the comparison covers contact.
    assert first["object_path_length_m"] > 0.05
