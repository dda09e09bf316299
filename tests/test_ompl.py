"""OMPL's control planners behind the package's planner interface (cct_drake.planners.ompl).

Skipped as a whole, with one message, when the optional ``ompl`` package is not installed.
"""

import numpy as np
import pytest

pytest.importorskip("ompl", reason="OMPL is not installed (pip install -e '.[ompl]')")

from cct_drake.conformal import certify
from cct_drake.dynamics import Dubins
from cct_drake.planners import PlanStatus
from cct_drake.planners.ompl import (
    PLANNERS,
    OMPLOptions,
    OMPLPlanner,
    make_ompl_planner,
)
from cct_drake.problems import Circle, PlanningProblem, Tube, Workspace

NAMES = list(PLANNERS)


@pytest.fixture(scope="module")
def planners():
    return {name: make_ompl_planner(name, Dubins()) for name in NAMES}


def _clearances(problem: PlanningProblem, states, offsets, slopes=0.0):
    """Free and terminal goal room of a trajectory in a tube of balls of radius
    ``offsets[t] + slopes[t]·||p - p_0||``, computed here in numpy (not with the package's
    clearance functions): ``(free (T + 1,), goal)``."""
    pos = states[:, :2]
    t = np.arange(len(states))
    slopes = np.broadcast_to(slopes, np.shape(offsets))
    radius = offsets[t] + slopes[t] * np.linalg.norm(pos - pos[0], axis=1)
    box = problem.box
    walls = np.min([pos[:, 0] - box[0], pos[:, 1] - box[1], box[2] - pos[:, 0],
                    box[3] - pos[:, 1]], axis=0)
    obstacles = [np.linalg.norm(pos - o.center, axis=1) - o.radius for o in problem.obstacles]
    free = np.min([walls, *obstacles], axis=0) - radius
    goal = problem.goal.radius - np.linalg.norm(pos[-1] - problem.goal.center) - radius[-1]
    return free, goal


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("which", ["open_problem", "blocked_problem"])
def test_plan_of_the_tightened_problem_passes_the_certificate(name, which, planners, car,
                                                              request):
    problem = request.getfixturevalue(which)
    q = 0.3
    result = planners[name].plan(problem.tightened(q), np.random.default_rng(0))
    assert result.status is PlanStatus.SOLVED and result.planner == name
    assert certify(result.controls, problem, car, q).certified
    np.testing.assert_array_equal(result.nominal_states,
                                  car.rollout(problem.x_init, result.controls))
    free, goal = _clearances(problem, result.nominal_states, np.full(401, q))
    assert free.min() >= 0 and goal >= 0
    assert np.all(np.abs(result.controls) <= 1.0)
    assert 0 < result.iterations <= 2000


@pytest.mark.parametrize("name", NAMES)
def test_plans_never_leave_a_per_step_tube(name, planners, blocked_problem):
    """A tube growing with time and with the displacement (the shape of the time- and
    displacement-normalized scores): every state stays in it at its own step. A planner that
    applied one step's tube to every state would return plans that fail the planner's own
    verification (FAILED, not SOLVED) or leave the tube here."""
    t = np.arange(blocked_problem.horizon + 1)
    offsets, slopes = 1.5 * t / blocked_problem.horizon, np.full(t.size, 0.03)
    problem = blocked_problem.tightened(Tube(offsets, slopes))
    found = 0
    for seed in range(5):
        result = planners[name].plan(problem, np.random.default_rng(seed))
        assert result.status in (PlanStatus.SOLVED, PlanStatus.NOT_FOUND), result
        if result.found:
            found += 1
            free, goal = _clearances(blocked_problem, result.nominal_states, offsets, slopes)
            assert free.min() >= 0 and goal >= 0
    assert found >= 3


