"""The scenario loader never fails with anything but ScenarioError, whatever it is fed."""

from __future__ import annotations

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pushviz_drake.scenario import ScenarioError
from pushviz_drake.scenario_io import load_scenario_text

#: Field names of the schema, so that generated documents reach the typed fields (and the
#: validation) and not only the unknown-key error.
KEYS = [
    "name", "robots", "mode", "object", "pushers", "camera", "controller", "success",
    "duration", "plant", "time_step", "contact_model", "planner", "random_seed", "size",
    "vertices", "mass", "height",
    "initial_pose", "target_pose", "x", "y", "yaw_deg", "position", "look_at", "width",
    "fx", "fy", "cx", "cy", "fov_y_deg", "rate_hz", "k_rho", "k_alpha", "k_phi", "max_speed",
    "left_start", "right_start", "radius", "friction_table", "friction_pusher", "directions",
]
scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-10**6, 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.dictionaries(st.sampled_from(KEYS), inner, max_size=4),
    ),
    max_leaves=12,
)


def _yaml(value, indent=0) -> str:
    pad = "  " * indent
    if isinstance(value, dict):
        if not value:
            return "{}"
        return "\n" + "\n".join(f"{pad}{k}: {_yaml(v, indent + 1)}" for k, v in value.items())
    if isinstance(value, list):
        return "[" + ", ".join(_yaml(v, indent + 1).strip() or "{}" for v in value) + "]"
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return "-.inf" if value < 0 else ".inf"
        return repr(value)
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\\\", "\\\\\\\\").replace('"', '\\\\"') + '"'
    return str(value)


def _check(text: str) -> None:
    try:
        load_scenario_text(text)
    except ScenarioError as e:
        message = str(e)
        assert message and "\n" not in message, repr(message)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.sampled_from(KEYS), values, max_size=6))
def test_structured_documents_load_or_give_a_one_line_scenario_error(document):
    _check(_yaml(document).lstrip("\n") or "{}")


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=80))
def test_arbitrary_text_loads_or_gives_a_one_line_scenario_error(text):
    _check(text)
