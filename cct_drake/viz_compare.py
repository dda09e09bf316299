"""The planner comparison's figure (``compare.png``), from a ``compare.csv`` table."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from cct_drake.viz_rates import column, differs, rate_points, sideways

COMPARE_PANELS = [
    ("coverage", "empirical coverage", "n_found"),
    ("planner_success_rate", "planner success", "n_problems"),
    ("task_completion_rate", "task completion", "n_found"),
    ("mean_control_effort", "mean control effort", None),
    ("median_planning_time_s", "median planning time [s]", None),
]
"""(compare.csv column, axis label, the column of a rate's denominator n, None for a mean)."""
LINE_STYLES = ["-", "--", ":", "-."]
MARKERS = ["o", "s", "^", "D", "v"]


def _draw_group(axes, g, x, style: dict, certified: bool) -> None:
    """One planner's points of one true system on every panel: rates with their Wilson
    bars and n beside each point, means as lines; the certified success dash-dotted."""
    for ax, (col, _, n_col) in zip(axes, COMPARE_PANELS, strict=True):
        if n_col is None:
            ax.plot(x, g[col], style["ls"], marker=style["marker"], ms=4, color=style["color"])
            continue
        n = column(g, n_col)
        rate_points(ax, x, g[col], n, style["color"], marker=style["marker"], ls=style["ls"])
        for xi, yi, ni in zip(x, g[col], n, strict=True):
            if np.isfinite(yi) and np.isfinite(ni):
                ax.annotate(f"{ni:.0f}", (xi, yi), xytext=(3, 3), textcoords="offset points",
                            fontsize=5, color=style["color"])
    if certified:
        rate_points(axes[1], x, g.certified_success_rate, column(g, "n_problems"),
                    style["color"], marker=style["marker"], ls="-.", lw=0.8)


def plot_comparison(summary, caption: str | None = None):
    """Coverage, success, task completion, control effort and planning time against ``1 - α``.

    One colour and marker per planner, one line style per true system (beta). Rates carry
    their 95 % Wilson intervals and their n beside each point (plans for coverage and task
    completion, problems for success); hollow markers have fewer than 10 plans. Each
    planner's points are shifted a little along ``1 - α`` so that equal values stay visible,
    as a note under the panels says. The title names the scores and ``caption`` (the method
    and calibration size, :func:`~cct_drake.workflows.captions.config_caption`); where the
    certificate rejected returned plans the certified success is drawn dash-dotted.
    """
    fig, axes = plt.subplots(1, len(COMPARE_PANELS), figsize=(20, 4.6))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    betas = sorted(summary.beta.dropna().unique())
    planners = list(dict.fromkeys(summary.planner))
    levels = 1 - summary.alpha
    certified = differs(summary, "planner_success_rate", "certified_success_rate")
    for p, planner in enumerate(planners):
        shift = sideways(p, len(planners), levels)
        for beta, group in summary[summary.planner == planner].groupby("beta", dropna=False):
            g = group.sort_values("alpha", ascending=False)
            known = beta in betas  # systems without a beta get the solid line
            style = {"ls": LINE_STYLES[betas.index(beta) % len(LINE_STYLES)] if known else "-",
                     "marker": MARKERS[p % len(MARKERS)], "color": colours[p % len(colours)]}
            _draw_group(axes, g, (1 - g.alpha + shift).to_numpy(), style, certified)
    for ax, (col, name, _) in zip(axes, COMPARE_PANELS, strict=True):
        ax.set_xlabel("1 - α")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        if col == "median_planning_time_s":
            ax.set_yscale("log")
        elif col != "mean_control_effort":
            ax.set_ylim(-0.03, 1.03)
    lo, hi = levels.min(), levels.max()
    axes[0].plot([lo, hi], [lo, hi], color="0.6", ls=":", lw=1.2)
    axes[0].legend(*_keys(planners, betas, colours, certified), fontsize=7)
    scores = ", ".join(dict.fromkeys(summary.score)) if "score" in summary else None
    title = "; ".join(t for t in (scores and f"{scores} score", caption) if t)
    if title:
        fig.suptitle(title, fontsize=10)
    largest = abs(sideways(0, len(planners), levels))
    fig.text(0.5, 0.01, f"Each planner's points are shifted sideways by up to ±{largest:.3g} "
             "along 1 - α so that equal values stay visible. Bars: 95 % Wilson intervals; "
             "numbers: n (plans for coverage and task completion, problems for success).",
             ha="center", fontsize=7, color="0.3")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


def _keys(planners, betas, colours, certified: bool) -> tuple[list, list]:
    """The legend: one key per planner, per beta, the guarantee and the certified success."""
    handles = [Line2D([], [], color=colours[p % len(colours)], marker=MARKERS[p % len(MARKERS)],
                      ms=4, ls="-") for p in range(len(planners))]
    labels = list(planners)
    if len(betas) > 1:
        handles += [Line2D([], [], color="0.3", ls=LINE_STYLES[b % len(LINE_STYLES)])
                    for b in range(len(betas))]
        labels += [f"β={beta:g}" for beta in betas]
    handles.append(Line2D([], [], color="0.6", ls=":", lw=1.2))
    labels.append("1 - α (the guarantee)")
    if certified:
        handles.append(Line2D([], [], color="0.3", ls="-."))
        labels.append("certified success")
    return handles, labels
