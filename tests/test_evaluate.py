"""Judging a plan on the true system: the task is the paper's, the state bounds optional."""

import numpy as np

from cct_drake.conformal import Calibration
from cct_drake.dynamics import Dubins, DubinsParams
from cct_drake.planners import RRTPlanner
from cct_drake.workflows.evaluate import evaluate_plan


class _Bounded(Dubins):
    """A true car whose every state counts as out of its (made-up) state bounds."""

    def states_within_bounds(self, states, tol=0.0):
        return False


def test_task_completion_ignores_the_state_bounds_unless_asked(car, open_problem):
    plan = RRTPlanner(car).plan(open_problem, np.random.default_rng(1))
    cal = Calibration(np.full(20, 0.01), "dubins")
    true = _Bounded(DubinsParams(beta=0.01))
    paper = evaluate_plan(plan, open_problem, car, true, cal, 0.5)
    strict = evaluate_plan(plan, open_problem, car, true, cal, 0.5, within_state_bounds=True)
    assert open_problem.solved_by(paper.true_states)  # free throughout, ends in the goal
    assert paper.task_completed and not strict.task_completed
