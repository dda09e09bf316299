"""Planner comparison: several planners on the same problems, calibration and α grid.

Every planner of the config's ``planners`` list solves the same tightened test problems (same
calibration, same ``q_α``, same per-task seeds), and each returned plan is certified, executed
and judged exactly as in :mod:`cct_drake.workflows.experiment`. The summary has one row per
planner, true system and ``alpha`` with the columns of :data:`COMPARE_COLUMNS`.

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
from functools import partial

import numpy as np
import pandas as pd

from cct_drake.config import ExperimentConfig
from cct_drake.conformal import Calibration
from cct_drake.planners import PlanResult, PlanStatus
from cct_drake.workflows import build
from cct_drake.workflows.calibrate import calibrate
from cct_drake.workflows.evaluate import certified_failures, outcome_fields, plan_at_level
from cct_drake.workflows.executors import Executor
from cct_drake.workflows.pool import run_tasks
from cct_drake.workflows.seeds import task_rng
from cct_drake.workflows.store import ResultStore, config_hash

COMPARE_COLUMNS = [
    "planner", "system", "beta", "alpha", "n_problems", "planner_success_rate",
    "task_completion_rate", "coverage", "median_planning_time_s", "p90_planning_time_s",
    "mean_control_effort", "mean_path_length", "mean_min_clearance", "fallback_count",
    "certified_failure_rate", "n_found", "n_certified", "true_system", "q", "q_tightened",
]
ROW_COLUMNS = [
    "planner", "system", "beta", "alpha", "problem_id", "status", "found", "certified",
    "covered", "task_completed", "q", "planning_time_s", "control_effort", "path_length",
    "min_clearance", "fell_back", "verification_failed", "true_system", "q_tightened",
]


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
) -> dict[str, dict[str, Calibration]]:
    """Per compared planner, one calibration per true system (see the module docstring)."""
    compared = compared_planners(config)

    def own(planner_config):
        return calibrate(config.model_copy(update={"planner": planner_config}), workers,
                         progress, store=store, executor=executor)

    names = config.comparison.calibration_planners
    if names is None:
        return {p.name: own(p) for p in compared}
    if config.calibration.method != "sup-over-plans":
        raise ValueError("comparison.calibration_planners: a shared calibration set needs "
                         "calibration.method: sup-over-plans")
    per_planner = [own(config.planner_named(name)) for name in names]
    shared = {label: _mixed([c[label] for c in per_planner], config)
              for label in per_planner[0]}
    return {p.name: shared for p in compared}


def _mixed(calibrations: list[Calibration], config: ExperimentConfig) -> Calibration:
    """One calibration whose score of a problem is the largest over the plans of several
    planners' calibrations (the sup over the union of their plans).

    A problem without a plan of some planner has no score from it (an infinite score stands
    for "no plan"); it is skipped, or scores ``+inf``, only when no planner found a plan.
    """
    first = calibrations[0]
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
        indices, identity,
    )


def _plan_row(planner_name, system, alpha, index, plan: PlanResult, q, problem, nominal,
              evaluation, q_tightened) -> dict:
    row = {
        "planner": planner_name, "system": nominal.name, "beta": system.beta, "alpha": alpha,
        "problem_id": index, **outcome_fields(plan, q, evaluation, q_tightened),
        "true_system": system.label,
        "control_effort": np.nan, "path_length": np.nan, "min_clearance": np.nan,
        "fell_back": bool(plan.info.get("fell_back", False)),
        "verification_failed": bool(plan.info.get("verification_failed", False)),
    }
    if plan.found:
        # metrics of the nominal plan on the original problem (the certificate's re-rollout)
        original = problem.original()
        positions = original.positions(evaluation.certificate.nominal_states)
        row["control_effort"] = float(nominal.dt * np.sum(plan.controls**2))
        row["path_length"] = float(np.sum(np.linalg.norm(np.diff(positions, axis=0), axis=1)))
        # clearance of the nominal plan to the original obstacles and walls
        row["min_clearance"] = float(original.free_clearance(positions).min())
    return row


def compare_test_problem(
    config: ExperimentConfig, calibrations: dict[str, dict[str, Calibration]], index: int
) -> list[dict]:
    """Rows of test problem ``index`` for every compared planner, true system and alpha.

    ``calibrations[planner][label]`` is the calibration a planner is certified with.
    """
    nominal = build.nominal_model(config.system)
    problem = build.sample_problem(config, "test", index)
    rows = []
    for planner_config in compared_planners(config):
        planner = build.make_planner(planner_config, nominal)
        for s, system in enumerate(build.true_systems(config.system)):
            cal = calibrations[planner_config.name][system.label]
            for a, alpha in enumerate(config.evaluation.alphas):
                outcome = plan_at_level(
                    planner, problem, nominal, system.dynamics, cal, alpha,
                    task_rng(config.seed, "test", index, "plan", s, a),
                    task_rng(config.seed, "test", index, "execute", s, a),
                    config.evaluation.task_within_state_bounds)
                q, plan, evaluation = outcome.q, outcome.plan, outcome.evaluation
                rows.append(_plan_row(planner_config.name, system, alpha, index, plan, q,
                                      problem, nominal, evaluation, outcome.q_tightened))
    return rows


def summarise_comparison(results: pd.DataFrame) -> pd.DataFrame:
    """One row per planner, system, beta and alpha (columns :data:`COMPARE_COLUMNS`).

    Success is over all test problems; planning times over the calls that ran (not those
    whose tightened problem was empty by construction, which return at once); coverage, task
    completion, effort, length and clearance over the returned plans.
    """
    rows = []
    keys = ["planner", "system", "true_system", "beta", "alpha"]
    for key, group in results.groupby(keys, dropna=False, sort=False):
        found = group[group.found]
        ran = group[group.status != PlanStatus.INFEASIBLE.value]
        times = ran.planning_time_s.to_numpy()
        rows.append({
            **dict(zip(keys, key, strict=True)),
            "n_problems": len(group),
            "planner_success_rate": group.found.mean(),
            "task_completion_rate": found.task_completed.mean() if len(found) else np.nan,
            "coverage": found.covered.mean() if len(found) else np.nan,
            "median_planning_time_s": float(np.median(times)) if len(times) else np.nan,
            "p90_planning_time_s": float(np.quantile(times, 0.9)) if len(times) else np.nan,
            "mean_control_effort": found.control_effort.mean(),
            "mean_path_length": found.path_length.mean(),
            "mean_min_clearance": found.min_clearance.mean(),
            "fallback_count": int(group.fell_back.sum()),
            "certified_failure_rate": certified_failures(group) / len(group),
            "n_found": len(found), "n_certified": int(group.certified.sum()),
            "q": float(group.q.iloc[0]), "q_tightened": float(group.q_tightened.iloc[0]),
        })
    return pd.DataFrame(rows, columns=COMPARE_COLUMNS)


def coverage_check(summary: pd.DataFrame, calibration_planners: list[str] | None
                   ) -> pd.DataFrame:
    """Whether each planner's empirical coverage reached ``1 - α`` at each level.

    The empirical coverage of a finite test set fluctuates around its expectation, so a
    shortfall of a few problems at one level is not by itself a violation.
    """
    check = summary[["planner", "system", "beta", "alpha", "coverage"]].copy()
    check["level"] = (1 - check.alpha).round(10)
    check["holds"] = check.coverage >= check.level
    check["calibration_planners"] = (
        " and ".join(calibration_planners) if calibration_planners else "own plans")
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
    per_problem = run_tasks(
        partial(compare_test_problem, config, calibrations), range(config.evaluation.n_problems),
        workers, desc="compare", progress=progress, executor=executor, record=record,
    )
    results = pd.DataFrame([r for rows in per_problem for r in rows], columns=ROW_COLUMNS)
    summary = summarise_comparison(results)
    named = {f"{planner}_{label}": cal for planner, by_label in calibrations.items()
             for label, cal in by_label.items()}
    return ComparisonResult(results, summary,
                            coverage_check(summary, config.comparison.calibration_planners),
                            named)
