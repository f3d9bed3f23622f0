"""Every example runs: each scenario file (rendered, briefly) and the hand-built diagram."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

from pushviz_drake.diagram import run_scenario
from pushviz_drake.scenario import load_scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCENARIOS = sorted(EXAMPLES.glob("*.yaml"))
#: Simulated seconds per smoke run: enough for the first frames, the selection and the start
#: of the approach.
SMOKE_DURATION = 2.0


def test_there_are_the_three_paper_scenarios():
    assert {p.stem for p in SCENARIOS} >= {"khepera_fig12", "khepera_fig13", "khepera_fig14"}


@pytest.mark.timeout(120)
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_example_scenario_runs_rendered(path):
    scenario = load_scenario(path)
    assert scenario.mode == "rendered"
    scenario.duration = SMOKE_DURATION
    result = run_scenario(scenario)
    assert result.selection_message == "selected"
    rho = result.column("rho_bar")
    assert math.isfinite(rho[-1]) and rho[-1] > 0
    # The robots are moving towards their pushing points (the approach has begun).
    moved = abs(result.pusher_poses[-1, :, :2] - result.pusher_poses[0, :, :2]).max()
    assert moved > 0.01


@pytest.mark.timeout(120)
def test_the_hand_built_diagram_runs(capsys):
    spec = importlib.util.spec_from_file_location("build_by_hand", EXAMPLES / "build_by_hand.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--duration", str(SMOKE_DURATION)]) == 0
    out = capsys.readouterr().out
    assert "final error:" in out
    assert "rho_bar =   373" in out  # the Fig. 12 start, seen through the rendered camera
