"""The paper's results side by side with ours: case studies, claims, figure and report.

``cct-drake reproduce`` runs each case study of :data:`CASE_STUDIES` whose config exists (the
paper's Sec. V-A setting), then this module turns the summaries into the paper's Figure (3 rows:
coverage, planner success, task completion; Dubins left, quadrotor right) and a report that puts
every claim of Sec. V-B beside the measured numbers, with a verdict computed from them.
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


def markdown_table(frame: pd.DataFrame) -> str:
    """A GitHub-flavoured markdown table of ``frame`` (floats to 3 decimals)."""
    def cell(v):
        if isinstance(v, float):
            return "" if math.isnan(v) else f"{v:.3f}"
        return str(v)

    head = "| " + " | ".join(map(str, frame.columns)) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(False)]
    return "\n".join([head, rule, *body])


CELL = ["system", "true_system", "beta", "score", "alpha", "level"]
"""The columns that name a summary cell (one true system, score and level)."""
DRAWN = ["q", "coverage", "planner_success_rate", "task_completion_rate",
         "baseline_task_completion_rate", "certified_failure_rate"]
"""The per-cell figures whose mean and spread over calibration draws are reported."""


def mean_over_draws(summaries: list[pd.DataFrame]) -> pd.DataFrame:
    """One summary whose every :data:`DRAWN` figure is its mean over the draws' summaries
    (cells in the first draw's order); plan counts are summed, so the "n/a (n plans)"
    verdicts rest on all the plans behind a mean."""
    frame = pd.concat(summaries, ignore_index=True)
    cell = [c for c in CELL if c in frame]
    counts = [c for c in ("n_problems", "n_found", "n_baseline", "n_certified") if c in frame]
    grouped = frame.groupby(cell, dropna=False, sort=False)
    mean = grouped[[c for c in DRAWN if c in frame]].mean()
    total = grouped[counts].sum()
    out = mean.join(total).reset_index()
    if "few_plans" in summaries[0]:
        from cct_drake.stats import FEW_PLANS

        out["few_plans"] = out.n_found < FEW_PLANS * len(summaries)
    return out


def draws_table(per_draw: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """``summary_draws.csv``: per case study and cell, the number of draws and the mean,
    standard deviation, minimum and maximum of every :data:`DRAWN` figure over them."""
    tables = []
    for name, frame in per_draw.items():
        cell = [c for c in CELL if c in frame]
        grouped = frame.groupby(cell, dropna=False, sort=False)[[c for c in DRAWN if c in frame]]
        stats = grouped.agg(["mean", "std", "min", "max"])
        stats.columns = [f"{col}_{stat}" for col, stat in stats.columns]
        stats.insert(0, "draws", grouped.size())
        tables.append(stats.reset_index().assign(case=name))
    return pd.concat(tables, ignore_index=True)


def report_markdown(summaries: dict[str, pd.DataFrame], missing: list[tuple[str, Path]],
                    runs: dict[str, dict], draws: pd.DataFrame | None = None) -> str:
    """``report.md``: the paper's Sec. V-B claims beside the measured numbers.

    Parameters
    ----------
    summaries : dict
        Case study name -> its ``summary.csv`` table (the mean over draws with several).
    missing : list
        Case studies that were not run, with the config path that was looked for.
    runs : dict
        Case study name -> facts about the run (config, elapsed seconds, resumed, draws).
    draws : pandas.DataFrame, optional
        :func:`draws_table` of several calibration draws: the report then gives the spread.
    """
    lines = ["# Reproduction of the paper's experiments (Sec. V)", ""]
    for name, info in runs.items():
        several = info.get("draws", 1) > 1
        lines.append(f"- **{name}**: `{info['config']}`, {info['elapsed_s']:.0f} s"
                     + (f" ({info['draws']} calibration draws; figures are their means)"
                        if several else "")
                     + (" (resumed)" if info.get("resumed") else ""))
    for name, path in missing:
        lines.append(f"- **{name}**: not run, `{path}` does not exist")
    lines += ["", "![Figure](figure.png)", "", "## The paper's claims (Sec. V-B) and ours", "",
              "| case | paper | measured | holds |", "|---|---|---|---|"]
    for name, summary in summaries.items():
        for claim in CLAIMS[name](paper_rows(summary)):
            lines.append(f"| {claim.case} | {claim.paper} | {claim.measured} | "
                         f"{claim.verdict()} |")
    cols = ["system", "beta", "score", "level", "q", "coverage", "planner_success_rate",
            "task_completion_rate", "baseline_task_completion_rate", "n_found", "few_plans"]
    for name, summary in summaries.items():
        lines += ["", f"## {name}: summary", "",
                  markdown_table(summary[[c for c in cols if c in summary]])]
    if draws is not None:
        spread = ["case", "beta", "score", "level", "draws"] + [
            f"{c}_{s}" for c in ("q", "coverage", "planner_success_rate",
                                 "task_completion_rate") for s in ("mean", "std")]
        lines += ["", "## Across calibration draws (mean and standard deviation per cell)", "",
                  markdown_table(draws[[c for c in spread if c in draws]])]
    return "\n".join(lines) + "\n"


def reproduction_figure(summaries: dict[str, pd.DataFrame], captions: dict[str, str] | None = None):
    """The paper's Figure: one column per case study of :data:`CASE_STUDIES`, 3 rows.

    ``captions`` (case study -> method and calibration size,
    :func:`~cct_drake.workflows.captions.config_caption`) go into each column's title beside
    the score it shows. A case study that was not run keeps its column, marked as such, so the
    layout is the paper's whatever ran.
    """
    import matplotlib.pyplot as plt

    from cct_drake.viz import plot_summary_column

    names = [name for name, _ in CASE_STUDIES]
    fig, axes = plt.subplots(3, len(names), figsize=(4.2 * len(names), 8.5), squeeze=False,
                             sharex="col")
    for c, name in enumerate(names):
        if name in summaries:
            rows = paper_rows(summaries[name])
            title = name
            if captions and name in captions:
                score = rows.score.iloc[0] if "score" in rows else "full-state"
                title = f"{name}\n{score} score, {captions[name]}"
            plot_summary_column(rows, axes[:, c], title=title)
        else:
            axes[0, c].set_title(f"{name} (not run)")
            for ax in axes[:, c]:
                ax.set_axis_off()
                ax.text(0.5, 0.5, "not run", ha="center", va="center", transform=ax.transAxes,
                        color="0.5")
    fig.tight_layout()
    return fig
