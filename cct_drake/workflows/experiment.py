"""The paper's experiment: calibrate, then plan on tightened test problems and evaluate.

A view of the batch runner (:mod:`cct_drake.workflows.runner`) with one planner, the config's
planner: for every test problem, true system, score and risk level ``alpha`` the planner
solves the tightened problem ``M_α``; a returned plan is certified, executed on the true
system and judged (paper Sec. V metrics). The nominal baseline plans once per test problem
on the original problem with the same planner and budget, and is judged at every ``alpha`` on
the problems where the tightened planner returned a plan. With several calibration scores,
every score is run on the same test problems with the same planner seeds (a paired
comparison), and every row carries its ``score``.

With a result store, each test problem's rows are stored as the problem finishes, under the
hash of the whole config; a resumed run reads them back and runs only the missing problems.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from cct_drake.config import ExperimentConfig
from cct_drake.conformal import Calibration
from cct_drake.workflows.batch.executors import Executor
from cct_drake.workflows.batch.store import ResultStore, config_hash
from cct_drake.workflows.calibration import calibrate_scores, named_calibrations
from cct_drake.workflows.runner import (
    BASELINE_PREFIX,
    CalibrationKey,
    Grid,
    GridPlanner,
    run_grid,
    run_problem,
    summarise_grid,
)

__all__ = ["BASELINE_PREFIX", "RESULT_COLUMNS", "SUMMARY_COLUMNS", "ExperimentResult",
           "experiment_grid", "run_experiment", "run_test_problem"]

RESULT_COLUMNS = [
    "system", "beta", "score", "alpha", "level", "problem_id", "planner", "status", "found",
    "certified", "covered", "task_completed", "q", "planning_time_s", "iterations", "n_steps",
    "true_system", "q_tightened", "chosen_score",
]
SUMMARY_COLUMNS = [
    "system", "beta", "alpha", "n_problems", "q", "coverage", "planner_success_rate",
    "task_completion_rate", "baseline_task_completion_rate", "score", "level", "n_found",
    "n_baseline", "certified_failure_rate", "true_system", "q_tightened", "n_certified",
    "few_plans", "coverage_low", "coverage_high", "success_low", "success_high",
    "completion_low", "completion_high", "certified_success_rate", "chosen_score",
]
"""Summary columns; ``certified_failure_rate`` is P(found, certified and task failed) over all
test problems, the quantity the guarantee bounds by ``alpha``; ``true_system`` is the true
system's label (``beta=0.05``, ``gain=0.8``), which tells apart systems of equal ``beta``.
The fields are :func:`~cct_drake.workflows.runner.summarise_grid`'s."""


@dataclass(frozen=True, eq=False)
class ExperimentResult:
    """Per-plan rows, the per-level summary, and the calibrations used.

    ``calibrations`` is keyed by the true system's label (``beta=0.05``) when the config has
    one score, by ``f"{label}_{score}"`` (``beta=0.05_time-normalized``) when it has several.
    """

    results: pd.DataFrame
    summary: pd.DataFrame
    calibrations: dict[str, Calibration]


def experiment_grid(config: ExperimentConfig) -> Grid:
    """The experiment's grid: the config's planner, every score, the baseline if asked."""
    return Grid((GridPlanner(config.planner),), tuple(s.name for s in config.calibration.score),
                config.evaluation.baseline)


def _keyed(config: ExperimentConfig, calibrations: dict[tuple[str, str], Calibration]
           ) -> dict[CalibrationKey, Calibration]:
    """``calibrate_scores``' result keyed for the runner (the planner is the config's)."""
    return {(config.planner.name, label, score): cal
            for (label, score), cal in calibrations.items()}


def run_test_problem(
    config: ExperimentConfig, calibrations: dict[tuple[str, str], Calibration], index: int
) -> list[dict]:
    """All rows of test problem ``index``: every true system, score and alpha, and the baseline.

    ``calibrations`` is keyed by ``(true system label, score name)``; the rows carry every
    field of :data:`~cct_drake.workflows.runner.ROW_FIELDS`.
    """
    return run_problem(config, experiment_grid(config), _keyed(config, calibrations), index)


def run_experiment(
    config: ExperimentConfig, workers: int | None = None, progress: bool = True,
    store: ResultStore | None = None, executor: Executor | None = None,
    calibration_store: ResultStore | None = None,
) -> ExperimentResult:
    """Calibrate every true system, run every test problem, and summarise.

    ``store`` keeps every finished calibration and test problem (and supplies those finished
    earlier, see :mod:`cct_drake.workflows.batch.store`); ``calibration_store``, if given, keeps
    the calibration problems instead (a cache shared between runs); ``executor`` says where
    problems run (default: a local pool of ``workers`` processes).
    """
    calibrations = calibrate_scores(config, workers, progress,
                                    store=calibration_store or store, executor=executor)
    record = None if store is None else store.phase("test", config_hash(config))
    rows = run_grid(config, experiment_grid(config), _keyed(config, calibrations), workers,
                    progress, executor, record, desc="test problems")
    return ExperimentResult(rows[RESULT_COLUMNS], summarise_grid(rows)[SUMMARY_COLUMNS],
                            named_calibrations(config, calibrations))
