"""The one batch runner: planners × scores × true systems × α on the test problems.

For every test problem, planner, true system, calibration score and risk level ``alpha`` the
planner solves the tightened problem ``M_α`` on the nominal model; a returned plan is certified
(re-rolled), executed on the true system and judged (paper Sec. V metrics), and the nominal
plan's effort, path length and clearance to the original obstacles are measured. Every cell
of a test problem plans with the same seed (a paired comparison of planners and scores): the
planner's and the execution's seeds depend on the problem, the true system and the level
only. The optional nominal baseline plans once per test problem and planner on the original
problem with the same budget, and is judged at every level; its rows carry the planner's name
after :data:`BASELINE_PREFIX`. Every plan, the baseline's too, is executed under the config's
tracking law (``execution``; open loop by default).

:func:`run_grid` produces every row and summary field; the experiment
(:mod:`cct_drake.workflows.experiment`) and the planner comparison
(:mod:`cct_drake.workflows.compare`) are views of it that keep their own columns.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import partial

import numpy as np
import pandas as pd

from cct_drake.config import ExperimentConfig, PlannerConfig
from cct_drake.conformal import BoundCalibration
from cct_drake.controllers import execute
from cct_drake.planners import PlanResult, PlanStatus
from cct_drake.stats import FEW_PLANS, wilson_interval
from cct_drake.workflows import build
from cct_drake.workflows.batch.executors import Executor
from cct_drake.workflows.batch.pool import TaskRecord, run_tasks
from cct_drake.workflows.batch.seeds import task_rng
from cct_drake.workflows.evaluate import (
    PlanEvaluation,
    certified_failures,
    evaluate_plan,
    outcome_fields,
    plan_at_level,
)
from cct_drake.workflows.systems import TrueSystem

BASELINE_PREFIX = "nominal-"
"""Baseline rows carry the planner's name after this prefix (``nominal-rrt`` for the RRT)."""

ROW_FIELDS = [
    "system", "beta", "score", "alpha", "level", "problem_id", "planner", "status", "found",
    "certified", "covered", "task_completed", "q", "planning_time_s", "q_tightened",
    "iterations", "n_steps", "true_system", "control_effort", "path_length", "min_clearance",
    "fell_back", "verification_failed", "chosen_score",
]
"""Every field of a runner row; each view's results table is a selection of them.
``chosen_score`` is the score that certifies at the row's level: the row's ``score`` itself,
or for ``auto`` the candidate it chose there (:func:`chosen_score`)."""

CalibrationKey = tuple[str, str, str]
"""``(planner label, true system label, score name)`` of the calibration a cell uses."""


@dataclass(frozen=True)
class GridPlanner:
    """One planner of a grid: its config, and the name its rows carry.

    ``label`` None names the rows after the planner built from ``config`` (``rrt+trajopt``
    for trajopt whose initial guess comes from the RRT); a comparison names them after the
    config entry instead, since two entries may build planners of the same name. The
    calibrations of its cells are keyed by :attr:`key`.
    """

    config: PlannerConfig
    label: str | None = None

    @property
    def key(self) -> str:
        """The planner's part of a :data:`CalibrationKey`."""
        return self.config.name if self.label is None else self.label


@dataclass(frozen=True)
class Grid:
    """What a batch run varies over besides the test problems and the true systems.

    Attributes
    ----------
    planners : tuple of GridPlanner
        The planners, in the order their rows come.
    scores : tuple of str
        The calibration scores' names, in the order their rows come.
    baseline : bool
        Whether each planner's nominal baseline is run too.
    """

    planners: tuple[GridPlanner, ...]
    scores: tuple[str, ...]
    baseline: bool


def _plan_metrics(plan: PlanResult, problem, nominal, evaluation: PlanEvaluation | None
                  ) -> dict:
    """Effort, path length and minimum clearance of a returned plan's nominal rollout (the
    certificate's re-rollout) on the original problem; NaN without a plan."""
    if not plan.found:
        return {"control_effort": np.nan, "path_length": np.nan, "min_clearance": np.nan}
    original = problem.original()
    positions = original.positions(evaluation.certificate.nominal_states)
    return {
        "control_effort": float(nominal.dt * np.sum(plan.controls**2)),
        "path_length": float(np.sum(np.linalg.norm(np.diff(positions, axis=0), axis=1))),
        # clearance of the nominal plan to the original obstacles and walls
        "min_clearance": float(original.free_clearance(positions).min()),
    }


