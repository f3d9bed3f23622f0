"""Contact modelling: hydroelastic properties and friction (the plant's own settings are the
Scenario's ``plant`` field).

Contact model
-------------
Hydroelastic contact. The pushed object is a *compliant* hydroelastic body; the table and the
pushers (Khepera bodies, arm tool tips) are *rigid* hydroelastic bodies: object-table and
object-pusher contact are both compliant-rigid, and pusher-pusher contact (rigid-rigid) falls
back to point contact (the contact model ``hydroelastic_with_fallback``, the default of the
Scenario's ``plant`` field, rather than strict ``hydroelastic``, so that a geometry added
later without hydroelastic properties falls back to point contact instead of throwing
mid-simulation; every geometry in this scene has hydroelastic properties). The pushers float
:data:`PUSHER_CLEARANCE` above the table, so they never touch it (their weight is carried by
their planar joints); pusher-table collisions are filtered out altogether
(:func:`exclude_collisions`).

Parameters (see :data:`OBJECT_HYDROELASTIC_MODULUS` and friends):

- Hydroelastic modulus 1e6 Pa for the object: hard rubber, so a ~3 N push presses a pusher
  below a millimetre into a box face, while the contact patch is still centimetres wide and
  resolved by several elements, which gives a smooth contact force and normal as the pusher
  rolls along a face. Resting on the table the box sinks ~2 um. Stiffer values change nothing
  visible at these forces but make the patch (and so the contact torque) noisier.
- Rigid pushers, surface mesh resolution hint 8 mm. A 16 mm hint (a 26-sided prism for the
  Khepera's 13 cm cylinder) was measured as a speed lever and not taken: on the Fig. 12
  projected run its CPU saving was within the machine's noise (0.84x open loop, 0.94-1.06x
  closed loop), and it moved the final poses of the paper-like 20's unparked runs further
  from the fine reference (up to 8.2 mm, against 4.7 mm at 8 mm; docs/convergence.md).
  Compliant pushers (same modulus) were
  tried first: compliant-compliant patches cost a tet-tet intersection per step, and on the
  Fig. 12 closed loop (projected mode) the run took 6.7 s against 5.0 s with rigid pushers,
  ending at the same pose (4.887 mm against 4.889 mm from the target). A Khepera's shell and
  an arm's finger are hard plastic and metal, far stiffer than the box's contact layer.
- Hunt-Crossley dissipation 5 s/m (used by the ``lagged`` approximation): impacts at the 0.1 m/s
  approach speed are damped within a few steps, so a pusher arriving at a face does not bounce
  off it; static resting forces are unaffected.

Friction
--------
Drake gives each geometry its own Coulomb coefficient and combines a pair as
mu = 2 mu1 mu2 / (mu1 + mu2) (:func:`combine_friction`). :func:`per_geometry_friction` chooses
per-geometry values so that the *effective* object-table coefficient equals
``object.friction_table`` and the effective object-pusher coefficient equals
``object.friction_pusher``. Static and dynamic coefficients are equal (the discrete SAP-family
solvers use only the dynamic one).

Discrete solver
---------------
``DiscreteContactApproximation.kLagged`` with the scenario's time step (10 ms by default; both
are the Scenario's ``plant`` field, a ``MultibodyPlantConfig``): a
convex SAP-family approximation with Hunt-Crossley dissipation that treats the stiff compliant
contacts and the implicit PD drive servos implicitly, so nothing goes unstable at 10 ms.
Measured on the 3 s straight two-robot push of ``tests/scene/test_push_physics.py`` (2-core
machine, CPU-time rates, simulated s per s): ``lagged`` 1.9x, box yaw 8e-6 deg, lateral drift
3e-8 m; ``similar`` 1.7x, yaw 2.6e-3 deg, drift 8.5e-5 m; ``sap`` 1.9x, yaw 2.4e-3 deg, drift
4.6e-5 m; forward travel equal to 0.3 mm in all three. ``lagged`` is as fast and keeps the
symmetric push symmetric best. With ``lagged``, 5 ms steps give the same trajectory (to
1e-6 m) at ~4x real time, 1 ms steps ~1x; on the Fig. 12 closed loop 5 ms and 2 ms end at
the same pose (0.5 cm, 0.007 deg from the target), 3.9x and 1.9x real time (projected mode).
10 ms steps end the Fig. 12 and Fig. 13 closed loops at the same pose as 5 ms (0.49 cm;
0.007 and 0.005 deg; convergence at 48.7 s in both) 1.75x faster, and every closed-loop
test start parks with them. Quasi-static pushing at <= 10 cm/s needs no finer step.

Output ports: ``use_sampled_output_ports: false``. Sampled ports make the plant an
unrestricted-update system that stores its outputs (contact results included) at every step;
computed on demand, the step is a plain discrete update and only what a system reads is
computed (the camera's body poses once a frame; the dual arm's contact probe reads the
contact results of the step it is logged at, which the step itself computed). On the Fig. 12
projected run: 0.87x the CPU, the final pose 2 um from the sampled run's.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Hydroelastic modulus (Pa) of the pushed object.
OBJECT_HYDROELASTIC_MODULUS = 1.0e6
#: Resolution hint (m) of the pushers' rigid cylinder surface meshes (see the module notes;
#: ``tools/convergence.py`` runs its fine reference at 4 mm).
PUSHER_RESOLUTION_HINT = 0.008
#: Hunt-Crossley dissipation (s/m) of the compliant bodies.
HUNT_CROSSLEY_DISSIPATION = 5.0
#: Gap (m) between a pusher's bottom face and the table top.
PUSHER_CLEARANCE = 0.001


def combine_friction(mu1: float, mu2: float) -> float:
    """Drake's combination of two geometries' Coulomb coefficients: 2 mu1 mu2 / (mu1 + mu2)."""
    if mu1 + mu2 == 0.0:
        return 0.0
    return 2.0 * mu1 * mu2 / (mu1 + mu2)


def _partner(mu_own: float, mu_effective: float) -> float:
    """The coefficient mu2 with combine_friction(mu_own, mu2) == mu_effective."""
    if mu_effective == 0.0:
        return 0.0
    if 2.0 * mu_own <= mu_effective:
        raise ValueError("no partner coefficient: mu_own must exceed mu_effective / 2")
    return mu_effective * mu_own / (2.0 * mu_own - mu_effective)


@dataclass(frozen=True)
class FrictionCoefficients:
    """Per-geometry Coulomb coefficients (static = dynamic)."""

    object: float
    table: float
    pusher: float


def per_geometry_friction(*, friction_table: float, friction_pusher: float) -> FrictionCoefficients:
    """Per-geometry coefficients giving the requested *effective* pair coefficients.

    The object takes mu_o = max(friction_table, friction_pusher) (any mu_o > max / 2 works; this
    choice keeps every coefficient in [min, max] of the inputs, so none is extreme), and the
    table and pushers take the partner values solving 2 mu_o mu / (mu_o + mu) = target, i.e.
    mu = target mu_o / (2 mu_o - target). With the defaults (0.3, 0.6): object 0.6, table 0.2,
    pusher 0.6. The pusher-pusher pair then has mu = pusher coefficient.
    """
    if friction_table < 0 or friction_pusher <= 0:
        raise ValueError("friction_table must be >= 0 and friction_pusher > 0")
    mu_object = max(friction_table, friction_pusher)
    return FrictionCoefficients(
        object=mu_object,
        table=_partner(mu_object, friction_table),
        pusher=_partner(mu_object, friction_pusher),
    )


def coulomb_friction(mu: float):
    """pydrake ``CoulombFriction`` with static = dynamic = ``mu``."""
    from pydrake.multibody.plant import CoulombFriction  # noqa: PLC0415

    return CoulombFriction(static_friction=mu, dynamic_friction=mu)


def _compliant_properties(*, modulus: float, resolution_hint: float, mu: float):
    from pydrake.geometry import (  # noqa: PLC0415
        AddCompliantHydroelasticProperties,
        AddContactMaterial,
        ProximityProperties,
    )

    props = ProximityProperties()
    AddCompliantHydroelasticProperties(
        resolution_hint=resolution_hint, hydroelastic_modulus=modulus, properties=props
    )
    AddContactMaterial(
        properties=props, dissipation=HUNT_CROSSLEY_DISSIPATION, friction=coulomb_friction(mu)
    )
    return props


def object_proximity_properties(*, friction):
    """Compliant hydroelastic properties of the object (``friction``: per-geometry mu)."""
    return _compliant_properties(
        modulus=OBJECT_HYDROELASTIC_MODULUS,
        resolution_hint=0.01,  # ignored for Box and Convex
        mu=float(friction),
    )


def pusher_proximity_properties(*, friction):
    """Rigid hydroelastic properties of a pusher's cylinder (``friction``: per-geometry mu)."""
    from pydrake.geometry import (  # noqa: PLC0415
        AddContactMaterial,
        AddRigidHydroelasticProperties,
        ProximityProperties,
    )

    props = ProximityProperties()
    AddRigidHydroelasticProperties(resolution_hint=PUSHER_RESOLUTION_HINT, properties=props)
    AddContactMaterial(
        properties=props,
        dissipation=HUNT_CROSSLEY_DISSIPATION,
        friction=coulomb_friction(float(friction)),
    )
    return props


def table_proximity_properties(*, friction):
    """Rigid hydroelastic properties of the table."""
    from pydrake.geometry import (  # noqa: PLC0415
        AddContactMaterial,
        AddRigidHydroelasticProperties,
        ProximityProperties,
    )

    props = ProximityProperties()
    AddRigidHydroelasticProperties(properties=props)
    AddContactMaterial(properties=props, friction=coulomb_friction(float(friction)))
    return props


def exclude_collisions(plant, scene_graph, bodies_a, bodies_b) -> None:
    """Filter out collisions between the geometries of ``bodies_a`` and those of ``bodies_b``
    (after ``plant.Finalize()``)."""
    from pydrake.geometry import CollisionFilterDeclaration  # noqa: PLC0415

    set_a = plant.CollectRegisteredGeometries(bodies=list(bodies_a))
    set_b = plant.CollectRegisteredGeometries(bodies=list(bodies_b))
    scene_graph.collision_filter_manager().Apply(
        declaration=CollisionFilterDeclaration().ExcludeBetween(set_A=set_a, set_B=set_b)
    )
