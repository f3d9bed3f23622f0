"""The gain conditions of Sec. 3.3-3.5 on the bounds (9)-(12) of the distortion factors T.

Given sampled bounds (:class:`~pushviz_drake.core.stability_bounds.TBounds`), build A (28)
and P (31) at the worst case and check conditions (9)-(11) (positivity), (26), (29), (30),
(45), (46) and the eigenvalues (48); the result is a :class:`StabilityReport` (printed by
:func:`pushviz_drake.evaluation.stability_report.format_stability_report`).

Worst cases and choices
-----------------------
* Ratios are skipped (not counted in the bounds) where their denominator is below
  ``RATIO_DENOMINATOR_MIN`` (rho, |alpha|, |phi| ~ 0); their limits are finite and are approached
  by neighbouring samples.
* With ``forward_only`` (default) only samples satisfying (42) in the image are kept: the
  direction to push is chosen so that (42) holds and the paper states it keeps holding.
* A (28) and the P shown use the worst case of (26): T_rho^max, T_alpha^min, T_phi^max and the
  T_0 bound of larger magnitude. lambda_max(P) in (30) is the largest over the 16 corners of the
  bounds box (P is not monotone in T), with P from :func:`solve_lyapunov` (exact). The printed
  (31) is reported next to it with its residual (its p12, p13 are wrong when T_0 != 0).
* (45): rho_bar_+ is the image distance of the start pose (``Workspace.start``; for a run, its
  first sample) unless given; without a start it is the largest sampled rho_bar (optimistic).
  r_bar = T_rho^max r with r = ``push_radius`` (the largest image lever arm, the worst case),
  and T_rho^min in the numerator; epsilon_alpha = ``epsilon_alpha`` (default 5 deg).
* (29) is checked at every sample with that sample's T (a frozen-T reading); (26) is its worst
  case over the bounds box, so (26) implies (29).

Condition (30) can never hold
-----------------------------
lambda_max(P) is at least the diagonal entry p22 of (31) (which does not involve T_0 and is
exact), and with a = T_alpha k_alpha, p = T_phi k_phi, r = T_rho k_rho, N = a - p - r > 0:
4 k_rho T_rho p22 = 2 (a^2 + p^2 + p r) / (p N) > 2 a^2 / (p N) > 2, since p < a and N < a.
So 1 > 4 k_rho T_rho^max lambda_max(P) fails for every gain and every T, and the paper's
lambda_max(P) = 0.733 of Sec. 3.5 cannot come from (31) with its printed bounds (any T in its
box gives lambda_max(P) > 100). We report (30) as computed; see
:func:`lambda_max_P_lower_bound`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.lyapunov import lyapunov_matrix, solve_lyapunov, system_matrix
from pushviz_drake.core.stability_bounds import AnalysisSettings, StateSamples, TBounds


@dataclass(frozen=True)
class Condition:
    """One checked inequality ``lhs rel rhs``; margin = lhs - rhs (positive = satisfied)."""

    label: str
    expression: str
    lhs: float
    relation: str
    rhs: float
    group: str

    @property
    def margin(self) -> float:
        return self.lhs - self.rhs

    @property
    def satisfied(self) -> bool:
        m = self.margin
        return bool(np.isfinite(m) and (m > 0.0 if self.relation == ">" else m >= 0.0))


def condition_26(b: TBounds, g: Gains) -> Condition:
    """(26): T_alpha^min k_alpha - (T_phi^max k_phi + T_rho^max k_rho) > 0 (Theorem 1)."""
    return Condition(
        "(26)", "Ta_min ka > Tp_max kp + Tr_max kr",
        b.T_alpha[0] * g.k_alpha, ">", b.T_phi[1] * g.k_phi + b.T_rho[1] * g.k_rho, "stability",
    )


def condition_29_pointwise(samples: StateSamples, g: Gains) -> Condition:
    """(29) at every sample: min_i (T_alpha k_alpha - T_phi k_phi - T_rho k_rho) > 0."""
    N = samples.T_alpha * g.k_alpha - samples.T_phi * g.k_phi - samples.T_rho * g.k_rho
    N = N[np.isfinite(N)]
    return Condition(
        "(29)", "min over samples of N (32)", float(N.min()) if N.size else math.nan, ">", 0.0,
        "stability",
    )


def lambda_max_P_over_box(b: TBounds, g: Gains) -> float:
    """Largest lambda_max(P) over the 16 box corners, P from solve_lyapunov (inf if A is not
    Hurwitz at a corner, i.e. (29) fails there)."""
    worst = 0.0
    for T in b.corners():
        a, p, r = T["T_alpha"] * g.k_alpha, T["T_phi"] * g.k_phi, T["T_rho"] * g.k_rho
        if not a - p - r > 0.0:
            return math.inf
        P = solve_lyapunov(system_matrix(**g.as_kwargs(), **T))
        worst = max(worst, float(np.linalg.eigvalsh(P).max()))
    return worst


def condition_30(b: TBounds, g: Gains, lambda_max_P: float) -> Condition:
    """(30): 1 > 4 k_rho T_rho^max lambda_max(P) (Theorem 2)."""
    return Condition(
        "(30)", "1 > 4 kr Tr_max lmax(P)", 1.0, ">", 4.0 * g.k_rho * b.T_rho[1] * lambda_max_P,
        "stability",
    )


def condition_45(
    b: TBounds, g: Gains, *, rho_bar_plus: float, r_bar: float, epsilon_alpha: float
) -> Condition:
    """(45): eps_a (T_rho^min k_rho rho_bar_+ / r_bar - k_alpha) >= pi/2 |2 k_phi - k_alpha|."""
    return Condition(
        "(45)", "ea (Tr_min kr rb+ / r_bar - ka) >= pi/2 |2kp - ka|",
        epsilon_alpha * (b.T_rho[0] * g.k_rho * rho_bar_plus / r_bar - g.k_alpha), ">=",
        0.5 * math.pi * abs(2.0 * g.k_phi - g.k_alpha), "angular speed",
    )


def condition_46(b: TBounds, g: Gains) -> Condition:
    """(46): 2 (k_rho T_rho^min + k_phi T_phi^min) > k_alpha T_alpha^max (Prop. 2)."""
    return Condition(
        "(46)", "2 (kr Tr_min + kp Tp_min) > ka Ta_max",
        2.0 * (g.k_rho * b.T_rho[0] + g.k_phi * b.T_phi[0]), ">", g.k_alpha * b.T_alpha[1],
        "angular speed",
    )


def condition_positive_T(b: TBounds) -> Condition:
    """(9)-(11): T_rho^min, T_alpha^min, T_phi^min > 0 (the premise of Prop. 1)."""
    return Condition(
        "(9)-(11)", "min(Tr_min, Ta_min, Tp_min) > 0",
        min(b.T_rho[0], b.T_alpha[0], b.T_phi[0]), ">", 0.0, "stability",
    )


def eigenvalues_48(T: dict[str, float], g: Gains) -> np.ndarray:
    """(48): lambda_rho = -k_rho T_rho, lambda_{alpha,phi} = (-N -+ sqrt(N^2 - 4 kr Tr kp Tp))/2."""
    a, p, r = T["T_alpha"] * g.k_alpha, T["T_phi"] * g.k_phi, T["T_rho"] * g.k_rho
    N = a - p - r  # (32)
    root = np.sqrt(complex(N * N - 4.0 * r * p))
    return np.array([-r, (-N - root) / 2.0, (-N + root) / 2.0])


def lyapunov_residual(A: np.ndarray, P: np.ndarray) -> float:
    """max |A^T P + P A + I|."""
    return float(np.max(np.abs(A.T @ P + P @ A + np.eye(len(A)))))


def lambda_max_P_lower_bound(T: dict[str, float], g: Gains) -> float:
    """p22 of (31), a lower bound of lambda_max(P) (a diagonal entry), independent of T_0.

    It shows that (30) can never hold: 4 k_rho T_rho p22 = 2 (a^2 + p^2 + p r) / (p N) > 2
    with a = T_alpha k_alpha, p = T_phi k_phi, r = T_rho k_rho, N = a - p - r, because
    p N < a^2 when (29) holds.
    """
    a, p, r = T["T_alpha"] * g.k_alpha, T["T_phi"] * g.k_phi, T["T_rho"] * g.k_rho
    N = a - p - r
    return (a * a + p * p + p * r) / (2.0 * p * r * N)


# --------------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PaperReference:
    """Numbers printed in a paper section, shown next to ours in the printed report."""

    bounds: TBounds
    lambda_max_P: float
    note: str = ""


@dataclass(frozen=True, eq=False)
class StabilityReport:
    """Bounds, matrices and conditions of Sec. 3.2-3.5 for one set of samples.

    bounds: sampled (9)-(12). T_worst: the worst case of (26) (A, P and (48) are at it).
    A: (28). P_numeric: solve_lyapunov(A); P_printed: (31) (None when (29) fails at T_worst).
    residual_*: max |A^T P + P A + I|. lambda_max_P: largest over the bounds box (for (30)).
    eigenvalues: (48) at T_worst. conditions: the checks; notes: counts and choices.
    """

    source: str
    gains: Gains
    settings: AnalysisSettings
    num_samples: int
    bounds: TBounds
    T_worst: dict[str, float]
    A: np.ndarray
    P_numeric: np.ndarray | None
    P_printed: np.ndarray | None
    residual_numeric: float
    residual_printed: float
    lambda_max_P: float
    lambda_max_P_worst: float
    eigenvalues: np.ndarray
    rho_bar_plus: float
    r_bar: float
    conditions: tuple[Condition, ...]
    notes: tuple[str, ...] = ()
    reference: PaperReference | None = field(default=None)

    @property
    def all_satisfied(self) -> bool:
        """Whether every condition holds."""
        return all(c.satisfied for c in self.conditions)

    @property
    def failed(self) -> tuple[str, ...]:
        """Labels of the conditions that do not hold."""
        return tuple(c.label for c in self.conditions if not c.satisfied)

    def condition(self, label: str) -> Condition:
        """The condition with this label, e.g. "(26)"."""
        for c in self.conditions:
            if c.label == label:
                return c
        raise KeyError(label)


def report_from_bounds(
    b: TBounds,
    gains: Gains,
    *,
    settings: AnalysisSettings = AnalysisSettings(),
    rho_bar_plus: float,
    source: str = "bounds",
    num_samples: int = 0,
    extra_conditions: tuple[Condition, ...] = (),
    notes: tuple[str, ...] = (),
    reference: PaperReference | None = None,
) -> StabilityReport:
    """All conditions for given bounds (9)-(12). (29) is checked at the worst case unless a
    pointwise (29) is passed in ``extra_conditions``."""
    T = b.worst_case()
    A = system_matrix(**gains.as_kwargs(), **T)  # (28)
    N = T["T_alpha"] * gains.k_alpha - T["T_phi"] * gains.k_phi - T["T_rho"] * gains.k_rho
    if N > 0.0:
        P_num = solve_lyapunov(A)
        P_pr = lyapunov_matrix(**gains.as_kwargs(), **T)  # (31)
        res_num, res_pr = lyapunov_residual(A, P_num), lyapunov_residual(A, P_pr)
        lam_worst = float(np.linalg.eigvalsh(P_num).max())
    else:
        P_num = P_pr = None
        res_num = res_pr = lam_worst = math.nan
    lam_box = lambda_max_P_over_box(b, gains)
    if N > 0.0:
        bound = 4.0 * gains.k_rho * T["T_rho"] * lambda_max_P_lower_bound(T, gains)
        notes = notes + (
            f"(30) cannot hold for any gains: lambda_max(P) >= p22 of (31), and "
            f"4 k_rho T_rho p22 = 2 (a^2 + p^2 + p r) / (p N) > 2 (here {bound:.3g})",
        )
    r_bar = b.T_rho[1] * settings.push_radius / settings.length_unit
    conds = [condition_positive_T(b), condition_26(b, gains)]
    pointwise = [c for c in extra_conditions if c.label == "(29)"]
    conds += pointwise or [Condition("(29)", "N (32) at the worst case", N, ">", 0.0, "stability")]
    conds += [
        condition_30(b, gains, lam_box),
        condition_45(b, gains, rho_bar_plus=rho_bar_plus, r_bar=r_bar,
                     epsilon_alpha=settings.epsilon_alpha),
        condition_46(b, gains),
    ]
    return StabilityReport(
        source=source, gains=gains, settings=settings, num_samples=num_samples, bounds=b,
        T_worst=T, A=A, P_numeric=P_num, P_printed=P_pr, residual_numeric=res_num,
        residual_printed=res_pr, lambda_max_P=lam_box, lambda_max_P_worst=lam_worst,
        eigenvalues=eigenvalues_48(T, gains), rho_bar_plus=rho_bar_plus, r_bar=r_bar,
        conditions=tuple(conds), notes=notes, reference=reference,
    )
