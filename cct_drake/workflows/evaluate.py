"""Executing a plan on the true system and scoring the outcome (paper Sec. V metrics)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cct_drake.conformal import Calibration, Certificate
from cct_drake.dynamics import Dynamics
from cct_drake.planners import PlanResult
from cct_drake.problems import PlanningProblem


@dataclass(frozen=True, eq=False)
class PlanEvaluation:
    """A plan certified, executed and judged.

    Attributes
    ----------
    certificate : Certificate
        The α-certificate of the plan's controls against the original problem.
    true_states : numpy.ndarray, shape (T + 1, n)
        Execution of the controls on the true system from ``x_init``.
    covered : bool
        The true trajectory stays inside the nominal tube at every step.
    task_completed : bool
        The true trajectory is free at every step and ends in the goal.
    """

    certificate: Certificate
    true_states: np.ndarray
    covered: bool
    task_completed: bool


def evaluate_plan(
    plan: PlanResult,
    problem: PlanningProblem,
    nominal: Dynamics,
    true_system: Dynamics,
    calibration: Calibration,
    alpha: float,
    rng: np.random.Generator,
) -> PlanEvaluation:
    """Certify ``plan`` at level ``alpha``, execute it on ``true_system`` and judge it."""
    if not plan.found:
        raise ValueError("only found plans can be evaluated")
    original = problem.original()
    certificate = calibration.certify(plan.controls, original, nominal, alpha)
    true_states = true_system.rollout(original.x_init, plan.controls, rng)
    return PlanEvaluation(
        certificate=certificate,
        true_states=true_states,
        covered=calibration.covered(certificate.nominal_states, true_states, alpha),
        task_completed=original.solved_by(true_states)
        and true_system.states_within_bounds(true_states),
    )
