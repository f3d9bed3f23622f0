"""The gain conditions for a scenario (checked by ``pushviz run`` before it simulates)."""

from __future__ import annotations

from pathlib import Path

import pytest

from pushviz_drake.evaluation.gain_check import CHECKED, check_scenario_gains, push_radius
from pushviz_drake.scenario_io import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PAPER_EXAMPLES = ("khepera_fig12", "khepera_fig13", "khepera_fig14")


@pytest.mark.parametrize("name", PAPER_EXAMPLES)
def test_paper_examples_meet_26_29_46_and_fail_only_45(name):
    """The documented outcome: the paper's Khepera gains (0.2, 1, 0.4) meet (9)-(11), (26),
    (29) and (46) along each example's run, and fail (45): that needs k_rho T_rho^min
    rho_bar_+ / r_bar > k_alpha, a start about 9 lever arms from the target (the examples
    start about 3 away), whatever epsilon_alpha."""
    check = check_scenario_gains(load_scenario(EXAMPLES / f"{name}.yaml"))
    assert not check.error
    conditions = {c.label: c for c in check.report.conditions}
    assert [c.label for c in check.failing] == ["(45)"]
    for label in ("(9)-(11)", "(26)", "(29)", "(46)"):
        assert conditions[label].satisfied, conditions[label]
    report = check.report
    k = report.gains
    assert k.k_rho * report.bounds.T_rho[0] * report.rho_bar_plus / report.r_bar < k.k_alpha
    assert "(45) (margin -0.3" in check.summary()


def test_bad_gains_fail_26_and_29_with_negative_margins():
    scenario = load_scenario(EXAMPLES / "khepera_fig12.yaml")
    scenario.controller.k_alpha = 0.3  # below k_phi + k_rho: (26) and (29) cannot hold
    check = check_scenario_gains(scenario)
    failing = {c.label: c.margin for c in check.failing}
    assert {"(26)", "(29)"} <= set(failing) <= set(CHECKED)
    assert failing["(26)"] < 0 and failing["(29)"] < 0
    assert "(26) (margin -" in check.summary()


def test_start_at_the_target_cannot_be_analysed():
    scenario = load_scenario(EXAMPLES / "khepera_fig12.yaml")
    scenario.object.initial_pose = scenario.object.target_pose
    check = check_scenario_gains(scenario)
    assert check.report is None and not check.ok
    assert "could not be evaluated" in check.summary()


def test_push_radius_is_the_shortest_lever_arm():
    box = [[0.4, -0.2], [0.4, 0.2], [-0.4, 0.2], [-0.4, -0.2]]
    assert push_radius(box) == pytest.approx(0.2)
