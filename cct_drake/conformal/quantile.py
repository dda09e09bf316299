"""The split-conformal quantile: marginal (the paper's) or PAC (training-conditional).

With ``n`` exchangeable calibration scores and continuous ties-free scores, the coverage of
the ``k``-th smallest score given the calibration set, ``C = P(R <= R_(k) | R_1..R_n)``, is
distributed as ``Beta(k, n + 1 - k)``. The paper's rank ``k = ceil((n + 1)(1 - α))`` makes the
*mean* of ``C`` at least ``1 - α`` (``P(R <= q_α) >= 1 - α`` over calibration and test
together), so about half of all calibration sets cover a little less than ``1 - α`` and half
a little more. The PAC rank (``delta``) is the smallest ``k`` with
``P(Beta(k, n + 1 - k) < 1 - α) <= δ``: with probability at least ``1 - δ`` over the
calibration set, the coverage *given that set* is at least ``1 - α`` (Vovk 2012,
"Conditional validity of inductive conformal predictors"). It asks for a larger rank, hence
a larger radius, the more so the fewer the scores; it is never below the paper's rank (for
``δ >= 1/2`` the Beta condition alone could be), so the marginal statement holds too. Ties among
the scores only make ``C`` stochastically larger, so both statements hold with ties too.
"""

from __future__ import annotations

import math

import numpy as np

from cct_drake.stats import beta_cdf

# (n + 1)(1 - alpha) is often an integer in exact arithmetic (n = 99, alpha = 0.1 gives 90)
# but lands a hair above it in floating point; without this slack ceil() would skip a rank.
_RANK_SLACK = 1e-9


def conformal_rank(n: int, alpha: float, delta: float | None = None) -> int:
    """The rank of the conformal quantile among ``n`` scores: ``ceil((n + 1)(1 - alpha))``, or
    with ``delta`` the PAC rank (the module docstring), never below that one; ``n + 1`` when
    no rank up to ``n`` will do.

    Examples
    --------
    >>> conformal_rank(99, 0.1), conformal_rank(99, 0.1, delta=0.1)
    (90, 94)
    """
    if not 0 < alpha < 1:
        raise ValueError(f"alpha must lie in (0, 1), got {alpha}")
    if n < 0:
        raise ValueError(f"the number of scores must be non-negative, got {n}")
    marginal = max(1, math.ceil((n + 1) * (1 - alpha) - _RANK_SLACK))
    if delta is None:
        return marginal
    if not 0 < delta < 1:
        raise ValueError(f"delta must lie in (0, 1), got {delta}")
    # P(Beta(k, n + 1 - k) < 1 - alpha) falls as k grows: bisect for the first k <= n with
    # at most delta of it, n + 1 (an infinite quantile) when even k = n has more.
    lo, hi = marginal, n + 1
    while lo < hi:
        k = (lo + hi) // 2
        if beta_cdf(1 - alpha, k, n + 1 - k) <= delta:
            hi = k
        else:
            lo = k + 1
    return lo


def level_of_rank(k: int, n: int, delta: float | None = None) -> float:
    """The highest level ``1 - alpha`` whose rank among ``n`` scores is at most ``k``:
    ``k / (n + 1)``, or with ``delta`` the smaller of that and the ``delta``-quantile of
    ``Beta(k, n + 1 - k)`` (the inverse of :func:`conformal_rank`; 0 for ``k = 0``)."""
    if not 0 <= k <= n:
        raise ValueError(f"rank {k} of {n} scores")
    if k == 0:
        return 0.0
    if delta is None:
        return k / (n + 1)
    marginal = k / (n + 1)
    if beta_cdf(marginal, k, n + 1 - k) <= delta:
        return marginal
    lo, hi = 0.0, marginal  # the largest x with P(Beta(k, n + 1 - k) < x) <= delta
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if beta_cdf(mid, k, n + 1 - k) <= delta else (lo, mid)
    return lo


def conformal_quantile(scores, alpha: float, delta: float | None = None) -> float:
    """The ``(1 - alpha)`` empirical quantile of ``{R_1, ..., R_n, +inf}``.

    This is the ``ceil((n + 1)(1 - alpha))``-th smallest score (with ``delta``, the PAC
    rank's: :func:`conformal_rank`), or ``+inf`` when that rank exceeds ``n`` (too few scores
    for the level asked).

    Parameters
    ----------
    scores : array_like, shape (n,)
        Calibration scores ``R_i``: reals, or ``+inf`` for a problem that counts as
        uncoverable (a calibration problem without a plan under ``unplanned="infinite"``).
    alpha : float
        Failure level in ``(0, 1)``.
    delta : float, optional
        For the PAC quantile: the probability over calibration sets that the coverage given
        the set falls below ``1 - alpha``.

    Examples
    --------
    >>> conformal_quantile([3.0, 1.0, 2.0, 4.0], 0.5)  # rank ceil(5 * 0.5) = 3
    3.0
    >>> conformal_quantile([3.0, 1.0, 2.0, 4.0], 0.1)  # rank 5 > 4
    inf
    >>> conformal_quantile([3.0, 1.0, 2.0, float("inf")], 0.4)  # rank 3 of 4
    3.0
    """
    values = np.asarray(scores, dtype=float).ravel()
    if np.any(np.isnan(values)) or np.any(values == -np.inf):
        raise ValueError("calibration scores must be real numbers or +inf")
    k = conformal_rank(values.size, alpha, delta)
    if k > values.size:
        return math.inf
    return float(np.partition(values, k - 1)[k - 1])


def min_calibration_size(alpha: float, delta: float | None = None) -> int:
    """The smallest ``n`` for which ``conformal_quantile`` at ``alpha`` is finite.

    In closed form, so that a tiny ``alpha`` (``1e-30``) answers at once: the rank
    ``ceil((n + 1)(1 - alpha))`` is at most ``n`` exactly when ``(n + 1) alpha >= 1``; with
    ``delta`` the rank ``n`` must also pass the PAC test, and ``P(Beta(n, 1) < 1 - alpha) =
    (1 - alpha)^n <= delta`` gives ``n >= log(delta) / log(1 - alpha)``.

    Examples
    --------
    >>> min_calibration_size(0.1), min_calibration_size(0.1, delta=0.1)
    (9, 22)
    >>> min_calibration_size(1e-30) > 10**29
    True
    """
    if not 0 < alpha < 1:
        raise ValueError(f"alpha must lie in (0, 1), got {alpha}")
    n = max(1, math.ceil(1 / alpha - 1 - _RANK_SLACK))
    if delta is not None:
        if not 0 < delta < 1:
            raise ValueError(f"delta must lie in (0, 1), got {delta}")
        n = max(n, math.ceil(math.log(delta) / math.log1p(-alpha) - _RANK_SLACK))
    if n < 2**40:  # within float precision: settle the rounding of the bounds on the rank
        while n > 1 and conformal_rank(n - 1, alpha, delta) <= n - 1:
            n -= 1
        while conformal_rank(n, alpha, delta) > n:
            n += 1
    return n
