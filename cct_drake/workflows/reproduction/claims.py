"""The paper's case studies and its claims, each judged on our measured summaries.

:data:`CASE_STUDIES` names the configs of the paper's Sec. V-A setting; :func:`dubins_claims`
and :func:`quadrotor_claims` put every claim of Sec. V-B beside the measured numbers, with a
verdict computed from them (:class:`Claim`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from cct_drake.stats import FEW_PLANS

CASE_STUDIES = (("dubins", "dubins.yaml"), ("quadrotor", "quadrotor.yaml"))
"""(name, config file) of the paper's case studies, in the Figure's column order."""


@dataclass(frozen=True)
class Claim:
    """One statement of the paper's Sec. V-B and what our run measured for it."""

    case: str
    paper: str
    measured: str
    holds: bool | None
    """``None`` when the run has too little data to judge (e.g. no plan returned)."""
    plans: int | None = None
    """The most plans at any one level the claim rests on (``None``: it rests on problems, not
    plans); below :data:`~cct_drake.stats.FEW_PLANS` no verdict is given."""

    def verdict(self) -> str:
        """``yes``, ``**no**``, ``n/a``, or ``n/a (n plans)`` when fewer than
        :data:`~cct_drake.stats.FEW_PLANS` plans back it at every level."""
        if self.holds is not None and self.plans is not None and self.plans < FEW_PLANS:
            return f"n/a ({self.plans} plans)"
        return {True: "yes", False: "**no**", None: "n/a"}[self.holds]


def _plans_per_level(summary: pd.DataFrame, *columns: str) -> int | None:
    """The most plans (``n_found``) at one level among those where ``columns`` have a value."""
    if "n_found" not in summary:
        return None
    rows = summary[columns[0]].notna()
    for column in columns[1:]:
        rows &= summary[column].notna()
    return int(summary.n_found[rows].max()) if rows.any() else None


def find_case_studies(configs: Path) -> tuple[list[tuple[str, Path]], list[tuple[str, Path]]]:
    """``(found, missing)`` case studies: ``(name, config path)`` under ``configs``."""
    found, missing = [], []
    for name, filename in CASE_STUDIES:
        path = Path(configs) / filename
        (found if path.exists() else missing).append((name, path))
    return found, missing


def paper_setting(config):
    """``config`` (an :class:`~cct_drake.config.ExperimentConfig`) with its first score only.

    The paper's Figure and claims are about one score, the first of the shipped case-study
    configs (the paper's full-state score); running the others too would plan every test
    problem again per score (``cct-drake experiment`` on the config runs them all). The first
    score's calibration and results do not depend on the others.
    """
    from cct_drake.sections import dump_registered

    first = dump_registered(config.calibration.score[0])
    return config.updated({"calibration": {"score": [first]}})


def paper_rows(summary: pd.DataFrame) -> pd.DataFrame:
    """The rows of the config's first score (the paper's full-state score in its configs).

    A config may measure several scores on the same plans; the paper's Figure and claims
    are about one.
    """
    if "score" not in summary or summary.score.nunique(dropna=False) <= 1:
        return summary
    return summary[summary.score == summary.score.iloc[0]]


def _fmt(x: float) -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.2f}"


def _by_beta(summary: pd.DataFrame, fn: Callable[[pd.DataFrame], float]) -> dict:
    return {beta: fn(g.sort_values("level")) for beta, g in summary.groupby("beta", sort=True)}


def _ends(group: pd.DataFrame, column: str) -> tuple[float, float]:
    """Value of ``column`` at the lowest and the highest level ``1 - α``."""
    g = group.sort_values("level")
    return float(g[column].iloc[0]), float(g[column].iloc[-1])


def _all_at_least(values: pd.Series, bounds: pd.Series) -> tuple[bool | None, float]:
    ok = values.notna() & bounds.notna()
    if not ok.any():
        return None, math.nan
    gap = (values[ok] - bounds[ok]).min()
    return bool(gap >= 0), float(gap)


def _non_decreasing(xs: list[float]) -> bool | None:
    xs = [x for x in xs if not math.isnan(x)]
    if len(xs) < 2:
        return None
    return all(b >= a for a, b in itertools.pairwise(xs))


