"""The paper's experiment: calibrate, then plan on tightened test problems and evaluate.

For every test problem, true system and risk level ``alpha`` the planner solves the tightened
problem ``M_α`` on the nominal model; a returned plan is certified (re-rolled), executed on the
true system and judged (paper Sec. V metrics). The nominal baseline plans once per test problem
on the original problem with the same planner and budget, and is judged at every ``alpha`` on
the problems where the tightened planner returned a plan. With several calibration scores,
every score is run on the same test problems with the same planner seeds (a paired
comparison), and every row carries its ``score``.

With a result store, each test problem's rows are stored as the problem finishes, under the
hash of the whole config; a resumed run reads them back and runs only the missing problems.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import partial

import numpy as np
import pandas as pd

from cct_drake.config import ExperimentConfig
from cct_drake.conformal import Calibration
from cct_drake.planners import PlanResult
from cct_drake.stats import FEW_PLANS, wilson_interval
from cct_drake.workflows import build
from cct_drake.workflows.calibrate import calibrate_scores, named_calibrations
from cct_drake.workflows.evaluate import (
    certified_failures,
    evaluate_plan,
    outcome_fields,
    plan_at_level,
)
from cct_drake.workflows.executors import Executor
from cct_drake.workflows.pool import run_tasks
from cct_drake.workflows.seeds import task_rng
from cct_drake.workflows.store import ResultStore, config_hash

BASELINE_PREFIX = "nominal-"
"""Baseline rows carry the planner's name after this prefix (``nominal-rrt`` for the RRT)."""

RESULT_COLUMNS = [
    "system", "beta", "score", "alpha", "level", "problem_id", "planner", "status", "found",
    "certified", "covered", "task_completed", "q", "planning_time_s", "iterations", "n_steps",
    "true_system", "q_tightened",
]
SUMMARY_COLUMNS = [
    "system", "beta", "alpha", "n_problems", "q", "coverage", "planner_success_rate",
    "task_completion_rate", "baseline_task_completion_rate", "score", "level", "n_found",
    "n_baseline", "certified_failure_rate", "true_system", "q_tightened", "n_certified",
    "few_plans", "coverage_low", "coverage_high", "success_low", "success_high",
    "completion_low", "completion_high",
]
"""Summary columns; ``certified_failure_rate`` is P(found, certified and task failed) over all
test problems, the quantity the guarantee bounds by ``alpha``; ``true_system`` is the true
system's label (``beta=0.05``, ``gain=0.8``), which tells apart systems of equal ``beta``."""


@dataclass(frozen=True, eq=False)
class ExperimentResult:
    """Per-plan rows, the per-level summary, and the calibrations used.

    ``calibrations`` is keyed by the true system's label (``beta=0.05``) when the config has
    one score, by ``f"{label}_{score}"`` (``beta=0.05_time-normalized``) when it has several.
    """

    results: pd.DataFrame
    summary: pd.DataFrame
    calibrations: dict[str, Calibration]


def _row(system, true_system, score, alpha, index, planner, plan: PlanResult, q,
         evaluation=None, q_tightened=None) -> dict:
    return {
        "system": system, "beta": true_system.beta, "score": score, "alpha": alpha,
        "level": round(1 - alpha, 10), "problem_id": index, "planner": planner,
        **outcome_fields(plan, q, evaluation, q_tightened),
        "iterations": plan.iterations, "n_steps": plan.n_steps,
        "true_system": true_system.label,
    }


def run_test_problem(
    config: ExperimentConfig, calibrations: dict[tuple[str, str], Calibration], index: int
) -> list[dict]:
    """All rows of test problem ``index``: every true system, score and alpha, and the baseline.

    ``calibrations`` is keyed by ``(true system label, score name)``.
    """
    nominal = build.nominal_model(config.system)
    planner = build.make_planner(config.planner, nominal)
    problem = build.sample_problem(config, "test", index)
    seed = config.seed
    baseline = None
    if config.evaluation.baseline:
        baseline = planner.plan(problem, task_rng(seed, "test", index, "baseline"))
    systems = build.true_systems(config.system)
    # The baseline's execution on each true system does not depend on the level or the score.
    baseline_runs = {}
    if baseline is not None and baseline.found:
        baseline_runs = {s: system.dynamics.rollout(problem.x_init, baseline.controls,
                                                    task_rng(seed, "test", index,
                                                             "execute-baseline", s))
                         for s, system in enumerate(systems)}
    rows = []
    bounds = config.evaluation.task_within_state_bounds
    for (s, system), spec in itertools.product(enumerate(systems), config.calibration.score):
        cal = calibrations[system.label, spec.name]
        for a, alpha in enumerate(config.evaluation.alphas):
            outcome = plan_at_level(planner, problem, nominal, system.dynamics, cal, alpha,
                                    task_rng(seed, "test", index, "plan", s, a),
                                    task_rng(seed, "test", index, "execute", s, a), bounds)
            q, plan, evaluation = outcome.q, outcome.plan, outcome.evaluation
            rows.append(_row(nominal.name, system, spec.name, alpha, index, planner.name,
                             plan, q, evaluation, outcome.q_tightened))
            if baseline is not None:
                base_eval = None
                if baseline.found:
                    base_eval = evaluate_plan(baseline, problem, nominal, system.dynamics, cal,
                                              alpha, true_states=baseline_runs[s],
                                              within_state_bounds=bounds)
                rows.append(_row(nominal.name, system, spec.name, alpha, index,
                                 BASELINE_PREFIX + planner.name, baseline, q, base_eval, 0.0))
    return rows


