"""A machine gauge for tools/benchmark.py: two fixed workloads that do not depend on the project.

    python tools/gauge.py [--json]

Numbers from two machines differ by 3-5x on this project's kind of laptop; dividing a figure by
the gauge measured in the same run gives one that travels. Both workloads use pydrake and NumPy
only, with every setting written out here (not read from the project's defaults, which may
change), so the gauge stays the same workload when the project changes:

- ``plant``: a bare MultibodyPlant, a 0.8 x 0.4 x 0.07 m, 1.5 kg compliant-hydroelastic box
  resting on a rigid-hydroelastic table, with the contact settings the scenarios' ``plant``
  field had when the gauge was written (10 ms steps, ``hydroelastic_with_fallback``,
  ``lagged``, polygon surfaces; modulus 1e6 Pa, Hunt-Crossley dissipation 5 s/m), simulated
  for ``PLANT_SECONDS``; its factor is simulated seconds per wall second (and per CPU second);
- ``numpy``: ``NUMPY_STEPS`` steps of small-array NumPy and float arithmetic of the kind a
  per-step Python loop does (a 3 x 3 product, a 2 x 2 product with a vector, a dot product,
  hypot and atan2 on scalars); its factor is thousands of steps per wall second.
"""

from __future__ import annotations

import json
import math
import statistics
import sys
import time

import numpy as np

PLANT_SECONDS = 5.0
NUMPY_STEPS = 20000
REPEATS = 3


def plant_gauge(seconds: float = PLANT_SECONDS) -> dict:
    """Simulated s per wall s and per CPU s of the bare box-on-table plant (median of
    ``REPEATS`` runs, each from a fresh context; the diagram is built once)."""
    from pydrake.geometry import (
        AddCompliantHydroelasticProperties,
        AddContactMaterial,
        AddRigidHydroelasticProperties,
        Box,
        ProximityProperties,
    )
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import (
        AddMultibodyPlant,
        CoulombFriction,
        MultibodyPlantConfig,
    )
    from pydrake.multibody.tree import SpatialInertia, UnitInertia
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    config = MultibodyPlantConfig(
        time_step=0.01,
        contact_model="hydroelastic_with_fallback",
        discrete_contact_approximation="lagged",
        contact_surface_representation="polygon",
    )
    plant, _ = AddMultibodyPlant(config, builder)
    table = ProximityProperties()
    AddRigidHydroelasticProperties(properties=table)
    AddContactMaterial(properties=table, friction=CoulombFriction(0.2, 0.2))
    plant.RegisterCollisionGeometry(
        body=plant.world_body(), X_BG=RigidTransform(p=[0.0, 0.0, -0.02]),
        shape=Box(2.0, 1.5, 0.04), name="table", properties=table,
    )
    size, mass = (0.8, 0.4, 0.07), 1.5
    box = plant.AddRigidBody(
        name="box",
        M_BBo_B=SpatialInertia(
            mass=mass, p_PScm_E=np.zeros(3), G_SP_E=UnitInertia.SolidBox(*size)
        ),
    )
    props = ProximityProperties()
    AddCompliantHydroelasticProperties(resolution_hint=0.01, hydroelastic_modulus=1.0e6,
                                       properties=props)
    AddContactMaterial(properties=props, dissipation=5.0, friction=CoulombFriction(0.6, 0.6))
    plant.RegisterCollisionGeometry(
        body=box, X_BG=RigidTransform(), shape=Box(*size), name="box", properties=props
    )
    plant.Finalize()
    diagram = builder.Build()
    walls, cpus = [], []
    for _ in range(REPEATS):
        simulator = Simulator(diagram)
        context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
        plant.SetFreeBodyPose(context, box, RigidTransform(p=[0.0, 0.0, 0.5 * size[2]]))
        simulator.Initialize()
        start, cpu_start = time.perf_counter(), time.process_time()
        simulator.AdvanceTo(seconds)
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu_start)
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    return dict(sim=seconds, wall=wall, cpu=cpu, per_wall=seconds / wall, per_cpu=seconds / cpu)


def numpy_gauge(steps: int = NUMPY_STEPS) -> dict:
    """Thousands of small-array steps per wall and per CPU second (median of ``REPEATS``)."""
    rng = np.random.default_rng(0)
    H = rng.uniform(0.5, 1.5, (3, 3))
    X = np.eye(3)
    J = np.zeros((2, 2))
    v = np.array([0.6, 0.8])
    walls, cpus = [], []
    for _ in range(REPEATS):
        x = 0.0
        start, cpu_start = time.perf_counter(), time.process_time()
        for k in range(steps):
            c, s = math.cos(0.001 * k), math.sin(0.001 * k)
            X[0, 0], X[0, 1], X[1, 0], X[1, 1] = c, -s, s, c
            A = (H @ X).tolist()
            J[0, 0], J[0, 1], J[1, 0], J[1, 1] = A[0][0], A[0][1], A[1][0], A[1][1]
            d = J @ v
            n = math.sqrt(d.dot(d))
            x += float(np.hypot(A[0][2], A[1][2])) + float(np.arctan2(d[1] / n, d[0] / n))
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu_start)
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    return dict(steps=steps, wall=wall, cpu=cpu, per_wall=steps / wall / 1e3,
                per_cpu=steps / cpu / 1e3, checksum=x)


def gauge() -> dict:
    """Both gauges: ``{"plant": plant_gauge(), "numpy": numpy_gauge()}``."""
    return {"plant": plant_gauge(), "numpy": numpy_gauge()}


def mean_gauge(gauges: list[dict]) -> dict:
    """The mean of several :func:`gauge` results (each factor averaged), e.g. one measured
    before and one after a benchmark: the gauge that benchmark's figures are divided by."""
    out = {}
    for part in ("plant", "numpy"):
        rows = [g[part] for g in gauges]
        out[part] = {key: statistics.fmean(r[key] for r in rows)
                     for key in rows[0] if key != "checksum"}
    return out


def gauge_lines(g: dict) -> list[str]:
    """The gauge table of BENCHMARKS.md."""
    p, n = g["plant"], g["numpy"]
    return [
        "| gauge | workload | wall (s) | factor (wall) | factor (CPU) |",
        "|---|---|---|---|---|",
        f"| plant | box resting on the table, hydroelastic, {p['sim']:.0f} s simulated "
        f"| {p['wall']:.3f} | {p['per_wall']:.1f} sim s / s | {p['per_cpu']:.1f} sim s / s |",
        f"| numpy | {n['steps']} small-array steps | {n['wall']:.3f} "
        f"| {n['per_wall']:.1f} k steps / s | {n['per_cpu']:.1f} k steps / s |",
    ]


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    g = gauge()
    print(json.dumps(g) if "--json" in args else "\n".join(gauge_lines(g)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