@pytest.mark.parametrize("name", NAMES)
def test_same_seed_gives_the_same_plan(name, planners, blocked_problem):
    planner = planners[name]
    a = planner.plan(blocked_problem, np.random.default_rng(7))
    other = planner.plan(blocked_problem, np.random.default_rng(8))
    b = planner.plan(blocked_problem, np.random.default_rng(7))
    assert a.found and b.found and other.found
    np.testing.assert_array_equal(a.controls, b.controls)
    assert a.iterations == b.iterations
    assert a.controls.shape != other.controls.shape or not np.array_equal(a.controls,
                                                                          other.controls)


@pytest.mark.parametrize("name", NAMES)
def test_a_failed_search_is_reported_not_found(name, car):
    """A wall of obstacles separates the start from the goal: the whole budget is spent."""
    wall = tuple(Circle((12.5, y), 1.6) for y in np.arange(0.0, 26.0, 2.0))
    problem = PlanningProblem(Workspace(0, 0, 25, 25), wall, np.array([3.0, 12.5, 0.0]),
                              Circle((21.0, 12.5), 3.0), horizon=400)
    planner = make_ompl_planner(name, car, OMPLOptions(max_iterations=300))
    result = planner.plan(problem, np.random.default_rng(0))
    assert result.status is PlanStatus.NOT_FOUND
    assert result.controls is None and result.iterations == 300
    assert result.planning_time_s > 0


def test_a_problem_emptied_by_tightening_is_infeasible_without_search(planners, open_problem):
    result = planners["ompl-rrt"].plan(open_problem.tightened(3.5), np.random.default_rng(0))
    assert result.status is PlanStatus.INFEASIBLE
    assert result.iterations == 0 and result.controls is None


def test_success_rate_on_the_paper_distribution(planners, car, paper_distribution):
    """``oc.RRT`` at our RRT's budget solves most of the paper's problems.

    Measured: 19 of 20 (experiments/bench.py); with 30 problems, 21 or fewer solved has
    probability below 1e-3 if the true rate is 0.95 (binomial tail).
    """
    rng = np.random.default_rng(5)
    solved = sum(planners["ompl-rrt"].plan(paper_distribution.sample(rng, car.initial_state),
                                           np.random.default_rng(100 + i)).found
                 for i in range(30))
    assert solved >= 22


def test_bad_input_is_a_one_line_error(car):
    with pytest.raises(ValueError, match="unknown OMPL planner 'ompl-prm'"):
        make_ompl_planner("ompl-prm", car)
    with pytest.raises(ValueError, match="ompl-kpiece: goal_bias cannot be set"):
        OMPLPlanner("ompl-kpiece", car, OMPLOptions(goal_bias=0.2))
    with pytest.raises(ValueError, match="max_iterations"):
        OMPLOptions(max_iterations=0)
    with pytest.raises(ValueError, match="hold_steps"):
        OMPLOptions(hold_steps=(5, 2))
    with pytest.raises(ValueError, match="goal_bias"):
        OMPLOptions(goal_bias=1.5)


def test_describe_mirrors_the_rrt_options(planners):
    assert planners["ompl-est"].describe() == {"name": "ompl-est", "max_iterations": 2000,
                                               "goal_bias": 0.05, "hold_steps": (1, 20)}


def test_trajopt_refines_an_ompl_plan_by_composition(planners, car, blocked_problem):
    """``ompl-kpiece+trajopt`` needs no new code: the seeded planner takes any planner."""
    from cct_drake.planners import SeededPlanner, TrajoptPlanner

    q = 0.3
    tight = blocked_problem.tightened(q)
    seed = planners["ompl-kpiece"].plan(tight, np.random.default_rng(0))
    planner = SeededPlanner(planners["ompl-kpiece"], TrajoptPlanner(car))
    result = planner.plan(tight, np.random.default_rng(0))
    assert planner.name == "ompl-kpiece+trajopt" and result.found
    assert not result.info["fell_back"]
    assert certify(result.controls, blocked_problem, car, q).certified
    # Measured: effort 0.40 against the KPIECE plan's 5.9 (random controls held).
    assert np.sum(result.controls ** 2) < 0.5 * np.sum(seed.controls ** 2)
