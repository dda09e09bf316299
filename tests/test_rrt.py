import math
from pathlib import Path

import numpy as np
import pytest
from toy_models import DoubleIntegrator

from cct_drake.dynamics import Dubins, DubinsParams, PlanarQuadrotor, QuadrotorParams
from cct_drake.planners import PlanStatus, RRTOptions, RRTPlanner
from cct_drake.planners.rrt import DistanceMetric, StateSampler
from cct_drake.problems import Circle, PlanningProblem, Workspace


def dubins_by_hand(x0, controls, dt=0.1, speed=1.0):
    """The nominal Dubins car, one step at a time with ``math`` (independent of the package)."""
    x, y, heading = (float(v) for v in x0)
    states = [(x, y, heading)]
    for (turn,) in controls:
        x, y = x + dt * speed * math.cos(heading), y + dt * speed * math.sin(heading)
        heading += dt * turn
        states.append((x, y, heading))
    return np.array(states)


def test_obstacle_free_problem_is_solved(car, open_problem):
    result = RRTPlanner(car).plan(open_problem, np.random.default_rng(0))
    assert result.status is PlanStatus.SOLVED
    assert np.all(np.abs(result.controls) <= 1.0)
    assert 0 < result.iterations <= 2000
    # The plan, re-rolled by hand: it stays in the workspace and ends in the goal disc
    # (centre (20, 12.5), radius 3), checked with plain distances.
    states = dubins_by_hand(open_problem.x_init, result.controls)
    np.testing.assert_allclose(result.nominal_states, states, rtol=0, atol=1e-9)
    assert np.all((states[:, :2] >= 0) & (states[:, :2] <= 25))
    assert math.dist(states[-1, :2], (20.0, 12.5)) <= 3.0
    assert len(states) - 1 <= open_problem.horizon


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


def test_a_model_without_a_compiled_step_is_refused_by_the_rrt_and_steps_in_batches():
    model = DoubleIntegrator()
    with pytest.raises(ValueError, match="^the RRT needs a compiled step: double-integrator "
                                         r"\(DoubleIntegrator\) has none"):
        RRTPlanner(model)
    # What trajopt uses works: batched steps, their Jacobians, rollouts.
    rng = np.random.default_rng(0)
    x, u = rng.normal(size=(5, 4)), rng.uniform(-1, 1, (5, 2))
    nxt, dx, du = model.step_with_jacobians(x, u)
    np.testing.assert_allclose(nxt, np.einsum("bij,bj->bi", dx, x) + np.einsum("bij,bj->bi", du, u))
    states = model.rollout(np.zeros(4), np.ones((10, 2)))
    # Unit acceleration from rest (explicit Euler): after k steps v = k dt, p = dt^2 k(k-1)/2.
    np.testing.assert_allclose(states[-1], [0.45, 0.45, 1.0, 1.0], atol=1e-12)


def test_a_stochastic_model_is_refused_by_the_rrt_in_one_line():
    with pytest.raises(ValueError, match="^the RRT plans on a deterministic model; quadrotor "
                                         r"\(PlanarQuadrotor\) is stochastic$"):
        RRTPlanner(PlanarQuadrotor(QuadrotorParams()))


