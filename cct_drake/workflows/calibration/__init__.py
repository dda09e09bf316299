"""Calibrating: the methods that turn calibration problems into calibrations, as a table.

Every method starts from the same step (:mod:`~cct_drake.workflows.calibration.problem_scores`:
plan each calibration problem, execute the plans on the true systems, keep the deviations) and
makes one calibration per true system and score:

``sup-over-plans`` (:mod:`~cct_drake.workflows.calibration.sup_over_plans`)
    The paper's: the quantile of each problem's largest deviation over its plans.
``deployment-matched`` (:mod:`~cct_drake.workflows.calibration.matched`)
    A pilot radius per level, then the quantile of deployed plans' scores.

The ``auto`` score (:mod:`~cct_drake.workflows.calibration.auto_score`) chooses its score per
level within either. :data:`METHODS` maps ``calibration.method`` to the method's
:class:`~cct_drake.workflows.calibration.method.Method`; the identities a calibration is bound
to are made in :mod:`~cct_drake.workflows.calibration.identity`.
"""

from __future__ import annotations

from cct_drake.config import ExperimentConfig
from cct_drake.conformal import BoundCalibration
from cct_drake.workflows.batch.executors import Executor
from cct_drake.workflows.batch.store import ResultStore
from cct_drake.workflows.calibration.identity import calibration_identity, planner_form
from cct_drake.workflows.calibration.matched import DEPLOYMENT_MATCHED
from cct_drake.workflows.calibration.method import Method
from cct_drake.workflows.calibration.sup_over_plans import SUP_OVER_PLANS

METHODS: dict[str, Method] = {m.name: m for m in (SUP_OVER_PLANS, DEPLOYMENT_MATCHED)}
"""``calibration.method`` -> the method."""


def calibrate_scores(
    config: ExperimentConfig, workers: int | None = None, progress: bool = True,
    store: ResultStore | None = None, executor: Executor | None = None,
) -> dict[tuple[str, str], BoundCalibration]:
    """One calibration per true system and score, keyed by ``(label, score name)``, made with
    the plans of ``config.planner`` by ``config.calibration.method``.

    A score with a fitted profile is fitted on the first ``n_fit`` calibration problems and
    takes its quantile on the others; the other scores use every problem. ``store`` keeps
    every calibration problem's deviations as it finishes (and supplies those finished
    earlier); ``executor`` says where problems run (default: a local pool of ``workers``).
    """
    method = METHODS[config.calibration.method]
    return method.calibrate(config, workers, progress, store, executor)


def calibrate(
    config: ExperimentConfig, workers: int | None = None, progress: bool = True,
    store: ResultStore | None = None, executor: Executor | None = None,
) -> dict[str, BoundCalibration]:
    """The calibrations of the config's first score, keyed by the true system's label."""
    first = config.calibration.score[0].name
    calibrations = calibrate_scores(config, workers, progress, store, executor)
    return {label: cal for (label, score), cal in calibrations.items() if score == first}


def named_calibrations(config: ExperimentConfig,
                       calibrations: dict) -> dict[str, BoundCalibration]:
    """``calibrate_scores``' result keyed by file-name labels: the true system's label
    (``beta=0.05``) with one score, ``f"{label}_{score}"`` with several."""
    several = len(config.calibration.score) > 1
    return {f"{label}_{score}" if several else label: cal
            for (label, score), cal in calibrations.items()}


__all__ = ["METHODS", "Method", "calibrate", "calibrate_scores", "calibration_identity",
           "named_calibrations", "planner_form"]
