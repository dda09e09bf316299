"""The paper's reproduction, apart from the pipeline it runs: case studies, claims, figure and
report.

``cct-drake reproduce`` runs each case study of :data:`CASE_STUDIES` whose config exists (the
paper's Sec. V-A setting) through the pipeline (:mod:`cct_drake.workflows.experiment`); this
package turns the summaries into the paper's Figure (:mod:`.figure`: 3 rows, coverage, planner
success, task completion; Dubins left, quadrotor right) and a report that puts every claim of
Sec. V-B beside the measured numbers, with a verdict computed from them (:mod:`.claims`,
:mod:`.report`).
"""

from cct_drake.workflows.reproduction.claims import (
    CASE_STUDIES,
    CLAIMS,
    Claim,
    dubins_claims,
    find_case_studies,
    paper_rows,
    paper_setting,
    quadrotor_claims,
)
from cct_drake.workflows.reproduction.figure import reproduction_figure
from cct_drake.workflows.reproduction.report import (
    draws_table,
    markdown_table,
    mean_over_draws,
    report_markdown,
)

__all__ = [
    "CASE_STUDIES",
    "CLAIMS",
    "Claim",
    "draws_table",
    "dubins_claims",
    "find_case_studies",
    "markdown_table",
    "mean_over_draws",
    "paper_rows",
    "paper_setting",
    "quadrotor_claims",
    "report_markdown",
    "reproduction_figure",
]
