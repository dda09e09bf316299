"""The reproduction's report: the claims beside the measured numbers, and the mean over
calibration draws (``cct-drake reproduce --draws K``)."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from cct_drake.stats import FEW_PLANS
from cct_drake.workflows.reproduction.claims import CLAIMS, paper_rows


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
