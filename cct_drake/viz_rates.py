"""Rates drawn with their 95 % Wilson intervals, shared by the summary and comparison figures.

A rate on a few plans is noise, so every rate a figure shows carries its interval and a
hollow marker below :data:`~cct_drake.stats.FEW_PLANS` plans; points of several groups at
the same level are shifted a little sideways so that none hides another.
"""

from __future__ import annotations

import numpy as np

from cct_drake.stats import FEW_PLANS, wilson_interval


def rate_points(ax, level, rate, n, colour, label=None, marker="o", **style):
    """Rates at ``level`` with their 95 % Wilson intervals from their ``n`` (the error bars
    carry ``label`` and ``style``); filled ``marker``, hollow below FEW_PLANS."""
    level, rate, n = (np.asarray(v, dtype=float) for v in (level, rate, n))
    low, high = wilson_interval(np.round(rate * n), n)
    ok = np.isfinite(rate)
    below, above = (np.clip(d, 0, None) for d in (rate - low, high - rate))  # rounding
    ax.errorbar(level[ok], rate[ok], yerr=[below[ok], above[ok]],
                color=colour, lw=style.pop("lw", 1.2), capsize=2, elinewidth=0.7,
                marker="none", label=label, **style)
    for few in (False, True):
        pick = ok & ((n < FEW_PLANS) == few)
        ax.plot(level[pick], rate[pick], marker, ms=4, color=colour, ls="none",
                markerfacecolor="none" if few else colour, zorder=3, alpha=style.get("alpha"))


def column(table, name: str) -> np.ndarray:
    """A numeric column, or NaNs for a table written before it existed (no interval, no
    mark)."""
    if name in table:
        return table[name].to_numpy(dtype=float, copy=True)
    return np.full(len(table), np.nan)


def differs(table, a: str, b: str) -> bool:
    """Whether the columns ``a`` and ``b`` of ``table`` differ anywhere (NaN equal to NaN)."""
    return b in table and not np.allclose(column(table, a), column(table, b), equal_nan=True)


def sideways(i: int, n: int, levels) -> float:
    """The shift along ``1 - α`` of the ``i``-th of ``n`` groups, so that equal points stay
    visible: the groups spread over a third of the smallest level step."""
    levels = np.unique(np.asarray(levels, dtype=float))
    step = np.min(np.diff(levels)) if len(levels) > 1 else 0.1
    return (i - (n - 1) / 2) * step / 3 / max(n - 1, 1)
