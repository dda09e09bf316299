"""Binomial intervals for the rates in the result tables, when a rate is too noisy, and the
exact binomial and Beta CDFs behind the conformal coverage laws.

A coverage or task-completion rate is a fraction ``k / n`` of the returned plans, and ``n``
is often small at a strict level (few problems stay solvable once tightened), so every figure
shows the Wilson score interval of each point and the tables mark the cells with fewer than
:data:`FEW_PLANS` plans.
"""

from __future__ import annotations

import math

import numpy as np

FEW_PLANS = 10
"""Below this many plans a rate's Wilson interval is wider than ±0.25 at a rate of 0.5."""


def wilson_interval(k, n, z: float = 1.96) -> tuple[np.ndarray, np.ndarray]:
    """The Wilson score interval ``(low, high)`` of a binomial proportion ``k / n``.

    ``z = 1.96`` gives the 95 % interval. It stays within [0, 1] and is not degenerate at
    ``k = 0`` or ``k = n``, unlike the normal approximation. ``n = 0`` gives ``(nan, nan)``.

    Example
    -------
    >>> low, high = wilson_interval(8, 10)
    >>> round(float(low), 4), round(float(high), 4)
    (0.4902, 0.9433)
    """
    k, n = np.asarray(k, dtype=float), np.asarray(n, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        denominator = 1 + z**2 / n
        centre = (p + z**2 / (2 * n)) / denominator
        half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / denominator
    return centre - half, centre + half


def binomial_cdf(k: int, n: int, p: float) -> float:
    """``P(Binomial(n, p) <= k)``, an exact sum of the terms (in logs, so large ``n`` is fine)."""
    if not 0 <= p <= 1:
        raise ValueError(f"p must lie in [0, 1], got {p}")
    if k < 0:
        return 0.0
    if k >= n:
        return 1.0
    if p in (0.0, 1.0):
        return 1.0 if p == 0.0 else 0.0
    log_p, log_q = math.log(p), math.log1p(-p)
    log_n = math.lgamma(n + 1)
    terms = [
        math.exp(log_n - math.lgamma(j + 1) - math.lgamma(n - j + 1) + j * log_p
                 + (n - j) * log_q)
        for j in range(k + 1)
    ]
    return min(1.0, math.fsum(terms))


def beta_cdf(x: float, a: int, b: int) -> float:
    """``P(Beta(a, b) <= x)`` for integer ``a, b >= 1`` (the regularised incomplete beta).

    For integer parameters it is a binomial tail, ``P(Beta(k, n + 1 - k) <= c) =
    P(Binomial(n, c) >= k)``, computed exactly (no scipy).

    Example
    -------
    >>> round(beta_cdf(0.5, 2, 3), 6)  # P(Binomial(4, 1/2) >= 2) = 11/16
    0.6875
    """
    if a < 1 or b < 1 or int(a) != a or int(b) != b:
        raise ValueError(f"need integer a, b >= 1, got a={a}, b={b}")
    x = min(max(float(x), 0.0), 1.0)
    # The a-th smallest of a + b - 1 uniforms is below x iff at least a of them are.
    return 1.0 - binomial_cdf(int(a) - 1, int(a + b - 1), x)


def guarantee_se(alpha: float, n_plans: int, n_calibration: int | None = None) -> float:
    """The standard error a cell's coverage (or task completion) is judged with.

    A cell's rate is a fraction of its ``n_plans`` returned plans, so around its expectation
    it spreads binomially, ``α(1 − α)/n_plans``. Given one calibration set, its expectation
    itself is a Beta(k, n + 1 − k) variable (the training-conditional law of split conformal
    coverage) whose variance is about ``α(1 − α)/(n + 2)``: with ``n_calibration`` given the
    two variances add, which is the rule "coverage ≥ 1 − α − 3·SE" of the guarantee tables
    (``experiments/guarantee_table.py --calibration-size``). ``n_plans = 0`` gives nan.

    Example
    -------
    >>> round(guarantee_se(0.1, 100), 4)
    0.03
    >>> round(guarantee_se(0.1, 100, n_calibration=98), 4)
    0.0424
    """
    if n_plans <= 0:
        return math.nan
    variance = alpha * (1 - alpha) / n_plans
    if n_calibration is not None:
        variance += alpha * (1 - alpha) / (n_calibration + 2)
    return math.sqrt(variance)


def guarantee_floor(alpha: float, n_plans: int, n_calibration: float | None,
                    width: float = 3) -> float:
    """``1 − α − width·SE`` (:func:`guarantee_se`): the least coverage or task completion a
    cell of ``n_plans`` plans, certified by a calibration of ``n_calibration`` scores, is held
    to (nan without plans or without a calibration: ``n_calibration`` None or below 1).

    ``width = 3`` is the rule of the guarantee tables; ``n_calibration = math.inf`` leaves
    the calibration set's spread out (the binomial SE alone, the default rule of
    ``experiments/guarantee_table.py``, with ``width = 2``).

    Example
    -------
    >>> round(guarantee_floor(0.1, 100, 98), 4)
    0.7727
    >>> round(guarantee_floor(0.1, 100, math.inf, width=2), 4)
    0.84
    """
    if n_calibration is None or n_calibration < 1:
        return math.nan
    return 1 - alpha - width * guarantee_se(alpha, n_plans, n_calibration)
