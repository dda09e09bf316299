"""The summary table ``experiment`` and ``compare`` print: what was done, and how sure it is.

A rate on a handful of plans reads like a verdict it cannot carry: under the quick start a
coverage of 0 from a single plan looks like a broken guarantee. So the printed table gives
each cell's number of plans (``n_found``) and its coverage's 95 % Wilson interval, and a
``note`` saying why a cell may look wrong: too few plans, a shortfall the interval still
explains, or one it does not. It names the level ``level`` (``1 - α``) in both commands, as
the CSV files do, and shows what the method chose where it chose: the score ``auto`` took at
each level beside the radius, and the deployment-matched pilot radius the problem was
tightened by (``q_pilot``) beside the certifying ``q``. Where the certificate rejected some
returned plans, the certified success rate is printed beside the planner's.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from cct_drake.stats import FEW_PLANS, wilson_interval

EXPERIMENT_RATES = ["planner_success_rate", "task_completion_rate",
                    "baseline_task_completion_rate"]
"""The rates ``experiment`` prints after the coverage."""
COMPARE_RATES = ["planner_success_rate", "task_completion_rate", "median_planning_time_s",
                 "mean_control_effort", "fallback_count"]
"""What ``compare`` prints after the coverage."""


def cell_note(n_found: int, coverage: float, level: float, coverage_high: float) -> str:
    """Why a cell's coverage may mislead, or ``""``.

    ``no plans``, or ``few plans`` below :data:`~cct_drake.stats.FEW_PLANS` returned plans;
    otherwise, with the coverage under ``level`` (``1 - α``), whether the upper end of its
    95 % interval still reaches the level (a shortfall that chance explains on this many
    plans) or not.
    """
    if n_found == 0:
        return "no plans"
    if n_found < FEW_PLANS:
        return f"few plans (< {FEW_PLANS})"
    if coverage >= level:
        return ""
    if coverage_high >= level:
        return "below 1-α within its interval"
    return "coverage below 1-α"


def coverage_interval(summary: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """The 95 % Wilson interval of each row's coverage on its ``n_found`` plans (the
    ``coverage_low``/``coverage_high`` of ``summary.csv``; ``compare.csv`` has neither)."""
    n = summary.n_found.to_numpy(dtype=float)
    return wilson_interval(np.round(summary.coverage.to_numpy(dtype=float) * n), n)


def _interval_text(low: np.ndarray, high: np.ndarray) -> list[str]:
    """Each interval as ``low–high``, or ``–`` without plans."""
    return [f"{lo:.2f}–{hi:.2f}" if np.isfinite(lo) else "–"
            for lo, hi in zip(low, high, strict=True)]


def _differs(a: pd.Series, b: pd.Series) -> bool:
    """Whether two columns differ anywhere (NaN equal to NaN)."""
    return not np.allclose(a.to_numpy(dtype=float), b.to_numpy(dtype=float), equal_nan=True)


def summary_text(summary: pd.DataFrame, keys: list[str], rates: list[str]) -> str:
    """The printed summary of a ``summary.csv`` or ``compare.csv`` table.

    Parameters
    ----------
    summary : pandas.DataFrame
        A summary with ``true_system``, ``score``, ``level``, ``q``, ``q_tightened``,
        ``n_found``, ``coverage``, ``planner_success_rate``, ``certified_success_rate`` and
        ``chosen_score`` besides ``keys`` and ``rates``.
    keys : list of str
        What a row is one of besides its score and level (``beta``; ``planner``, ``beta``);
        ``true_system`` is added when it tells apart systems the keys do not.
    rates : list of str
        The further columns to print (:data:`EXPERIMENT_RATES`, :data:`COMPARE_RATES`).
    """
    keys = list(keys)
    if len(summary[[*keys, "true_system"]].drop_duplicates()) > len(
            summary[keys].drop_duplicates()):
        keys.append("true_system")
    if summary.score.nunique() > 1:
        keys.append("score")
    table = summary[[*keys, "level", "q"]].copy()
    if _differs(summary.q, summary.q_tightened):
        table["q_pilot"] = summary.q_tightened
    if (summary.chosen_score != summary.score).any():
        table["chosen_score"] = summary.chosen_score
    table["n_found"] = summary.n_found
    table["coverage"] = summary.coverage
    low, high = coverage_interval(summary)
    table["coverage_95%"] = _interval_text(low, high)
    rejected = _differs(summary.planner_success_rate, summary.certified_success_rate)
    for column in rates:
        table[column] = summary[column]
        if column == "planner_success_rate" and rejected:
            table["certified_success_rate"] = summary.certified_success_rate
    table["note"] = [cell_note(n, c, level, h) for n, c, level, h in zip(
        summary.n_found, summary.coverage, summary.level, high, strict=True)]
    return table.round(3).to_string(index=False)