def summarise(results: pd.DataFrame) -> pd.DataFrame:
    """One row per system, beta, score and alpha with the paper's three metrics and the baseline.

    ``coverage`` and ``task_completion_rate`` are fractions of the returned plans;
    ``planner_success_rate`` is a fraction of all test problems; the baseline's task completion
    is over the problems where the tightened planner returned a plan (and the baseline did).
    ``q`` is the conformal quantile: the tube radius for the constant scores, the factor of
    the profile ``σ_t`` for the time-normalized one. ``few_plans`` marks the cells with fewer
    than :data:`~cct_drake.stats.FEW_PLANS` returned plans; ``coverage_low``/``_high``,
    ``success_low``/``_high`` and ``completion_low``/``_high`` give the rates' 95 % Wilson
    intervals (over the returned plans, the test problems, the returned plans), since a
    coverage on a few dozen plans can fall below ``1 - α`` by chance alone.
    """
    rows = []
    keys = ["system", "true_system", "beta", "score", "alpha"]
    is_baseline = results.planner.str.startswith(BASELINE_PREFIX)
    method = results[~is_baseline]
    base = results[is_baseline]
    for key, group in method.groupby(keys, dropna=False, sort=False):
        found = group[group.found]
        solved_ids = set(found.problem_id)
        if len(base):
            match = np.ones(len(base), dtype=bool)
            for k, v in zip(keys, key, strict=True):
                match &= base[k].isna().to_numpy() if pd.isna(v) else (base[k] == v).to_numpy()
            b = base[match]
            b = b[b.problem_id.isin(solved_ids) & b.found]
        else:
            b = base
        fields = dict(zip(keys, key, strict=True))
        rows.append({
            **fields, "level": round(1 - fields["alpha"], 10), "n_problems": len(group),
            "q": float(group.q.iloc[0]), "q_tightened": float(group.q_tightened.iloc[0]),
            "coverage": found.covered.mean() if len(found) else np.nan,
            "planner_success_rate": group.found.mean(),
            "task_completion_rate": found.task_completed.mean() if len(found) else np.nan,
            "baseline_task_completion_rate": b.task_completed.mean() if len(b) else np.nan,
            "n_found": len(found), "n_baseline": len(b),
            "certified_failure_rate": certified_failures(group) / len(group),
            "n_certified": int(group.certified.sum()),
            "few_plans": len(found) < FEW_PLANS,  # coverage and completion are noise there
            **_interval("coverage", found.covered.sum(), len(found)),
            **_interval("success", group.found.sum(), len(group)),
            **_interval("completion", found.task_completed.sum(), len(found)),
        })
    return pd.DataFrame(rows, columns=SUMMARY_COLUMNS)


def _interval(name: str, k: int, n: int) -> dict:
    """``{name}_low`` and ``{name}_high``: the 95 % Wilson interval of ``k`` out of ``n``."""
    low, high = wilson_interval(k, n)
    return {f"{name}_low": float(low), f"{name}_high": float(high)}


def run_experiment(
    config: ExperimentConfig, workers: int | None = None, progress: bool = True,
    store: ResultStore | None = None, executor: Executor | None = None,
    calibration_store: ResultStore | None = None,
) -> ExperimentResult:
    """Calibrate every true system, run every test problem, and summarise.

    ``store`` keeps every finished calibration and test problem (and supplies those finished
    earlier, see :mod:`cct_drake.workflows.store`); ``calibration_store``, if given, keeps
    the calibration problems instead (a cache shared between runs); ``executor`` says where
    problems run (default: a local pool of ``workers`` processes).
    """
    calibrations = calibrate_scores(config, workers, progress,
                                    store=calibration_store or store, executor=executor)
    record = None if store is None else store.phase("test", config_hash(config))
    per_problem = run_tasks(
        partial(run_test_problem, config, calibrations), range(config.evaluation.n_problems),
        workers, desc="test problems", progress=progress, executor=executor, record=record,
    )
    results = pd.DataFrame([r for rows in per_problem for r in rows], columns=RESULT_COLUMNS)
    return ExperimentResult(results, summarise(results),
                            named_calibrations(config, calibrations))
