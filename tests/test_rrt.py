import numpy as np
import pytest

from cct_drake.planners import PlanStatus, RRTOptions, RRTPlanner
from cct_drake.problems import PlanningProblem


def test_obstacle_free_problem_is_solved(car, open_problem):
    result = RRTPlanner(car).plan(open_problem, np.random.default_rng(0))
    assert result.status is PlanStatus.SOLVED
    assert open_problem.solved_by(result.nominal_states)
    np.testing.assert_array_equal(result.nominal_states,
                                  car.rollout(open_problem.x_init, result.controls))
    assert np.all(np.abs(result.controls) <= 1.0)
    assert 0 < result.iterations <= 2000


def test_plan_respects_the_physical_lower_bound_on_time(car, open_problem):
    """At unit speed the goal edge (14 units ahead) cannot be reached in fewer than 140 steps."""
    result = RRTPlanner(car).plan(open_problem, np.random.default_rng(1))
    assert result.found and result.n_steps >= 140


def test_plans_never_leave_the_tightened_free_space(car, paper_distribution):
    planner = RRTPlanner(car)
    rng = np.random.default_rng(11)
    found = 0
    for i in range(60):
        problem = paper_distribution.sample(rng, car.initial_state).tightened(0.6)
        result = planner.plan(problem, np.random.default_rng(i))
        if result.found:
            found += 1
            states = car.rollout(problem.x_init, result.controls)
            pos = problem.positions(states)
            assert np.all(problem.free_clearance(pos) >= 0)
            assert problem.goal_clearance(pos[-1:], steps=len(pos) - 1)[0] >= 0
    assert found >= 20


def test_success_rate_on_the_paper_distribution(car, paper_distribution):
    """The RRT solves most problems within 2,000 iterations.

    Measured rate is about 0.93 (experiments/bench.py); with 100 problems, a rate below 0.80
    has probability below 1e-4 if the true rate is 0.93 (binomial tail).
    """
    planner = RRTPlanner(car)
    rng = np.random.default_rng(5)
    solved = sum(
        planner.plan(paper_distribution.sample(rng, car.initial_state),
                     np.random.default_rng(100 + i)).found
        for i in range(100)
    )
    assert solved >= 80


def test_seeded_runs_are_identical(car, blocked_problem):
    a = RRTPlanner(car).plan(blocked_problem, np.random.default_rng(3))
    b = RRTPlanner(car).plan(blocked_problem, np.random.default_rng(3))
    assert a.found and b.found
    np.testing.assert_array_equal(a.controls, b.controls)


def test_infeasible_after_tightening_is_a_status(car, open_problem):
    result = RRTPlanner(car).plan(open_problem.tightened(3.5), np.random.default_rng(0))
    assert result.status is PlanStatus.INFEASIBLE
    assert "start is not free" in result.info["reason"]


def test_exhausted_budget_is_a_status(car, blocked_problem):
    result = RRTPlanner(car, RRTOptions(max_iterations=3)).plan(blocked_problem,
                                                                np.random.default_rng(0))
    assert result.status is PlanStatus.NOT_FOUND
    assert result.controls is None and result.iterations == 3


def test_horizon_is_respected(car, open_problem):
    short = PlanningProblem(open_problem.workspace, open_problem.obstacles, open_problem.x_init,
                            open_problem.goal, horizon=60)  # 6 s cannot cover 14 units
    result = RRTPlanner(car).plan(short, np.random.default_rng(0))
    assert result.status is PlanStatus.NOT_FOUND


@pytest.mark.parametrize("kw", [dict(max_iterations=0), dict(goal_bias=1.5),
                                dict(hold_steps=(3, 2))])
def test_bad_options_are_refused(kw):
    with pytest.raises(ValueError):
        RRTOptions(**kw)


def test_goal_check_every_step_ends_on_the_rim_and_motion_end_inside(open_problem, car):
    """``every-step`` stops at the first state in the goal, so the plan's last state is the
    only one inside; ``motion-end`` tests the end of each held control, so plans end deeper
    inside on average (OMPL's oc::RRT rule)."""
    depth = {}
    for rule in ("every-step", "motion-end"):
        planner = RRTPlanner(car, RRTOptions(goal_check=rule))
        ends = []
        for seed in range(20):
            plan = planner.plan(open_problem, np.random.default_rng(seed))
            assert plan.found and open_problem.solved_by(plan.nominal_states)
            clearance = open_problem.goal_clearance(
                open_problem.positions(plan.nominal_states), steps=np.arange(plan.n_steps + 1))
            if rule == "every-step":
                assert clearance[-1] >= 0 and np.all(clearance[:-1] < 0)
            ends.append(clearance[-1])
        depth[rule] = np.mean(ends)
    # a Dubins step moves 0.1, so rim plans end within 0.1 of the edge
    assert depth["every-step"] < 0.1 < depth["motion-end"]
