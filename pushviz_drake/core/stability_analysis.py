"""The stability analysis of Sec. 3.2-3.5 end to end: samples -> bounds -> conditions.

:func:`analyze_workspace` samples a box of object poses, :func:`analyze_run` takes the samples
along the closed-loop run from a start pose (the paper's Sec. 3.5); both return a
:class:`~pushviz_drake.core.stability_conditions.StabilityReport`. The choices behind the
samples are in :mod:`pushviz_drake.core.stability_bounds`, those behind the conditions in
:mod:`pushviz_drake.core.stability_conditions`. An analysis tool: it uses the ground-truth
camera and must not be used by the controller.
"""

from __future__ import annotations

import math

import numpy as np

from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.stability_bounds import (
    AnalysisSettings,
    PlanarPose,
    StateSamples,
    Workspace,
    forward_motion_mask,
    sample_workspace,
    state_samples,
    t_bounds,
)
from pushviz_drake.core.stability_conditions import (
    PaperReference,
    StabilityReport,
    condition_29_pointwise,
    report_from_bounds,
)
from pushviz_drake.core.stability_run import ClosedLoopRun, run_samples, simulate_closed_loop


def _sample_notes(samples: StateSamples, settings: AnalysisSettings) -> list[str]:
    notes = []
    flips = int(np.sum(samples.phi * samples.phi_bar < 0.0))
    if settings.phi_split == "paper":
        counts = np.bincount(samples.case, minlength=4)
        notes.append(
            f"(22)-(23) cases: {counts[0]} regular, {counts[1]} singular (|phi| < phi_0, "
            f"|phi_bar| >= phi_bar_0), {counts[2]} both below threshold, {counts[3]} with "
            f"|phi| >= phi_0 but |phi_bar| < phi_bar_0 (not covered by the paper)"
        )
        notes.append(
            f"a-priori bounds of Sec. 3.2: T_phi in [phi_bar_0/pi, pi/phi_0] = "
            f"[{settings.phi_bar_0 / math.pi:.3g}, {math.pi / settings.phi_0:.3g}]; the table "
            "uses the sampled bounds"
        )
        if counts[1] == 0:
            notes.append("no singular sample, so T_0 = 0 everywhere by (23)")
        regular = samples.T_phi[(samples.case == 0) | (samples.case == 3)]
        regular = regular[np.isfinite(regular)]
        if regular.size:
            notes.append(
                f"T_phi over |phi| >= phi_0 only: [{regular.min():.4g}, {regular.max():.4g}]; "
                "the rest is the (22) 'phi = 0' value sigma_max/sigma_min of the local "
                "Jacobian"
            )
    notes.append(f"{flips} samples have phi_bar and phi of opposite signs")
    return notes


def evaluate(
    samples: StateSamples,
    gains: Gains,
    *,
    settings: AnalysisSettings = AnalysisSettings(),
    rho_bar_plus: float | None = None,
    source: str = "samples",
    notes: tuple[str, ...] = (),
    reference: PaperReference | None = None,
) -> StabilityReport:
    """Bounds (9)-(12) of ``samples`` and every condition, as a StabilityReport.

    rho_bar_plus (px) for (45): ``settings.rho_bar_plus``, else this argument, else the largest
    sampled rho_bar.
    """
    b = t_bounds(samples)
    return report_from_bounds(
        b, gains, settings=settings,
        rho_bar_plus=next(
            v for v in (settings.rho_bar_plus, rho_bar_plus, float(samples.rho_bar.max()))
            if v is not None
        ),
        source=source, num_samples=len(samples),
        extra_conditions=(condition_29_pointwise(samples, gains),),
        notes=tuple(_sample_notes(samples, settings)) + tuple(notes), reference=reference,
    )


def analyze_workspace(
    H: np.ndarray,
    workspace: Workspace,
    gains: Gains,
    settings: AnalysisSettings = AnalysisSettings(),
    *,
    reference: PaperReference | None = None,
) -> StabilityReport:
    """Sample the workspace (:func:`sample_workspace`) and evaluate all conditions."""
    samples = sample_workspace(H, workspace, settings)
    rho_bar_plus = None
    if workspace.start is not None:
        s = workspace.start
        t = workspace.target
        rho_bar_plus = float(state_samples(H, [s.x, s.y], [t.x, t.y], s.yaw, t.yaw).rho_bar[0])
    kept = f", {len(samples)} of {settings.num_samples} kept by (42)" if settings.forward_only \
        else ""
    return evaluate(
        samples, gains, settings=settings, rho_bar_plus=rho_bar_plus,
        source=f"workspace x {list(workspace.x_range)} m, y {list(workspace.y_range)} m, yaw "
        f"[{math.degrees(workspace.yaw_range[0]):g}, {math.degrees(workspace.yaw_range[1]):g}]"
        f" deg; seed {settings.seed}{kept}",
        reference=reference,
    )


def analyze_run(
    H: np.ndarray,
    start: PlanarPose,
    target: PlanarPose,
    gains: Gains,
    settings: AnalysisSettings = AnalysisSettings(),
    *,
    reference: PaperReference | None = None,
    dt: float = 0.02,
    t_final: float = 600.0,
) -> tuple[StabilityReport, ClosedLoopRun]:
    """Bounds along the closed-loop run from ``start`` (the paper's "simulated results").

    The run is :func:`simulate_closed_loop` (Euler step ``dt`` s up to ``t_final`` s); every
    step is one sample. rho_bar_+ of (45) is rho_bar at the start unless set in ``settings``.
    Raises ValueError when the run has fewer than two steps (start already at the target).
    """
    run = simulate_closed_loop(
        H, gains, start, target, length_unit=settings.length_unit, dt=dt, t_final=t_final
    )
    if len(run.t) < 2:
        raise ValueError("the closed-loop run stopped at once: is the start at the target?")
    samples = run_samples(H, run, settings)
    r = settings.push_radius / settings.length_unit  # L; v [px/s] is a speed in L/s
    within_43 = np.abs(run.omega) <= run.v / r
    notes = (
        f"run: beta = {math.degrees(run.beta):.4g} deg (select_motion_direction), "
        f"{'converged' if run.converged else 'NOT converged'} at t = {run.t[-1]:.4g} s, "
        f"min v = {run.v.min():.3g} px/s",
        f"along the run |omega| <= v/r (43) held at {100.0 * within_43.mean():.1f}% of steps "
        f"(r = {settings.push_radius:g} m)",
        f"(42) held at {100.0 * forward_motion_mask(samples).mean():.1f}% of steps",
    )
    report = evaluate(
        samples, gains, settings=settings, rho_bar_plus=float(samples.rho_bar[0]),
        source=f"closed-loop run from ({start.x:g} m, {start.y:g} m, "
        f"{math.degrees(start.yaw):g} deg), Euler dt = {dt:g} s",
        notes=notes, reference=reference,
    )
    return report, run
