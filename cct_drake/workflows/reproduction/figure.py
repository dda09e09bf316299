"""The reproduction's figure: the paper's Figure (coverage, planner success, task completion
against 1 - alpha; Dubins left, quadrotor right) from our summaries."""

from __future__ import annotations

import pandas as pd

from cct_drake.workflows.reproduction.claims import CASE_STUDIES, paper_rows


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
