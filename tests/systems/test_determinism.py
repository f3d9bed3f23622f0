"""The same scenario gives the same run, bit for bit, in projected mode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.diagram import run_scenario
from pushviz_drake.scenario import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: Long enough for the approach and the first seconds of pushing.
DURATION = 12.0


@pytest.mark.timeout(120)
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
    drop = {"wall_time_s"}
    assert {k: v for k, v in first.metrics.items() if k not in drop} == {
        k: v for k, v in second.metrics.items() if k not in drop
    }
    # The box has been pushed (the comparison covers contact, not only the approach).
    assert np.linalg.norm(first.object_poses[-1, :2] - first.object_poses[0, :2]) > 0.05