def chosen_score(calibration: BoundCalibration, alpha: float) -> str:
    """The name of the score certifying at level ``alpha``: the one ``auto`` chose there, or
    the calibration's own score."""
    return calibration.score_at(alpha).name


def _row(nominal, system: TrueSystem, score: str, alpha: float, index: int, planner: str,
         plan: PlanResult, q: float, evaluation: PlanEvaluation | None, q_tightened: float,
         problem, chosen: str) -> dict:
    """Every field of one cell's row (the views choose their columns)."""
    return {
        "system": nominal.name, "beta": system.beta, "score": score, "alpha": alpha,
        "level": round(1 - alpha, 10), "problem_id": index, "planner": planner,
        **outcome_fields(plan, q, evaluation, q_tightened),
        "iterations": plan.iterations, "n_steps": plan.n_steps,
        "true_system": system.label,
        **_plan_metrics(plan, problem, nominal, evaluation),
        "fell_back": bool(plan.info.get("fell_back", False)),
        "verification_failed": bool(plan.info.get("verification_failed", False)),
        "chosen_score": chosen,
    }


def run_problem(config: ExperimentConfig, grid: Grid,
                calibrations: dict[CalibrationKey, BoundCalibration], index: int) -> list[dict]:
    """Every row of test problem ``index``: each planner, true system, score and alpha (and
    each planner's baseline after its method row, when the grid has one)."""
    nominal = build.nominal_model(config.system)
    problem = build.sample_problem(config, "test", index)
    systems = build.true_systems(config.system)
    seed, alphas = config.seed, config.evaluation.alphas
    bounds = config.evaluation.task_within_state_bounds
    law = build.tracking_law(config, nominal)  # the calibration's law, for plan and baseline
    rows = []
    for entry in grid.planners:
        planner = build.make_planner(entry.config, nominal)
        label = planner.name if entry.label is None else entry.label
        baseline, baseline_runs = None, {}
        if grid.baseline:
            baseline = planner.plan(problem, task_rng(seed, "test", index, "baseline"))
        # The baseline's execution on each true system depends on neither level nor score.
        if baseline is not None and baseline.found:
            tracked = law.track(baseline.controls, x_init=problem.x_init)
            baseline_runs = {s: execute(
                system.dynamics, tracked, problem.x_init,
                task_rng(seed, "test", index, "execute-baseline", s))
                for s, system in enumerate(systems)}
        for (s, system), score in itertools.product(enumerate(systems), grid.scores):
            cal = calibrations[entry.key, system.label, score]
            for a, alpha in enumerate(alphas):
                chosen = chosen_score(cal, alpha)
                outcome = plan_at_level(planner, problem, nominal, system.dynamics, cal, alpha,
                                        task_rng(seed, "test", index, "plan", s, a),
                                        task_rng(seed, "test", index, "execute", s, a), bounds,
                                        law)
                rows.append(_row(nominal, system, score, alpha, index, label, outcome.plan,
                                 outcome.q, outcome.evaluation, outcome.q_tightened, problem,
                                 chosen))
                if baseline is None:
                    continue
                base_eval = None
                if baseline.found:
                    base_eval = evaluate_plan(baseline, problem, nominal, system.dynamics, cal,
                                              alpha, true_states=baseline_runs[s],
                                              within_state_bounds=bounds, planner=planner,
                                              law=law)
                rows.append(_row(nominal, system, score, alpha, index,
                                 BASELINE_PREFIX + label, baseline, outcome.q, base_eval, 0.0,
                                 problem, chosen))
    return rows


SUMMARY_KEYS = ["planner", "system", "true_system", "beta", "score", "alpha"]
"""What a summary row is one of: the cells of the grid."""

SUMMARY_FIELDS = [
    *SUMMARY_KEYS, "level", "n_problems", "q", "q_tightened", "coverage",
    "planner_success_rate", "task_completion_rate", "baseline_task_completion_rate",
    "median_planning_time_s", "p90_planning_time_s", "mean_control_effort", "mean_path_length",
    "mean_min_clearance", "fallback_count", "n_found", "n_baseline", "certified_failure_rate",
    "n_certified", "few_plans", "coverage_low", "coverage_high", "success_low", "success_high",
    "completion_low", "completion_high", "certified_success_rate", "chosen_score",
]
"""Every field of a summary row; each view's summary is a selection of them."""


def _interval(name: str, k: int, n: int) -> dict:
    """``{name}_low`` and ``{name}_high``: the 95 % Wilson interval of ``k`` out of ``n``."""
    low, high = wilson_interval(k, n)
    return {f"{name}_low": float(low), f"{name}_high": float(high)}


