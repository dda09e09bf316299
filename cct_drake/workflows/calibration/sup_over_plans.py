"""The paper's method, ``sup-over-plans``: the quantile of every problem's largest deviation.

A calibration problem's score is the largest deviation over its ``plans_per_problem`` plans of
the *original* problem (:mod:`~cct_drake.workflows.calibration.problem_scores`: paper eq.
``ideal-score``, approximated as in Rem. ``practical-score``); ``q_α`` is the conformal
quantile of those scores (:class:`~cct_drake.conformal.Calibration`). A fitted score's shape is
fitted on the first ``n_fit`` problems and the quantile taken on the others; ``auto`` chooses
its score per level on that fit split (:mod:`~cct_drake.workflows.calibration.auto_score`).
The guarantee is in :mod:`cct_drake.conformal.calibration`.
"""

from __future__ import annotations

import numpy as np

from cct_drake.config import CalibrationConfig, ExperimentConfig, ScoreConfig, candidate_key
from cct_drake.conformal import Calibration, LevelwiseCalibration
from cct_drake.workflows import build
from cct_drake.workflows.batch.executors import Executor
from cct_drake.workflows.batch.store import ResultStore
from cct_drake.workflows.calibration.auto_score import choose_scores
from cct_drake.workflows.calibration.identity import calibration_identity
from cct_drake.workflows.calibration.method import Method
from cct_drake.workflows.calibration.problem_scores import (
    ProblemScores,
    calibration_keys,
    calibration_metadata,
    score_problems,
)
from cct_drake.workflows.systems import system_by_id, true_systems


def calibrate_sup_over_plans(
    config: ExperimentConfig, workers: int | None = None, progress: bool = True,
    store: ResultStore | None = None, executor: Executor | None = None,
) -> dict[tuple[str, str], Calibration | LevelwiseCalibration]:
    """One calibration per true system and score, keyed ``(label, score name)``, from the
    deviations of every calibration problem."""
    results = score_problems(config, range(config.calibration.n_problems), workers, progress,
                             store, executor)
    return {key: sup_over_plans(config, results, *key, workers=workers, progress=progress,
                                store=store, executor=executor)
            for key in calibration_keys(config)}


def sup_over_plans(config: ExperimentConfig, results: list[ProblemScores], label: str,
                   score_name: str, workers: int | None = None, progress: bool = True,
                   store: ResultStore | None = None, executor: Executor | None = None,
                   system=None) -> Calibration | LevelwiseCalibration:
    """The paper's calibration of one true system and score from every problem's scores.

    The fit split of a fitted score is the first ``n_fit`` problems; the quantile takes the
    others, less those without a plan under ``unplanned: skip``. ``auto`` gives a
    :class:`~cct_drake.conformal.LevelwiseCalibration`: at each level, the calibration of the
    candidate chosen there (:mod:`~cct_drake.workflows.calibration.auto_score`, whose
    selection problems are judged on ``executor`` and kept in ``store``). ``system`` is the
    true system the envelopes were measured on (default: the config's system labelled
    ``label``; a recorded one for :mod:`cct_drake.workflows.recorded_calibration`).
    """
    nominal = build.nominal_model(config.system)
    system = system or system_by_id(true_systems(config.system), label)
    spec = next(s for s in config.calibration.score if s.name == score_name)
    identity = calibration_identity(config, SUP_OVER_PLANS, system, spec, [config.planner],
                                    nominal)
    n_fit = spec.n_fit(len(results))
    metadata = calibration_metadata(config, system, nominal, [r.n_plans for r in results],
                                    len(results) - n_fit)
    if spec.name != "auto":
        return _one_score(config, results, label, spec, spec.name, n_fit, nominal, identity,
                          metadata)
    choices, splits = choose_scores(config, results, label, spec, nominal, n_fit,
                                    len(results) - n_fit, workers, progress, store, executor)
    metadata = {**metadata, "auto": {**splits, "levels": [c.to_dict() for c in choices]}}
    # The quantile split is auto's (not the candidate's own): the choice saw all of F.
    chosen = {c.chosen.name: c.chosen for c in choices}
    by_candidate = {name: _one_score(config, results, label, candidate,
                                     candidate_key(candidate), n_fit, nominal, identity,
                                     metadata)
                    for name, candidate in chosen.items()}
    return LevelwiseCalibration({c.alpha: by_candidate[c.chosen.name] for c in choices},
                                nominal.name, spec.name, metadata, identity)


def _one_score(config: ExperimentConfig, results: list[ProblemScores], label: str,
               spec: ScoreConfig, key: str, n_fit: int, nominal, identity: dict,
               metadata: dict) -> Calibration:
    """The calibration of the score ``spec`` whose deviations are under envelope ``key``: a
    fitted shape fitted on the first ``n_fit`` problems, the quantile on the others."""
    n = len(results)
    planned = np.array([r.n_plans > 0 for r in results])
    fit = np.arange(n_fit)
    envelopes = np.stack([r.envelopes[label][key] for r in results])
    score = build.make_score(spec, nominal, envelopes[fit] if spec.fitted else None, fit)
    quantile = np.arange(n_fit, n)
    if config.calibration.unplanned == "skip":
        quantile = quantile[planned[quantile]]
    scores = np.array([results[i].score(score, label, key) for i in quantile])
    return Calibration(scores, system=nominal.name, score=score, problem_indices=quantile,
                       identity=identity, metadata=metadata,
                       pac_delta=config.calibration.pac_delta)


def _identity_options(calibration: CalibrationConfig) -> dict:
    return {"plans_per_problem": calibration.plans_per_problem,
            "max_attempts_per_problem": calibration.attempts}


SUP_OVER_PLANS = Method(Calibration.method, calibrate_sup_over_plans, _identity_options,
                        per_level=False, pools_planners=True)
"""The paper's method (:class:`~cct_drake.workflows.calibration.method.Method`)."""
