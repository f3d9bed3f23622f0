"""Per-geometry friction coefficients reproduce the scenario's effective pair coefficients."""

import itertools

import pytest

from pushviz_drake.scene.contact import combine_friction, per_geometry_friction

FRICTION_TOLERANCE = 1e-12


def test_combine_friction_is_drakes_rule():
    from pydrake.multibody.plant import CalcContactFrictionFromSurfaceProperties, CoulombFriction

    for a, b in [(0.3, 0.6), (0.2, 0.2), (1.0, 0.1), (0.0, 0.5)]:
        drake = CalcContactFrictionFromSurfaceProperties(
            surface_properties1=CoulombFriction(static_friction=a, dynamic_friction=a),
            surface_properties2=CoulombFriction(static_friction=b, dynamic_friction=b),
        )
        assert combine_friction(a, b) == pytest.approx(drake.dynamic_friction())


@pytest.mark.parametrize(
    "mu_table, mu_pusher",
    list(itertools.product([0.0, 0.1, 0.3, 0.6, 1.2], [0.05, 0.3, 0.6, 1.5])),
)
def test_effective_coefficients(mu_table, mu_pusher):
    mu = per_geometry_friction(friction_table=mu_table, friction_pusher=mu_pusher)
    assert min(mu.object, mu.table, mu.pusher) >= 0.0
    assert combine_friction(mu.object, mu.table) == pytest.approx(mu_table, abs=FRICTION_TOLERANCE)
    assert combine_friction(mu.object, mu.pusher) == pytest.approx(
        mu_pusher, abs=FRICTION_TOLERANCE
    )


def test_defaults():
    mu = per_geometry_friction(friction_table=0.3, friction_pusher=0.6)
    assert (mu.object, mu.table, mu.pusher) == pytest.approx((0.6, 0.2, 0.6))


def test_invalid():
    with pytest.raises(ValueError):
        per_geometry_friction(friction_table=-0.1, friction_pusher=0.5)
