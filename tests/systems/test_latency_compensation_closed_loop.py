"""Latency compensation end to end (projected mode): a paper-like start that 0.3 s of image
latency keeps from parking parks with ``controller.latency_compensation``, as without latency."""

from pathlib import Path

import pytest

from pushviz_drake.evaluation.suite import load_suite
from pushviz_drake.run import run_scenario
from pushviz_drake.scenario_io import apply_overrides

SUITE = Path(__file__).resolve().parents[2] / "examples/suites/khepera_paper_like_20.yaml"
#: Scenario 8 of the paper-like 20: parks in 58 s without faults; under 0.3 s latency it ends
#: 8 cm off after the full 90 s, and with compensation parks in 58 s again (0.53 cm).
SCENARIO = 8
LATENCY = 0.3
#: The compensated run parks about as precisely as the fault-free one (0.52 cm, 0.002 deg).
POSITION_TOLERANCE = 0.01
YAW_TOLERANCE_DEG = 0.5
#: About 10 s of CPU per run on a quiet 2-core machine; this only catches a hung run.
TIMEOUT = 600


def _run(compensate: bool):
    scenario = load_suite(SUITE)[1][SCENARIO]
    return run_scenario(apply_overrides(scenario, [
        "mode=projected", f"faults.latency={LATENCY}",
        f"controller.latency_compensation={str(compensate).lower()}",
    ]))


@pytest.mark.slow
@pytest.mark.timeout(TIMEOUT)
def test_compensation_parks_a_box_that_latency_keeps_from_parking():
    compensated = _run(True).metrics
    assert compensated["termination"] == "converged", compensated
    assert compensated["final_position_error_m"] < POSITION_TOLERANCE, compensated
    assert compensated["final_yaw_error_deg"] < YAW_TOLERANCE_DEG, compensated
    uncompensated = _run(False).metrics
    assert uncompensated["termination"] != "converged", uncompensated
    assert not uncompensated["success"], uncompensated
