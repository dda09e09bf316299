"""Honest diagnostics of a calibration and of a plan's certificate.

Training-conditional coverage
-----------------------------
The guarantee ``P(R <= q_α) >= 1 - α`` is an average over calibration sets. For the one
calibration set at hand, the coverage ``C = P(R <= q_α | R_1..R_n)`` is itself random: with
``k = ceil((n + 1)(1 - α))`` and continuous scores, ``C`` is the ``k``-th order statistic of
``n`` uniforms, ``C ~ Beta(k, n + 1 - k)``, with mean ``k / (n + 1) >= 1 - α``. So with few
calibration problems a given calibration may well cover less than ``1 - α``;
:func:`diagnose` reports ``P(C >= 1 - α - ε)``. Ties among the scores (e.g. the zero score of
problems on which no plan was found) only make ``C`` stochastically larger, so the reported
probability is then a lower bound.

The Beta CDF is computed exactly as a binomial tail (:func:`cct_drake.stats.beta_cdf`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from cct_drake.conformal.base import BoundCalibration
from cct_drake.conformal.certificate import certify
from cct_drake.conformal.quantile import level_of_rank, min_calibration_size
from cct_drake.dynamics import Dynamics
from cct_drake.problems import PlanningProblem
from cct_drake.stats import beta_cdf


@dataclass(frozen=True)
class CalibrationDiagnostics:
    """What a calibration does and does not buy at one level ``alpha``.

    Attributes
    ----------
    n : int
        Calibration scores (the quantile split's, for a fitted profile).
    alpha : float
    rank : int
        ``k = ceil((n + 1)(1 - α))``; ``q_α`` is the ``k``-th smallest score.
    q : float
        ``q_α`` (``inf`` when ``k > n``).
    min_n : int
        Smallest ``n`` for which ``alpha`` gives a finite ``q_α``.
    coverage_beta : tuple of int or None
        ``(k, n + 1 - k)``: the Beta law of the coverage given the calibration set (None when
        ``q_α`` is infinite, the coverage then being 1).
    mean_coverage : float
        ``k / (n + 1)``.
    epsilon : float
    p_coverage_at_least : float
        ``P(C >= 1 - α - ε)`` over calibration sets of size ``n`` (a lower bound with ties).
    message : str
        One line for humans; says what to do when ``q_α`` is infinite.
    """

    n: int
    alpha: float
    rank: int
    q: float
    min_n: int
    coverage_beta: tuple[int, int] | None
    mean_coverage: float
    epsilon: float
    p_coverage_at_least: float
    message: str

    def to_dict(self) -> dict:
        data = asdict(self)
        data["q"] = None if math.isinf(self.q) else self.q
        return data

    def __str__(self) -> str:
        return self.message


def diagnose(
    calibration: BoundCalibration, alpha: float, epsilon: float = 0.05
) -> CalibrationDiagnostics:
    """Diagnostics of ``calibration`` at level ``alpha`` (see the module docstring)."""
    if not 0 <= epsilon < 1:
        raise ValueError(f"epsilon must lie in [0, 1), got {epsilon}")
    n, k, q = calibration.n_scores(alpha), calibration.rank(alpha), calibration.q(alpha)
    min_n = min_calibration_size(alpha, calibration.pac_delta)
    level = 1 - alpha
    warning = unplanned_warning(calibration)
    suffix = f"; {warning}" if warning else ""
    if k > n:
        return CalibrationDiagnostics(
            n, alpha, k, q, min_n, None, 1.0, epsilon, 1.0,
            f"q is infinite at alpha={alpha:g}: {n} calibration scores, but 1-alpha={level:g} "
            f"needs rank {k}; not certifiable at this level: use at least {min_n} calibration "
            f"problems with a plan, or a larger alpha{suffix}",
        )
    if math.isinf(q):
        return CalibrationDiagnostics(
            n, alpha, k, q, min_n, None, 1.0, epsilon, 1.0,
            f"q is infinite at alpha={alpha:g}: the quantile falls on the infinite score of a "
            f"calibration problem without a plan; not certifiable at this level{suffix}",
        )
    p_at_least = 1.0 - beta_cdf(level - epsilon, k, n + 1 - k)
    return CalibrationDiagnostics(
        n, alpha, k, q, min_n, (k, n + 1 - k), k / (n + 1), epsilon, p_at_least,
        f"n={n}, rank {k}, q={q:.4g}: coverage ~ Beta({k}, {n + 1 - k}), mean {k / (n + 1):.3f}; "
        f"P(coverage >= {level - epsilon:.3g}) = {p_at_least:.3f}{suffix}",
    )


def unplanned_warning(calibration) -> str | None:
    """A one-line warning when more than 5 % of the calibration problems had no plan."""
    meta = calibration.metadata
    n, k = meta.get("n_problems", 0), meta.get("problems_without_plans", 0)
    if not n or k / n <= 0.05:
        return None
    what = "left out of the quantile" if meta.get("unplanned") == "skip" else "scored +inf"
    return (f"warning: {k} of {n} calibration problems ({k / n:.0%}) had no plan ({what}); "
            "the guarantee covers problems the calibration planner solves")


def max_certified_level(
    calibration: BoundCalibration, controls, problem: PlanningProblem, nominal: Dynamics
) -> float | None:
    """The highest level ``1 - α`` at which ``controls`` are certified, or None if at none.

    ``q_α`` is the ``k``-th smallest score with ``k = ceil((n + 1)(1 - α))``, so the levels
    at which the tube is the one of the ``k``-th score are those up to ``k / (n + 1)`` (for
    the PAC quantile, up to :func:`~cct_drake.conformal.quantile.level_of_rank`). The
    tube grows with ``k``, hence certification is monotone in ``k`` and a bisection over the
    sorted scores finds the largest certified ``k`` with :func:`certify` itself.

    A levelwise calibration (``auto``'s score chosen per level) certifies at its calibrated
    levels only, each with its own score, and its tubes need not be nested: the highest level
    such that the plan is certified at it and at every calibrated level below it (None for a
    levelwise deployment-matched one, as for any deployment-matched one). A
    deployment-matched calibration certifies at its calibrated levels only, each for plans
    made on that level's pilot-tightened problem, so there is no level to search: None.
    """
    if calibration.plans_of_its_planner:
        return None
    if calibration.alphas is not None:
        calibration.check_nominal(nominal)
        highest = None  # levels' tubes have different shapes: not nested, so climb from the
        for alpha in sorted(calibration.alphas, reverse=True):  # lowest and stop at a failure
            if not certify(controls, problem, nominal,
                           calibration.tube(alpha, problem.horizon + 1)).certified:
                break
            highest = round(1 - alpha, 10)
        return highest
    calibration.check_nominal(nominal)
    ordered = np.sort(calibration.scores[np.isfinite(calibration.scores)])
    n_states = problem.horizon + 1

    def certified(k: int) -> bool:
        return certify(controls, problem, nominal,
                       calibration.score.tube(ordered[k - 1], n_states)).certified

    lo, hi = 0, ordered.size  # invariant: rank lo is certified (0: none), ranks > hi are not
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if certified(mid):
            lo = mid
        else:
            hi = mid - 1
    return None if lo == 0 else level_of_rank(lo, calibration.n, calibration.pac_delta)
