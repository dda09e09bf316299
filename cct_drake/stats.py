"""Binomial intervals for the rates in the result tables, and when a rate is too noisy.

A coverage or task-completion rate is a fraction ``k / n`` of the returned plans, and ``n``
is often small at a strict level (few problems stay solvable once tightened), so every figure
shows the Wilson score interval of each point and the tables mark the cells with fewer than
:data:`FEW_PLANS` plans.
"""

from __future__ import annotations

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