def test_default_sampler_and_metric_follow_the_models_state_space():
    dubins = Dubins()
    sampler, metric = StateSampler.default(dubins), DistanceMetric.default(dubins)
    np.testing.assert_array_equal(sampler.lower, [0.0, 0.0, -np.pi])
    np.testing.assert_array_equal(sampler.upper, [0.0, 0.0, np.pi])
    np.testing.assert_array_equal(metric.weights, [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(metric.wrap, [False, False, True])  # an unbounded heading
    quad = PlanarQuadrotor(QuadrotorParams(stochastic=False, max_speed=7.0))
    sampler, metric = StateSampler.default(quad), DistanceMetric.default(quad)
    np.testing.assert_array_equal(sampler.upper, [0.0, 0.0, np.pi / 2, 7.0, 7.0, 8.0])
    np.testing.assert_array_equal(sampler.lower, -sampler.upper)
    np.testing.assert_array_equal(metric.weights, [1.0, 1.0, 0.09, 0.01, 0.01, 0.01])
    assert not metric.wrap.any()  # a tilt within ±π/2 never differs by more than π


def test_an_unbounded_coordinate_needs_an_explicit_sampler():
    with pytest.raises(ValueError, match=r"double-integrator: state coordinates \[2\] are "
                                         "unbounded; give the RRT a StateSampler"):
        model = DoubleIntegrator()
        model.state_upper = np.array([np.inf, np.inf, np.inf, 2.0])
        StateSampler.default(model)
    with pytest.raises(ValueError, match="exceeds the upper one at coordinates \\[1\\]"):
        StateSampler(np.zeros(2), np.array([1.0, -1.0]))
    with pytest.raises(ValueError, match="must have 3 coordinates"):
        RRTPlanner(Dubins(), metric=DistanceMetric(np.ones(2), np.zeros(2, dtype=bool)))


def test_the_metric_decides_which_node_is_extended():
    """A metric that ignores the heading versus one that weighs it heavily: on the same seed
    the trees differ, and both plans are valid."""
    problem = PlanningProblem(Workspace(0, 0, 25, 25), (Circle((12.0, 12.5), 2.5),),
                              np.array([3.0, 12.5, 0.0]), Circle((21.0, 12.5), 3.0), horizon=400)
    car = Dubins(DubinsParams())
    plans = [RRTPlanner(car, metric=DistanceMetric(np.array([1.0, 1.0, w]),
                                                   np.array([False, False, True])))
             .plan(problem, np.random.default_rng(2)) for w in (0.0, 25.0)]
    assert all(p.found and problem.solved_by(p.nominal_states) for p in plans)
    assert plans[0].controls.shape != plans[1].controls.shape or not np.array_equal(
        plans[0].controls, plans[1].controls)


def test_time_weight_shortens_plans_and_zero_is_the_classical_rrt(car, paper_distribution):
    """A time term in the nearest-node metric extends earlier nodes, so plans get shorter.

    On 40 problems of the paper's distribution a weight of 0.3 per s² (measured: mean plan
    185 vs 233 steps) must shorten the mean plan by at least 10 %; weight 0 must give the
    classical RRT's plans bit for bit.
    """
    rng = np.random.default_rng(5)
    problems = [paper_distribution.sample(rng, car.initial_state) for _ in range(40)]

    def plans(planner):
        return [planner.plan(p, np.random.default_rng(100 + i)) for i, p in enumerate(problems)]

    classical, zero, timed = (plans(RRTPlanner(car, o)) for o in (
        None, RRTOptions(time_weight=0.0), RRTOptions(time_weight=0.3)))
    assert all(np.array_equal(a.controls, b.controls) for a, b in zip(classical, zero, strict=True))
    both = [(a, b) for a, b in zip(classical, timed, strict=True) if a.found and b.found]
    assert len(both) >= 30
    assert all(p.found is False or problems[i].solved_by(p.nominal_states)
               for i, p in enumerate(timed))
    mean_classical = np.mean([len(a.controls) for a, _ in both])
    mean_timed = np.mean([len(b.controls) for _, b in both])
    assert mean_timed < 0.9 * mean_classical


def test_time_weight_dumps_only_when_set():
    """At its default the option is left out of dumps, so identities made before it match."""
    from cct_drake.sections import dump_registered

    assert "time_weight" not in dump_registered(RRTOptions())
    assert "time_weight" not in RRTPlanner(Dubins()).describe()
    assert dump_registered(RRTOptions(time_weight=2.0))["time_weight"] == 2.0
    assert RRTPlanner(Dubins(), RRTOptions(time_weight=2.0)).describe()["time_weight"] == 2.0
    with pytest.raises(ValueError, match="time_weight"):
        RRTOptions(time_weight=-1.0)
    with pytest.raises(ValueError, match="differs from the given metric"):
        RRTPlanner(Dubins(), RRTOptions(time_weight=2.0),
                   metric=DistanceMetric(np.ones(3), np.zeros(3, dtype=bool), 1.0))


def test_euclidean_metric_is_unweighted_and_dumps_only_when_set():
    """``metric: euclidean`` plans with all-ones weights (OMPL's metric), keeps the wrap and
    time weight, and is left out of dumps at its default ``model``."""
    from cct_drake.sections import dump_registered

    quad = PlanarQuadrotor(QuadrotorParams(stochastic=False))
    planner = RRTPlanner(quad, RRTOptions(metric="euclidean", time_weight=2.0))
    np.testing.assert_array_equal(planner.metric.weights, np.ones(6))
    assert planner.metric.time_weight == 2.0
    np.testing.assert_array_equal(RRTPlanner(quad).metric.weights, quad.distance_weights)
    np.testing.assert_array_equal(DistanceMetric.default(Dubins(), euclidean=True).wrap,
                                  [False, False, True])
    assert "metric" not in dump_registered(RRTOptions())
    assert "metric" not in RRTPlanner(quad).describe()
    assert planner.describe()["metric"] == "euclidean"
    assert dump_registered(RRTOptions(metric="euclidean"))["metric"] == "euclidean"
    with pytest.raises(ValueError, match="metric"):
        RRTOptions(metric="weighted")


def test_euclidean_metric_solves_at_least_as_many_quadrotor_problems():
    """On the quadrotor at dt = 0.01 the unweighted metric solves more problems at a small
    budget: the model's weights (0.01 per squared unit of speed) let the tree ignore the
    velocities it reaches, OMPL's all-ones weights do not.

    Measured on test problems 0-199 of quadrotor_dt0.01.yaml at 3,000 iterations (analytic
    model, generator i for problem i): 74 solved with the model's weights, 108 with
    ``euclidean``; 23 solved by the first only, 57 by the second only. On these 100 problems
    about 40 are solved by one only; if each is the euclidean one's with probability
    57 / 80, the chance that it is not the majority (the test failing for a different
    problem set) is P(Bin(40, 0.71) <= 20) ~ 0.3 %.
    """
    from cct_drake.config import load_config
    from cct_drake.workflows import build

    config = load_config(Path(__file__).resolve().parents[1] / "experiments" / "configs"
                         / "quadrotor_dt0.01.yaml")
    problems = [build.sample_problem(config, "test", i) for i in range(100)]
    quad = PlanarQuadrotor(QuadrotorParams(stochastic=False))

    def solved(metric):
        planner = RRTPlanner(quad, RRTOptions(max_iterations=3000, hold_steps=(5, 50),
                                              metric=metric))
        results = [planner.plan(p, np.random.default_rng(i)) for i, p in enumerate(problems)]
        assert all(problems[i].solved_by(r.nominal_states)
                   for i, r in enumerate(results) if r.found)
        return sum(r.found for r in results)

    weighted, euclidean = solved("model"), solved("euclidean")
    assert euclidean >= weighted, (euclidean, weighted)