def dubins_claims(summary: pd.DataFrame) -> list[Claim]:
    """The Dubins claims of Sec. V-B on a ``summary.csv`` table (one row per β and α)."""
    s = summary
    holds, gap = _all_at_least(s.coverage, s.level)
    claims = [Claim("dubins", "Empirical coverage exceeds 1-α in all cases.",
                    f"min(coverage - (1-α)) = {_fmt(gap)} over {s.coverage.notna().sum()} "
                    "(β, α) cells with plans", holds, _plans_per_level(s, "coverage"))]
    excess = _by_beta(s, lambda g: float((g.coverage - g.level).mean()))
    claims.append(Claim(
        "dubins", "The gap between empirical and prescribed coverage grows with β_v.",
        "mean(coverage - (1-α)) by β: "
        + ", ".join(f"{b:g}: {_fmt(v)}" for b, v in excess.items()),
        _non_decreasing(list(excess.values())), _plans_per_level(s, "coverage"),
    ))
    ends = _by_beta(s, lambda g: _ends(g, "planner_success_rate"))
    mean_success = _by_beta(s, lambda g: float(g.planner_success_rate.mean()))
    claims.append(Claim(
        "dubins", "Planner success decreases as 1-α or β_v grows; the degradation is moderate.",
        "success at lowest -> highest 1-α by β: "
        + ", ".join(f"{b:g}: {_fmt(lo)} -> {_fmt(hi)}" for b, (lo, hi) in ends.items())
        + "; mean by β: " + ", ".join(f"{_fmt(v)}" for v in mean_success.values()),
        all(hi <= lo for lo, hi in ends.values())
        and _non_decreasing([-v for v in mean_success.values()]) is not False,
    ))
    holds, gap = _all_at_least(s.task_completion_rate, s.level)
    claims.append(Claim("dubins", "Task completion consistently exceeds 1-α.",
                        f"min(task completion - (1-α)) = {_fmt(gap)}", holds,
                        _plans_per_level(s, "task_completion_rate")))
    claims.append(_beats_baseline("dubins", s, "The method outperforms the nominal baseline, "
                                  "the gap growing with β_v and 1-α.", by_beta=True))
    return claims


def _beats_baseline(case: str, s: pd.DataFrame, text: str, by_beta: bool) -> Claim:
    holds, worst = _all_at_least(s.task_completion_rate, s.baseline_task_completion_rate)
    diff = s.task_completion_rate - s.baseline_task_completion_rate
    measured = f"min(ours - baseline) = {_fmt(worst)}"
    if by_beta and holds is not None:
        gaps = _by_beta(s.assign(gap=diff), lambda g: float(g["gap"].mean()))
        lo_hi = s.assign(gap=diff).groupby("level")["gap"].mean().dropna()
        measured += ("; mean gap by β: " + ", ".join(f"{b:g}: {_fmt(v)}" for b, v in gaps.items())
                     + f"; at lowest/highest 1-α: {_fmt(lo_hi.iloc[0])}/{_fmt(lo_hi.iloc[-1])}")
        grows = (_non_decreasing(list(gaps.values())) is not False
                 and lo_hi.iloc[-1] >= lo_hi.iloc[0])
        holds = bool(holds and grows)
    return Claim(case, text, measured, holds,
                 _plans_per_level(s, "task_completion_rate", "baseline_task_completion_rate"))


def quadrotor_claims(summary: pd.DataFrame) -> list[Claim]:
    """The planar-quadrotor claims of Sec. V-B on its ``summary.csv`` table."""
    s = summary.sort_values("level")
    holds, gap = _all_at_least(s.coverage, s.level)
    claims = [Claim("quadrotor", "Empirical coverage consistently exceeds 1-α.",
                    f"min(coverage - (1-α)) = {_fmt(gap)}", holds, _plans_per_level(s, "coverage"))]
    lo, hi = _ends(s, "planner_success_rate")
    lowest = float(s.planner_success_rate.min())
    claims.append(Claim(
        "quadrotor", "Planner success decreases with 1-α but remains high.",
        f"success {_fmt(lo)} -> {_fmt(hi)} from lowest to highest 1-α; "
        f"min {_fmt(lowest)} (verdict: decreasing and min >= 0.5)",
        hi <= lo and lowest >= 0.5,
    ))
    lo, hi = _ends(s, "task_completion_rate")
    claims.append(Claim(
        "quadrotor", "Task completion increases with 1-α.",
        f"task completion {_fmt(lo)} -> {_fmt(hi)} from lowest to highest 1-α",
        None if math.isnan(lo) or math.isnan(hi) else hi >= lo,
        _plans_per_level(s, "task_completion_rate"),
    ))
    claims.append(_beats_baseline("quadrotor", s, "It consistently outperforms the nominal "
                                  "baseline.", by_beta=False))
    at = dict(zip(s.level.round(2), s.task_completion_rate, strict=True))
    base = float(s.baseline_task_completion_rate.mean())
    numbers = (at.get(0.3, math.nan), at.get(0.9, math.nan), base)
    close = None if any(math.isnan(x) for x in numbers) else bool(
        np.all(np.abs(np.array(numbers) - np.array([0.8, 1.0, 0.55])) <= 0.1))
    claims.append(Claim(
        "quadrotor", "Task completion rises from about 80% at 1-α=0.3 to 100% at 0.9; the "
        "baseline achieves about 55%.",
        f"{_fmt(numbers[0])} at 0.3, {_fmt(numbers[1])} at 0.9; baseline mean "
        f"{_fmt(numbers[2])} (verdict: within 0.10 of each)", close,
        _plans_per_level(s, "task_completion_rate"),
    ))
    return claims


CLAIMS = {"dubins": dubins_claims, "quadrotor": quadrotor_claims}
