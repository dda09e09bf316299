"""Executing a plan on the true system and scoring the outcome (paper Sec. V metrics).

A plan is executed under a tracking law (:mod:`cct_drake.controllers`); without one it is
executed open loop, the paper's execution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cct_drake.conformal import Calibration, Certificate
from cct_drake.controllers import OpenLoop, TrackingLaw, execute
from cct_drake.dynamics import Dynamics
from cct_drake.planners import Planner, PlanResult, PlanStatus
from cct_drake.problems import PlanningProblem
from cct_drake.workflows.calibration.identity import planner_form


@dataclass(frozen=True, eq=False)
class PlanEvaluation:
    """A plan certified, executed and judged.

    Attributes
    ----------
    certificate : Certificate
        The α-certificate of the plan's controls against the original problem.
    true_states : numpy.ndarray, shape (T + 1, n), or None
        Execution of the controls on the true system from ``x_init`` (None without a true
        system to execute on: a recorded calibration's).
    covered : bool or None
        The true trajectory stays inside the nominal tube at every step.
    task_completed : bool or None
        The true trajectory is free at every step and ends in the goal.
    """

    certificate: Certificate
    true_states: np.ndarray | None
    covered: bool | None
    task_completed: bool | None


def evaluate_plan(
    plan: PlanResult,
    problem: PlanningProblem,
    nominal: Dynamics,
    true_system: Dynamics | None,
    calibration: Calibration,
    alpha: float,
    rng: np.random.Generator | None = None,
    true_states: np.ndarray | None = None,
    within_state_bounds: bool = False,
    planner: Planner | None = None,
    law: TrackingLaw | None = None,
) -> PlanEvaluation:
    """Certify ``plan`` at level ``alpha``, execute it on ``true_system`` and judge it.

    The execution draws its disturbance from ``rng``; a caller judging one plan at several
    levels passes the execution it already has as ``true_states`` instead (it does not depend
    on the level). The task is the paper's: the true trajectory is free at every step and
    ends in the goal; with ``within_state_bounds`` it must also stay within the state bounds
    (``evaluation.task_within_state_bounds``); without ``true_system`` (None) the plan is
    certified only. ``planner`` made the plan: a
    deployment-matched calibration certifies only its own planner's plans and needs it
    (:meth:`~cct_drake.conformal.calibration.BoundCalibration.certify`). ``law`` is the
    tracking law the plan is executed under (None: open loop); a calibration made under
    another law is refused (:class:`~cct_drake.conformal.CalibrationMismatch`).
    """
    if not plan.found:
        raise ValueError("only found plans can be evaluated")
    original = problem.original()
    # only a calibration whose radius holds for its own planner's plans compares the planner
    needed = planner is not None and calibration.plans_of_its_planner
    form = planner_form(planner) if needed else None
    certificate = calibration.certify(plan.controls, original, nominal, alpha, form)
    law = law or OpenLoop(nominal)
    calibration.check_execution(law.identity() if law.closed_loop else None)
    if true_system is None and true_states is None:
        return PlanEvaluation(certificate, None, None, None)
    if true_states is None:
        tracked = law.track(plan.controls, certificate.nominal_states)
        true_states = execute(true_system, tracked, original.x_init, rng)
    return PlanEvaluation(
        certificate=certificate,
        true_states=true_states,
        covered=calibration.covered(certificate.nominal_states, true_states, alpha),
        task_completed=original.solved_by(true_states)
        and (not within_state_bounds or true_system.states_within_bounds(true_states)),
    )


@dataclass(frozen=True, eq=False)
class LevelOutcome:
    """One problem at one level: the certificate's radius ``q``, the radius the problem was
    tightened by (``q`` itself but for a deployment-matched calibration's pilot), the plan on
    the tightened problem, and its judgement."""

    q: float
    plan: PlanResult
    evaluation: PlanEvaluation | None
    q_tightened: float = math.nan


def plan_at_level(
    planner: Planner,
    problem: PlanningProblem,
    nominal: Dynamics,
    true_system: Dynamics | None,
    calibration: Calibration,
    alpha: float,
    plan_rng: np.random.Generator,
    execute_rng: np.random.Generator,
    within_state_bounds: bool = False,
    law: TrackingLaw | None = None,
) -> LevelOutcome:
    """Tighten ``problem`` at level ``alpha``, plan on it, and judge a returned plan.

    An infinite radius (too few calibration scores, or the quantile on an unplanned problem's
    infinite score) is not certifiable at this level: it is reported as an infeasible plan,
    never as a certified one. A returned plan is executed under ``law`` (None: open loop).
    """
    q, q_tightened = calibration.q(alpha), calibration.tightening_q(alpha)
    if math.isinf(q) or math.isinf(q_tightened):
        plan = PlanResult(PlanStatus.INFEASIBLE, planner.name,
                          info={"reason": calibration.infinite_reason(alpha)})
    else:
        plan = planner.plan(calibration.tighten(problem, alpha), plan_rng)
    evaluation = None
    if plan.found:
        evaluation = evaluate_plan(plan, problem, nominal, true_system, calibration, alpha,
                                   execute_rng, within_state_bounds=within_state_bounds,
                                   planner=planner, law=law)
    return LevelOutcome(q, plan, evaluation, q_tightened)


def outcome_fields(plan: PlanResult, q: float, evaluation: PlanEvaluation | None,
                   q_tightened: float | None = None) -> dict:
    """The result-table fields of one plan at one level, shared by experiment and compare.

    ``q_tightened`` (default ``q``) is the radius the problem was tightened by.
    """
    return {
        "status": plan.status.value, "found": plan.found,
        "certified": bool(evaluation and evaluation.certificate.certified),
        "covered": bool(evaluation and evaluation.covered),
        "task_completed": bool(evaluation and evaluation.task_completed),
        "q": q, "planning_time_s": plan.planning_time_s,
        "q_tightened": q if q_tightened is None else q_tightened,
    }


def certified_failures(rows) -> int:
    """Rows (a results table) whose plan was found, certified, and failed its task: the event
    whose probability the guarantee bounds by ``alpha``."""
    return int((rows.found & rows.certified & ~rows.task_completed).sum())
