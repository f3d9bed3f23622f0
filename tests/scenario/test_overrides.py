"""``pushviz bench --set KEY=VALUE``: one field set in every scenario, validated."""

from __future__ import annotations

from pathlib import Path

import pytest

from pushviz_drake.scenario import ScenarioError
from pushviz_drake.scenario_io import apply_overrides, load_scenario

FIG12 = Path(__file__).resolve().parents[2] / "examples" / "khepera_fig12.yaml"


def test_fields_of_each_type_are_set_on_a_copy():
    base = load_scenario(FIG12)
    s = apply_overrides(base, ["controller.planner=paper", "duration=300",
                               "controller.max_replans=2", "controller.strict_gains=true"])
    assert (s.controller.planner, s.duration, s.controller.max_replans) == ("paper", 300.0, 2)
    assert s.controller.strict_gains is True
    assert base.controller.planner == "auto" and base.duration == 90.0  # untouched


@pytest.mark.parametrize("assignment, message", [
    ("controller.nonsense=1", "no such scenario field"),
    ("duration", "expected KEY=VALUE"),
    ("duration=long", "is not a float"),
    ("controller.strict_gains=maybe", "is not a bool"),
    ("controller.planner=magic", "controller.planner: must be one of"),
    ("camera=1", "only number, true/false and text fields"),
    ("controller.filter_alpha=0", r"controller.filter_alpha: must be in \(0, 1\]"),
    ("controller.filter_beta=1.5", r"controller.filter_beta: must be in \(0, 1\]"),
    ("controller.filter_timeout=-1", "controller.filter_timeout: must be >= 0"),
])
def test_a_bad_assignment_is_one_clear_error(assignment, message):
    with pytest.raises(ScenarioError, match=message):
        apply_overrides(load_scenario(FIG12), [assignment])
