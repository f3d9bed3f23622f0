"""The stability report of :mod:`pushviz_drake.core.stability_analysis` as a text table."""

from __future__ import annotations

import math

import numpy as np

from pushviz_drake.core.stability_conditions import StabilityReport


def format_stability_report(report: StabilityReport) -> str:
    """``report`` as a readable multi-line table (what ``pushviz check-gains`` prints)."""
    L = report.settings.length_unit
    unit = {1.0: "m", 1e-2: "cm", 1e-3: "mm"}.get(L, f"({L:g} m)")
    g = report.gains
    ref = report.reference
    lines = [
        f"Stability check ({report.source}, {report.num_samples} samples)",
        f"  gains: k_rho = {g.k_rho:g}, k_alpha = {g.k_alpha:g}, k_phi = {g.k_phi:g}; "
        f"lengths in {unit} (v [px/s] applied as {unit}/s); phi split: "
        f"{report.settings.phi_split}"
        + (
            f" (phi_0 = {math.degrees(report.settings.phi_0):g} deg, "
            f"phi_bar_0 = {math.degrees(report.settings.phi_bar_0):g} deg)"
            if report.settings.phi_split == "paper"
            else ""
        ),
        "",
        "  Bounds (9)-(12)            min          max" + ("     paper min    paper max"
                                                        if ref else ""),
    ]
    names = {"T_rho": f"T_rho   [px/{unit}]", "T_alpha": "T_alpha [-]",
             "T_phi": "T_phi   [-]", "T_0": f"T_0     [rad/{unit}]"}
    for key, title in names.items():
        lo, hi = getattr(report.bounds, key)
        row = f"  {title:<22}{lo:>10.4g}   {hi:>10.4g}"
        if ref:
            rlo, rhi = getattr(ref.bounds, key)
            row += f"   {rlo:>10.4g}   {rhi:>10.4g}"
        lines.append(row)
    T = report.T_worst
    lines += [
        "",
        "  Worst case of (26): T_rho = {T_rho:.4g}, T_alpha = {T_alpha:.4g}, "
        "T_phi = {T_phi:.4g}, T_0 = {T_0:.4g}".format(**T),
        "  A (28) = " + _fmt_matrix(report.A, indent=11),
    ]
    if report.P_numeric is not None:
        lines.append("  P (solve_lyapunov) = " + _fmt_matrix(report.P_numeric, indent=23))
        lines.append(
            f"    lambda_max = {report.lambda_max_P_worst:.4g}; "
            f"residual |A'P + PA + I| = {report.residual_numeric:.2e}"
        )
    else:
        lines.append("  P: not computed, (29) fails at the worst case (A is not Hurwitz)")
    if report.P_printed is not None:
        lines.append(
            f"  P printed (31): lambda_max = "
            f"{float(np.linalg.eigvalsh(report.P_printed).max()):.4g}; "
            f"residual = {report.residual_printed:.2e}"
        )
    lam = (f"{report.lambda_max_P:.4g}" if np.isfinite(report.lambda_max_P)
           else "inf (A is not Hurwitz at some corner of the box)")
    lines.append(
        f"  lambda_max(P) over the bounds box (used in (30)) = {lam}"
        + (f"   (paper: {ref.lambda_max_P:g})" if ref else "")
    )
    ev = ", ".join(_fmt_complex(e) for e in report.eigenvalues)
    lines += [
        f"  Eigenvalues (48) at the worst case: {ev}",
        f"  (45) inputs: rho_bar_+ = {report.rho_bar_plus:.4g} px, r_bar = {report.r_bar:.4g} px,"
        f" epsilon_alpha = {report.settings.epsilon_alpha:.4g} rad"
        f" ({math.degrees(report.settings.epsilon_alpha):.3g} deg)",
        "",
        f"  {'condition':<10}{'inequality':<52}{'lhs':>10}{'rhs':>11}{'margin':>11}  ok",
    ]
    for c in report.conditions:
        lines.append(
            f"  {c.label:<10}{c.expression:<52}{c.lhs:>10.4g}{c.rhs:>11.4g}"
            f"{c.margin:>11.4g}  {'yes' if c.satisfied else 'NO'}"
        )
    lines.append("")
    lines.append(
        "  all conditions hold" if report.all_satisfied
        else "  failing: " + ", ".join(report.failed)
    )
    lines += [f"  note: {n}" for n in report.notes]
    if ref and ref.note:
        lines.append(f"  paper: {ref.note}")
    return "\n".join(lines)


def _fmt_matrix(M: np.ndarray, indent: int) -> str:
    rows = ["[" + "  ".join(f"{v:>10.4g}" for v in row) + "]" for row in np.asarray(M)]
    return ("\n" + " " * indent).join(rows)


def _fmt_complex(z: complex) -> str:
    z = complex(z)
    if abs(z.imag) < 1e-12:
        return f"{z.real:.4g}"
    return f"{z.real:.4g}{'+' if z.imag >= 0 else '-'}{abs(z.imag):.4g}j"
