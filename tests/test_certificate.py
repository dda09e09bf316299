import numpy as np
from shapely.geometry import Point, box

from cct_drake.conformal import Calibration, certify
from cct_drake.planners import RRTOptions, RRTPlanner


def _balls_inside(problem, states, radius):
    """Shapely check of eq. alpha-certified: every ball free, the last one in the goal."""
    free = box(*problem.box)
    for o in problem.obstacles:
        free = free.difference(Point(o.center).buffer(o.radius, quad_segs=256))
    goal = Point(problem.goal.center).buffer(problem.goal.radius, quad_segs=256)
    pos = problem.positions(states)
    # Shrink the balls a hair to allow for the polygonisation of the circles.
    balls = [Point(p).buffer(radius * (1 - 1e-4), quad_segs=64) for p in pos]
    return all(free.contains(b) for b in balls) and goal.contains(balls[-1])


def test_certified_plans_have_their_balls_inside_free_space_and_goal(car, paper_distribution):
    planner = RRTPlanner(car)
    rng = np.random.default_rng(4)
    q = 0.8
    checked = 0
    for i in range(40):
        problem = paper_distribution.sample(rng, car.initial_state)
        result = planner.plan(problem.tightened(q), np.random.default_rng(i))
        if not result.found:
            continue
        cert = certify(result.controls, problem, car, q)
        assert cert.certified, cert.reason
        assert _balls_inside(problem, cert.nominal_states, q)
        checked += 1
    assert checked >= 15


def test_plan_for_the_original_problem_fails_with_the_reason(car, blocked_problem):
    result = RRTPlanner(car).plan(blocked_problem, np.random.default_rng(0))
    assert result.found
    # With a radius of 1e3 the very first ball leaves the workspace.
    cert = certify(result.controls, blocked_problem, car, 1e3)
    assert not cert.certified
    assert cert.failed_step == 0 and "ball at step 0 leaves the free space" in cert.reason


def test_terminal_condition_is_reported(car, open_problem):
    result = RRTPlanner(car, RRTOptions(goal_check="every-step")).plan(
        open_problem, np.random.default_rng(0))
    # This RRT stops at the goal's edge, so any radius fails the goal condition but the free
    # space (wide open) does not.
    cert = certify(result.controls, open_problem, car, 0.3)
    assert not cert.certified and "terminal ball" in cert.reason
    assert cert.failed_step == result.n_steps


def test_certificate_re_rolls_the_controls(car, open_problem):
    """Lying state variables are irrelevant: only the controls are certified."""
    planner = RRTPlanner(car)
    result = planner.plan(open_problem.tightened(0.5), np.random.default_rng(2))
    cert = certify(result.controls, open_problem, car, 0.5)
    assert cert.certified
    np.testing.assert_array_equal(cert.nominal_states,
                                  car.rollout(open_problem.x_init, result.controls))
    # Controls beyond the bounds are refused even if the geometry would pass.
    assert not certify(result.controls * 2.0 + 0.5, open_problem, car, 0.5).certified


def test_infinite_radius_is_reported(car, open_problem):
    result = RRTPlanner(car).plan(open_problem, np.random.default_rng(0))
    cal = Calibration(np.ones(3), system="dubins")
    cert = cal.certify(result.controls, open_problem, car, alpha=0.1)  # n = 3 is too few
    assert not cert.certified and "infinite" in cert.reason
