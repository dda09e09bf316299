"""The split-conformal quantile."""

from __future__ import annotations

import math

import numpy as np

# (n + 1)(1 - alpha) is often an integer in exact arithmetic (n = 99, alpha = 0.1 gives 90)
# but lands a hair above it in floating point; without this slack ceil() would skip a rank.
_RANK_SLACK = 1e-9


def conformal_rank(n: int, alpha: float) -> int:
    """The rank ``ceil((n + 1)(1 - alpha))`` of the conformal quantile among ``n`` scores."""
    if not 0 < alpha < 1:
        raise ValueError(f"alpha must lie in (0, 1), got {alpha}")
    if n < 0:
        raise ValueError(f"the number of scores must be non-negative, got {n}")
    return max(1, math.ceil((n + 1) * (1 - alpha) - _RANK_SLACK))


def conformal_quantile(scores, alpha: float) -> float:
    """The ``(1 - alpha)`` empirical quantile of ``{R_1, ..., R_n, +inf}``.

    This is the ``ceil((n + 1)(1 - alpha))``-th smallest score, or ``+inf`` when that rank
    exceeds ``n`` (too few scores for the level asked).

    Parameters
    ----------
    scores : array_like, shape (n,)
        Calibration scores ``R_i``: reals, or ``+inf`` for a problem that counts as
        uncoverable (a calibration problem without a plan under ``unplanned="infinite"``).
    alpha : float
        Failure level in ``(0, 1)``.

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
    k = conformal_rank(values.size, alpha)
    if k > values.size:
        return math.inf
    return float(np.partition(values, k - 1)[k - 1])


def min_calibration_size(alpha: float) -> int:
    """The smallest ``n`` for which ``conformal_quantile`` at ``alpha`` is finite."""
    n = 0
    while conformal_rank(n, alpha) > n:
        n += 1
    return n