def _baseline_of(base: pd.DataFrame, key: tuple, solved_ids: set) -> pd.DataFrame:
    """The baseline rows of the method cell ``key`` on the problems it solved, found."""
    if not len(base):
        return base
    match = np.ones(len(base), dtype=bool)
    fields = dict(zip(SUMMARY_KEYS, key, strict=True))
    fields["planner"] = BASELINE_PREFIX + fields["planner"]
    for k, v in fields.items():
        match &= base[k].isna().to_numpy() if pd.isna(v) else (base[k] == v).to_numpy()
    b = base[match]
    return b[b.problem_id.isin(solved_ids) & b.found]


def summarise_grid(results: pd.DataFrame) -> pd.DataFrame:
    """One row per planner, system, true system, beta, score and alpha, with every metric.

    ``coverage``, ``task_completion_rate`` and the effort, length and clearance means are over
    the returned plans; ``planner_success_rate`` over all test problems; planning times over
    the calls that ran (not those whose tightened problem was empty by construction, which
    return at once); ``certified_success_rate`` (certified plans over all test problems) is
    below ``planner_success_rate`` where the certificate rejected returned plans (a
    deployment-matched radius above the pilot the problem was tightened by); the baseline's
    task completion over the problems where the tightened planner returned a plan (and the
    baseline did); ``chosen_score`` is the score certifying at the level. ``few_plans`` marks
    the cells with fewer than :data:`~cct_drake.stats.FEW_PLANS` returned plans; the
    ``_low``/``_high`` pairs are 95 % Wilson intervals, since a coverage on a few dozen plans
    can fall below ``1 - α`` by chance alone.
    """
    rows = []
    is_baseline = results.planner.str.startswith(BASELINE_PREFIX)
    method, base = results[~is_baseline], results[is_baseline]
    for key, group in method.groupby(SUMMARY_KEYS, dropna=False, sort=False):
        found = group[group.found]
        b = _baseline_of(base, key, set(found.problem_id))
        times = group[group.status != PlanStatus.INFEASIBLE.value].planning_time_s.to_numpy()
        fields = dict(zip(SUMMARY_KEYS, key, strict=True))
        rows.append({
            **fields, "level": round(1 - fields["alpha"], 10), "n_problems": len(group),
            "q": float(group.q.iloc[0]), "q_tightened": float(group.q_tightened.iloc[0]),
            "coverage": found.covered.mean() if len(found) else np.nan,
            "planner_success_rate": group.found.mean(),
            "task_completion_rate": found.task_completed.mean() if len(found) else np.nan,
            "baseline_task_completion_rate": b.task_completed.mean() if len(b) else np.nan,
            "median_planning_time_s": float(np.median(times)) if len(times) else np.nan,
            "p90_planning_time_s": float(np.quantile(times, 0.9)) if len(times) else np.nan,
            "mean_control_effort": found.control_effort.mean(),
            "mean_path_length": found.path_length.mean(),
            "mean_min_clearance": found.min_clearance.mean(),
            "fallback_count": int(group.fell_back.sum()),
            "n_found": len(found), "n_baseline": len(b),
            "certified_failure_rate": certified_failures(group) / len(group),
            "n_certified": int(group.certified.sum()),
            "few_plans": len(found) < FEW_PLANS,  # coverage and completion are noise there
            **_interval("coverage", found.covered.sum(), len(found)),
            **_interval("success", group.found.sum(), len(group)),
            **_interval("completion", found.task_completed.sum(), len(found)),
            "certified_success_rate": group.certified.mean(),
            "chosen_score": group.chosen_score.iloc[0],
        })
    return pd.DataFrame(rows, columns=SUMMARY_FIELDS)


def run_grid(
    config: ExperimentConfig, grid: Grid, calibrations: dict[CalibrationKey, BoundCalibration],
    workers: int | None = None, progress: bool = True, executor: Executor | None = None,
    record: TaskRecord | None = None, desc: str = "test problems",
) -> pd.DataFrame:
    """Every row of every test problem of ``config`` (:func:`run_problem`), in order.

    ``record`` keeps each problem's rows as it finishes (and supplies those finished
    earlier); ``executor`` says where problems run (default: a local pool of ``workers``).
    """
    per_problem = run_tasks(
        partial(run_problem, config, grid, calibrations), range(config.evaluation.n_problems),
        workers, desc=desc, progress=progress, executor=executor, record=record,
    )
    return pd.DataFrame([r for rows in per_problem for r in rows], columns=ROW_FIELDS)
