"""The tube in one place: the optimizer's clearance terms are the problem's clearance.

Property tests on random states and random tubes of every kind (constant, per-step, sloped
with the displacement, capsule): the least of trajopt's clearance terms, less the tube's
offset, is the problem's free clearance; the goal reach of the segment's ends is its goal
clearance; and every term's gradient matches central finite differences.
"""

from __future__ import annotations

import numpy as np
import pytest

from cct_drake import geometry
from cct_drake.dynamics import Dubins
from cct_drake.planners._transcription import GoalConstraint, SegmentGroupConstraint
from cct_drake.problems import Circle, PlanningProblem, Workspace
from cct_drake.tube import Tube

HORIZON = 60
KINDS = ["constant", "per-step", "sloped", "capsule"]


def random_tube(kind: str, rng: np.random.Generator) -> Tube:
    """A tube of ``kind`` with random parts (per-step arrays of shape ``(H + 1,)``)."""
    steps = HORIZON + 1
    if kind == "constant":
        return Tube(rng.uniform(0.0, 1.0))
    if kind == "per-step":
        return Tube(rng.uniform(0.0, 1.0, steps))
    if kind == "sloped":
        return Tube(rng.uniform(0.0, 0.5, steps), rng.uniform(0.0, 0.3, steps))
    return Tube(rng.uniform(0.0, 0.5, steps), rng.uniform(0.0, 0.2, steps),
                rng.uniform(0.0, 0.4, steps), rng.uniform(0.0, 0.4, steps))


def random_problem(kind: str, seed: int) -> PlanningProblem:
    rng = np.random.default_rng(seed)
    obstacles = tuple(Circle(rng.uniform(2.0, 18.0, 2), rng.uniform(0.5, 2.5)) for _ in range(4))
    problem = PlanningProblem(Workspace(0, 0, 20, 20), obstacles,
                              np.array([*rng.uniform(1.0, 19.0, 2), 0.0]),
                              Circle(rng.uniform(4.0, 16.0, 2), rng.uniform(2.0, 5.0)), HORIZON)
    return problem.tightened(random_tube(kind, rng))


def central_differences(f, points: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """``d f / d p`` of ``f(points (N, 2)) -> (N, ...)`` by central differences: ``(N, ..., 2)``."""
    columns = [(f(points + h * e) - f(points - h * e)) / (2 * h) for e in np.eye(2)]
    return np.stack(columns, axis=-1)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("seed", range(4))
def test_least_clearance_term_is_the_problems_clearance(kind, seed):
    problem = random_problem(kind, seed)
    rng = np.random.default_rng(100 + seed)
    points = rng.uniform(-1.0, 21.0, (300, 2))
    steps = rng.integers(0, HORIZON + 1, 300)
    tube = problem.tube.at(steps)
    values, grads = geometry.clearance_terms(points, problem.start, tube, problem.box,
                                             problem.circles)
    assert values.shape == (300, 4 + len(problem.obstacles))
    np.testing.assert_allclose(values.min(axis=1) - tube.offsets,
                               problem.free_clearance(points, steps), atol=1e-12)

    def terms(p):
        return geometry.clearance_terms(p, problem.start, tube, problem.box, problem.circles)[0]

    np.testing.assert_allclose(grads, central_differences(terms, points), atol=1e-5)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("seed", range(4))
def test_goal_reach_of_the_segment_ends_is_the_problems_goal_clearance(kind, seed):
    problem = random_problem(kind, seed)
    rng = np.random.default_rng(200 + seed)
    for _ in range(100):
        p = rng.uniform(0.0, 20.0, 2)
        step = int(rng.integers(0, HORIZON + 1))
        radius = problem.tube.goal_radius(problem.goal.radius, step)
        ends = problem.tube.segment_ends(step) or [0]
        reach = [GoalConstraint(problem, step, end).evaluate(p)[0][0] for end in ends]
        assert min(radius - r for r in reach) == pytest.approx(
            problem.goal_clearance(p[None], step)[0], abs=1e-12)
        for end in ends:
            con = GoalConstraint(problem, step, end)
            numeric = central_differences(lambda q, c=con: c.evaluate(q[0])[0][None], p[None])
            np.testing.assert_allclose(con.evaluate(p)[1], numeric[0], atol=1e-5)


@pytest.mark.parametrize("kind", KINDS)
def test_trajopt_clearance_rows_are_the_problems_clearance_of_the_rolled_out_states(kind):
    """A constraint group's clearance rows, less their lower bounds, have the least value of
    the problem's clearance of the states it rolls out (all shapes active)."""
    problem = random_problem(kind, 0)
    car = Dubins()
    k0, k1, h = 1, 4, 5
    con = SegmentGroupConstraint(car, problem, k0, k1, h, 1e-3,
                                 np.arange(4 + len(problem.obstacles)))
    rng = np.random.default_rng(3)
    z = np.concatenate([np.concatenate([[*rng.uniform(3.0, 17.0, 2), rng.uniform(-3, 3)],
                                        rng.uniform(-1.0, 1.0, 1)]) for _ in range(k1 - k0)]
                       + [rng.uniform(3.0, 17.0, 3)])
    values, _ = con.evaluate(z)
    lower, _ = con.bounds()
    g, n, n_terms = k1 - k0, car.state_dim, con.n_terms
    rows = slice(g * n, g * n + g * h * n_terms)
    clearance = (values[rows] - lower[rows] + con.eps).reshape(g * h, n_terms).min(axis=1)
    seg = z[:-n].reshape(g, n + car.control_dim)
    states = np.concatenate([car.rollout(seg[s, :n], np.repeat(seg[s, n:][None], h, axis=0))[1:]
                             for s in range(g)])
    np.testing.assert_allclose(clearance, problem.free_clearance(states[:, :2],
                                                                 con.steps().ravel()),
                               atol=1e-9)


def test_tube_of_a_margin_and_its_checks():
    tube = Tube.of(0.3).per_step(4)
    assert tube.offsets.shape == (5,) and not tube.offsets.flags.writeable
    assert not tube.is_capsule and not tube.is_sloped and not tube.is_zero
    assert Tube(0.0).per_step(4).is_zero
    assert tube.segment_ends(2) == [] and Tube(0.1, 0.2).per_step(4).segment_ends(2) == [0]
    assert Tube(0.1, 0.0, 0.2).per_step(4).segment_ends(2) == [0, 1]
    with pytest.raises(ValueError, match=r"per-step tube slopes need shape \(5,\)"):
        Tube(0.1, np.zeros(3)).per_step(4)
    with pytest.raises(ValueError, match="tube back must be finite and >= 0"):
        Tube(0.1, 0.0, -1.0).per_step(4)
