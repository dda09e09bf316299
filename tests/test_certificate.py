import math

import numpy as np
import pytest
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


def _dubins_by_hand(x0, controls, dt, speed):
    """The Dubins car's Euler steps written out in plain Python, independently of the model."""
    x, y, heading = x0
    states = [(x, y, heading)]
    for (turn,) in controls:
        x, y, heading = (x + dt * speed * math.cos(heading), y + dt * speed * math.sin(heading),
                         heading + dt * turn)
        states.append((x, y, heading))
    return np.array(states)


def test_certificate_re_rolls_the_controls(car, blocked_problem):
    """Lying state variables are irrelevant: only the controls are certified, against a
    rollout and a clearance computed here independently."""
    q = 0.5
    result = RRTPlanner(car).plan(blocked_problem.tightened(q), np.random.default_rng(2))
    assert result.found
    cert = certify(result.controls, blocked_problem, car, q)
    assert cert.certified
    by_hand = _dubins_by_hand(blocked_problem.x_init, result.controls, car.dt, car.params.speed)
    np.testing.assert_allclose(cert.nominal_states, by_hand, atol=1e-9)
    # the room the tube has: least distance to a wall or the obstacle's disc, less q
    pos = by_hand[:, :2]
    (cx, cy), r = blocked_problem.obstacles[0].center, blocked_problem.obstacles[0].radius
    walls = np.minimum.reduce([pos[:, 0], pos[:, 1], 25.0 - pos[:, 0], 25.0 - pos[:, 1]])
    obstacle = np.hypot(pos[:, 0] - cx, pos[:, 1] - cy) - r
    assert cert.free_margin == pytest.approx(np.minimum(walls, obstacle).min() - q, abs=1e-9)
    gx, gy = blocked_problem.goal.center
    goal = blocked_problem.goal.radius - np.hypot(pos[-1, 0] - gx, pos[-1, 1] - gy)
    assert cert.goal_margin == pytest.approx(goal - q, abs=1e-9)
    # Controls beyond the bounds are refused even if the geometry would pass.
    assert not certify(result.controls * 2.0 + 0.5, blocked_problem, car, q).certified


def test_infinite_radius_is_reported(car, open_problem):
    result = RRTPlanner(car).plan(open_problem, np.random.default_rng(0))
    cal = Calibration(np.ones(3), system="dubins")
    cert = cal.certify(result.controls, open_problem, car, alpha=0.1)  # n = 3 is too few
    assert not cert.certified and "infinite" in cert.reason
