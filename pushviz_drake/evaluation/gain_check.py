"""The paper's gain conditions for one scenario, checked by ``pushviz run`` before it simulates.

:func:`check_scenario_gains` evaluates the conditions of Sec. 3.3-3.4 with
:func:`pushviz_drake.core.stability_analysis.analyze_run`, the analysis behind ``pushviz check-gains
--mode run``, for the scenario's gains, camera and task. It uses the ground-truth camera: an
analysis of the set-up, never an input of the (uncalibrated) controller.

Choices (each also a ``check-gains`` option):

* Workspace: the image states along the closed-loop run of the unicycle (7) under (24)-(25)
  from ``object.initial_pose`` to ``object.target_pose``, seen through the scenario's camera in
  the plane of the object's top face (where its markers are). That is the image region the
  object moves through under the law, and how the paper's Sec. 3.5 obtains its bounds
  ("simulated results using the proposed control law"). The bounds (9)-(12) are taken over it.
* Length unit: ``controller.speed_scale`` (v [px/s] is sent as ``speed_scale`` m/s per px/s,
  so T_rho is in px per ``speed_scale`` metres; 1 mm for the paper's Kheperas).
* phi split: ``offset`` (see :mod:`pushviz_drake.core.stability_bounds`). The paper's literal (22)
  uses, where |phi| < phi_0, the local stretch ratio of the camera (about 1.6 for the examples'
  45 deg camera) as T_phi, which then dominates T_phi^max and fails (26) for the paper's own
  gains along the whole run; the offset split gives the exact decomposition of (21).
* (45): r = the footprint's smallest centre-to-edge distance, the shortest lever arm a pushing
  point can have; rho_bar_+ = the start's image distance; epsilon_alpha = 5 deg.

Counted conditions: (9)-(11), (26), (29), (45), (46) (:data:`CHECKED`). Condition (30) is not
counted: it fails for every choice of gains (lambda_max(P) >= p22 of (31) gives
4 k_rho T_rho lambda_max(P) > 2; proof in :mod:`pushviz_drake.core.stability_conditions`), so
it carries no information about a scenario's gains.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.camera_model import plane_to_image_homography
from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.polygon import edge_distances
from pushviz_drake.core.stability_analysis import analyze_run
from pushviz_drake.core.stability_bounds import AnalysisSettings, PlanarPose
from pushviz_drake.core.stability_conditions import Condition, StabilityReport
from pushviz_drake.scenario import Scenario

#: Conditions that make the check fail.
CHECKED = ("(9)-(11)", "(26)", "(29)", "(45)", "(46)")
#: epsilon_alpha of (45) (deg), as ``check-gains``.
EPSILON_ALPHA_DEG = 5.0


@dataclass(frozen=True)
class GainCheck:
    """Outcome of :func:`check_scenario_gains`.

    report: the full StabilityReport (None when the analysis could not run); failing: the
    counted conditions that do not hold; error: why the analysis could not run ("" if it ran).
    """

    report: StabilityReport | None
    failing: tuple[Condition, ...]
    error: str = ""

    @property
    def ok(self) -> bool:
        return not self.error and not self.failing

    def summary(self) -> str:
        """One line: which conditions fail, with their margins (lhs - rhs), or the error."""
        if self.error:
            return f"the stability conditions could not be evaluated: {self.error}"
        if not self.failing:
            return "the gains satisfy " + ", ".join(CHECKED)
        g = self.report.gains
        failing = ", ".join(f"{c.label} (margin {c.margin:.3g})" for c in self.failing)
        return (
            f"gains k_rho = {g.k_rho:g}, k_alpha = {g.k_alpha:g}, k_phi = {g.k_phi:g} fail "
            f"{failing} along the closed-loop run from object.initial_pose to "
            "object.target_pose (see pushviz_drake.evaluation.gain_check)"
        )


def push_radius(footprint: np.ndarray) -> float:
    """The smallest distance (m) from the footprint's centroid (the origin) to an edge."""
    return float(edge_distances(np.asarray(footprint, dtype=float), np.zeros(2)).min())


def check_scenario_gains(scenario: Scenario) -> GainCheck:
    """Evaluate (9)-(11), (26), (29), (45), (46) for ``scenario`` (see the module docstring)."""
    from pushviz_drake.scene.camera import pinhole_camera  # noqa: PLC0415
    from pushviz_drake.scene.object_model import footprint_vertices  # noqa: PLC0415

    o, k = scenario.object, scenario.controller
    gains = Gains(k_rho=k.k_rho, k_alpha=k.k_alpha, k_phi=k.k_phi)
    start, target = (
        PlanarPose(p.x, p.y, math.radians(p.yaw_deg))
        for p in (o.initial_pose, o.target_pose)
    )
    try:
        H = plane_to_image_homography(pinhole_camera(scenario), plane_z=o.height)
        settings = AnalysisSettings(
            length_unit=k.speed_scale, phi_split="offset",
            epsilon_alpha=math.radians(EPSILON_ALPHA_DEG),
            push_radius=push_radius(footprint_vertices(o)),
        )
        report, _ = analyze_run(H, start, target, gains, settings)
    except ValueError as e:
        return GainCheck(report=None, failing=(), error=str(e))
    failing = tuple(c for c in report.conditions if c.label in CHECKED and not c.satisfied)
    return GainCheck(report=report, failing=failing)
