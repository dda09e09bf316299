"""Planner comparison: several planners on the same problems, calibration and α grid.

A view of the batch runner (:mod:`cct_drake.workflows.runner`) over the config's
``planners`` list: every planner solves the same tightened test problems (same per-task
seeds), and each returned plan is certified, executed and judged exactly as in
:mod:`cct_drake.workflows.experiment`. The summary has one row per planner, true system,
score and ``alpha`` with the columns of :data:`COMPARE_COLUMNS`; rows are named after the
config's planner entries (``trajopt`` even when its initial guess comes from the RRT).

Calibration plan source (``comparison.calibration_planners``): by default every planner is
calibrated with its own plans (by the calibration section's method, the paper's
``sup-over-plans`` or ``deployment-matched``), so each planner's certificate covers the kind
of plan it deploys. Naming planners there shares one calibration set between all compared
planners instead: with one name that planner's plans; with several a mixed set, each
problem's score the largest over the plans of every listed planner (each collecting
``plans_per_problem`` plans), i.e. the sup over the union of their plans.
:func:`coverage_check` reports, per planner and level, whether the empirical coverage of its
plans reached ``1 - α``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from cct_drake.config import ExperimentConfig
from cct_drake.conformal import Calibration
from cct_drake.workflows import build
from cct_drake.workflows.batch.executors import Executor
from cct_drake.workflows.batch.store import ResultStore, config_hash
from cct_drake.workflows.calibration import METHODS, calibrate_scores
from cct_drake.workflows.runner import CalibrationKey, Grid, GridPlanner, run_grid, summarise_grid

COMPARE_COLUMNS = [
    "planner", "system", "beta", "alpha", "n_problems", "planner_success_rate",
    "task_completion_rate", "coverage", "median_planning_time_s", "p90_planning_time_s",
    "mean_control_effort", "mean_path_length", "mean_min_clearance", "fallback_count",
    "certified_failure_rate", "n_found", "n_certified", "true_system", "q", "q_tightened",
    "level", "score", "certified_success_rate", "chosen_score",
]
"""Summary columns (fields of :func:`~cct_drake.workflows.runner.summarise_grid`); ``level``
is ``1 - alpha``, as in the experiment's summary."""
ROW_COLUMNS = [
    "planner", "system", "beta", "alpha", "problem_id", "status", "found", "certified",
    "covered", "task_completed", "q", "planning_time_s", "control_effort", "path_length",
    "min_clearance", "fell_back", "verification_failed", "true_system", "q_tightened",
    "level", "score", "chosen_score",
]
"""Per-plan columns (fields of :data:`~cct_drake.workflows.runner.ROW_FIELDS`)."""


@dataclass(frozen=True, eq=False)
class ComparisonResult:
    """Per-plan rows, the :data:`COMPARE_COLUMNS` summary, the coverage check, calibrations."""

    results: pd.DataFrame
    summary: pd.DataFrame
    coverage: pd.DataFrame
    calibrations: dict[str, Calibration]


def compared_planners(config: ExperimentConfig) -> list:
    """The planner configs to compare (the ``planners`` list); error if there is none."""
    if not config.planners:
        raise ValueError("planners: the config lists no planners to compare")
    return list(config.planners)


def comparison_calibrations(
    config: ExperimentConfig, workers: int | None = None, progress: bool = True,
    store: ResultStore | None = None, executor: Executor | None = None,
) -> dict[CalibrationKey, Calibration]:
    """Per compared planner, true system and score, the calibration its plans are certified
    with, keyed ``(planner, true system label, score name)`` (see the module docstring)."""
    compared = compared_planners(config)

    def own(planner_config):
        return calibrate_scores(config.model_copy(update={"planner": planner_config}), workers,
                                progress, store=store, executor=executor)

    names = config.comparison.calibration_planners
    if names is None:
        return {(p.name, *key): cal for p in compared for key, cal in own(p).items()}
    if not METHODS[config.calibration.method].pools_planners:
        raise ValueError("comparison.calibration_planners: a shared calibration set needs "
                         "calibration.method: sup-over-plans")
    per_planner = [own(config.planner_named(name)) for name in names]
    shared = {key: _mixed([c[key] for c in per_planner], config) for key in per_planner[0]}
    return {(p.name, *key): cal for p in compared for key, cal in shared.items()}


def _mixed(calibrations: list[Calibration], config: ExperimentConfig) -> Calibration:
    """One calibration whose score of a problem is the largest over the plans of several
    planners' calibrations (the sup over the union of their plans).

    A problem without a plan of some planner has no score from it (an infinite score stands
    for "no plan"); it is skipped, or scores ``+inf``, only when no planner found a plan.
    """
    first = calibrations[0]
    if first.alphas is not None:  # a score chosen per level
        raise ValueError(f"comparison.calibration_planners: the {first.score_name} score is "
                         "chosen per level on one planner's plans; leave calibration_planners "
                         "unset")
    if len(calibrations) > 1 and first.score.fit_indices:
        # each planner's profile was fitted on its own plans: their scores do not mix
        raise ValueError(f"comparison.calibration_planners: the fitted {first.score.name} "
                         "score needs a single calibration planner")
    by_problem: dict[int, list[float]] = {}
    for cal in calibrations:
        for index, score in zip(cal.problem_indices, cal.scores, strict=True):
            by_problem.setdefault(int(index), [])
            if np.isfinite(score):
                by_problem[int(index)].append(float(score))
    indices = sorted(i for i, v in by_problem.items()
                     if v or config.calibration.unplanned == "infinite")
    scores = [max(by_problem[i]) if by_problem[i] else np.inf for i in indices]
    identity = {**first.identity,
                "planner": [p for c in calibrations for p in c.identity.get("planner", [])]}
    return Calibration(
        np.array(scores), first.system, first.score,
        {**first.metadata, "calibration_planners": config.comparison.calibration_planners,
         "plans_per_problem": [c.metadata["plans_per_problem"] for c in calibrations]},
        indices, identity, first.pac_delta,
    )


def comparison_grid(config: ExperimentConfig) -> Grid:
    """The comparison's grid: every compared planner (rows named after its config entry),
    every score, no baseline."""
    return Grid(tuple(GridPlanner(p, p.name) for p in compared_planners(config)),
                tuple(s.name for s in config.calibration.score), baseline=False)


def coverage_check(summary: pd.DataFrame, calibration_planners: list[str] | None
                   ) -> pd.DataFrame:
    """Whether each planner's empirical coverage reached ``1 - α`` at each level.

    The empirical coverage of a finite test set fluctuates around its expectation, so a
    shortfall of a few problems at one level is not by itself a violation.
    """
    check = summary[["planner", "system", "beta", "alpha", "coverage", "level"]].copy()
    check["holds"] = check.coverage >= check.level
    check["calibration_planners"] = (
        " and ".join(calibration_planners) if calibration_planners else "own plans")
    check["score"] = summary.score
    return check


def run_comparison(
    config: ExperimentConfig, workers: int | None = None, progress: bool = True,
    store: ResultStore | None = None, executor: Executor | None = None,
) -> ComparisonResult:
    """Calibrate once, run every compared planner on every test problem, summarise.

    ``store`` and ``executor`` work as in :func:`~cct_drake.workflows.experiment.run_experiment`:
    finished problems are kept as they finish and a resumed comparison runs only the rest.
    """
    nominal = build.nominal_model(config.system)
    for planner_config in compared_planners(config):
        build.make_planner(planner_config, nominal)  # compile before the pool forks
    calibrations = comparison_calibrations(config, workers, progress, store, executor)
    record = None if store is None else store.phase("compare", config_hash(config))
    rows = run_grid(config, comparison_grid(config), calibrations, workers, progress, executor,
                    record, desc="compare")
    summary = summarise_grid(rows)[COMPARE_COLUMNS]
    several = len(config.calibration.score) > 1
    named = {f"{planner}_{label}_{score}" if several else f"{planner}_{label}": cal
             for (planner, label, score), cal in calibrations.items()}
    return ComparisonResult(rows[ROW_COLUMNS], summary,
                            coverage_check(summary, config.comparison.calibration_planners),
                            named)
