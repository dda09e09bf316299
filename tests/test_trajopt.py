"""Trajectory optimization: known answers, the rrt+trajopt composition, soundness, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from toy_models import DoubleIntegrator
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.config import ConfigError, parse_config
from cct_drake.conformal import certify
from cct_drake.dynamics import Dubins
from cct_drake.planners import (
    PlanResult,
    PlanStatus,
    RRTPlanner,
    SeededPlanner,
    TrajoptOptions,
    TrajoptPlanner,
)
from cct_drake.planners._transcription import SegmentGroupConstraint
from cct_drake.planners.trajopt import straight_line_guess
from cct_drake.problems import Circle, PlanningProblem, Tube, Workspace
from cct_drake.workflows import build

START = np.array([2.0, 12.5, 0.0])
GOAL = Circle((21.0, 12.5), 3.0)


def open_problem(horizon=400):
    return PlanningProblem(Workspace(0, 0, 25, 25), (), START, GOAL, horizon)


def blocked_problem():
    """An obstacle on the straight line from the start to the goal."""
    return PlanningProblem(Workspace(0, 0, 25, 25), (Circle((11.5, 12.5), 2.5),), START, GOAL,
                           horizon=500)


def rng():
    return np.random.default_rng(7)


@pytest.mark.parametrize("cost", ["control-effort", "path-length"])
def test_trajopt_reaches_goal_without_obstacles(cost):
    problem = open_problem()
    result = TrajoptPlanner(Dubins(), TrajoptOptions(cost=cost)).plan(problem, rng())
    assert result.status is PlanStatus.SOLVED
    assert problem.solved_by(result.nominal_states)
    np.testing.assert_allclose(result.nominal_states, Dubins().rollout(START, result.controls))
    # facing the goal already, the optimal plan barely turns
    assert np.abs(result.controls).max() < 0.05


def test_program_is_reachable_for_user_constraints():
    """A constraint added to ``prog`` before solving shapes the plan."""
    planner = TrajoptPlanner(Dubins())
    problem = open_problem()
    program = planner.build(problem, straight_line_guess(problem, planner.dynamics, 1.0))
    program.prog.AddBoundingBoxConstraint(0.0, 0.0, program.knot_controls.ravel())
    result = planner.solve(program)
    assert result.found
    np.testing.assert_array_equal(result.controls, 0.0)
    assert result.n_steps == program.n_steps


def test_rrt_trajopt_goes_around_obstacle_and_is_certified():
    problem = blocked_problem()
    q = 0.5
    nominal = Dubins()
    planner = SeededPlanner(RRTPlanner(nominal), TrajoptPlanner(nominal))
    assert planner.name == "rrt+trajopt"
    result = planner.plan(problem.tightened(q), rng())
    assert result.found and result.info["fell_back"] is False
    assert certify(result.controls, problem, nominal, q).certified
    obstacle = problem.obstacles[0]
    positions = problem.positions(result.nominal_states)
    off_line = np.abs(positions[:, 1] - START[1])
    assert off_line.max() > obstacle.radius + q  # it passed beside the obstacle


def test_rerolled_controls_satisfy_per_step_margins():
    problem = blocked_problem()
    margins = np.linspace(0.2, 1.2, problem.horizon + 1)  # growing, as a per-step tube
    tight = problem.tightened(margins)
    nominal = Dubins()
    result = SeededPlanner(RRTPlanner(nominal), TrajoptPlanner(nominal)).plan(tight, rng())
    assert result.found and result.info["fell_back"] is False
    states = nominal.rollout(START, result.controls)
    np.testing.assert_allclose(states, result.nominal_states)
    assert np.all(tight.free_clearance(tight.positions(states)) >= 0)
    assert tight.goal_clearance(tight.positions(states[-1:]), steps=len(states) - 1)[0] >= 0


@pytest.mark.parametrize("solver", ["snopt", "ipopt"])
def test_iteration_limit_is_a_reported_failure(solver):
    planner = TrajoptPlanner(Dubins(), TrajoptOptions(solver=solver, max_iterations=1))
    result = planner.plan(blocked_problem(), rng())
    assert result.status is PlanStatus.FAILED
    assert result.info["solution_result"] == "kIterationLimit"
    assert result.controls is None and "infeasible point" in result.info["reason"]


class FailingOptimizer:
    name = "broken"

    def describe(self):
        return {"name": self.name}

    def plan_from(self, problem, initial_guess):
        return PlanResult(PlanStatus.FAILED, self.name, info={"reason": "always fails",
                                                               "verification_failed": True})


def test_seeded_planner_falls_back_to_the_seed_plan():
    nominal = Dubins()
    problem = blocked_problem().tightened(0.5)
    rrt = RRTPlanner(nominal)
    result = SeededPlanner(rrt, FailingOptimizer()).plan(problem, rng())
    assert result.found and result.info["fell_back"] is True
    assert result.info["verification_failed"] is True
    np.testing.assert_array_equal(result.controls, rrt.plan(problem, rng()).controls)
    assert problem.solved_by(result.nominal_states)


@pytest.mark.parametrize("tube", [(0.0, 0.0, 0.0, 0.0), (0.1, 0.2, 0.3, 0.1)],
                         ids=["ball", "sloped-capsule"])
def test_segment_constraint_jacobian_matches_finite_differences(tube):
    problem = blocked_problem().tightened(Tube(*tube))
    con = SegmentGroupConstraint(Dubins(), problem, 2, 5, 10, 1e-3, np.arange(5))
    z = np.random.default_rng(0).uniform(2.0, 20.0, con.n_vars)
    values, jac = con.evaluate(z)
    step = 1e-6
    numeric = np.stack([(con.evaluate(z + step * e)[0] - values) / step
                        for e in np.eye(con.n_vars)], axis=1)
    np.testing.assert_allclose(jac, numeric, atol=1e-4)


def test_trajopt_config_section_is_strict():
    base = {"system": {"name": "dubins", "betas": [0.1]}}
    with pytest.raises(ConfigError, match=r"planner\.hold_step: unknown key"):
        parse_config({**base, "planner": {"name": "trajopt", "hold_step": 5}})
    config = parse_config({**base, "planner": {"name": "rrt+trajopt",
                                               "trajopt": {"solver": "ipopt"}}})
    planner = build.make_planner(config.planner, build.nominal_model(config.system))
    assert planner.name == "rrt+trajopt" and planner.optimizer.options.solver == "ipopt"
    # the config section is the options dataclass
    assert config.planner.trajopt == TrajoptOptions(solver="ipopt")


@pytest.mark.slow
def test_cli_solve_with_rrt_trajopt_writes_the_rrt_json_keys(tmp_path):
    config = tmp_path / "tiny.yaml"
    config.write_text(
        "seed: 0\nsystem: {name: dubins, betas: [0.1]}\nplanner: {name: rrt}\n"
        "calibration: {n_problems: 12, plans_per_problem: 2}\n"
        "evaluation: {n_problems: 2, alphas: [0.5]}\n"
    )
    runner = CliRunner()
    out = {}
    for name in ("rrt", "rrt+trajopt"):
        path = tmp_path / f"{name}.json"
        res = runner.invoke(app, ["solve", str(config), "--seed", "0", "--alpha", "0.5",
                                  "--planner", name, "--json", str(path), "--quiet",
                                  "--workers", "1"])
        assert res.exit_code == 0, res.output
        out[name] = json.loads(path.read_text())
    assert out["rrt+trajopt"].keys() == out["rrt"].keys()
    assert out["rrt+trajopt"]["planner"] == "rrt+trajopt"
    assert "fell_back" in out["rrt+trajopt"]["planner_info"]
    bad = runner.invoke(app, ["solve", str(config), "--seed", "1", "--alpha", "0.5",
                              "--planner", "nope", "--quiet"])
    assert bad.exit_code == 2


def test_dubins_jacobians_agree_with_drake_autodiff():
    """The model's analytic Jacobians are what Drake's AutoDiffXd arithmetic gives."""
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
    from pydrake.math import cos, sin

    car = Dubins()
    rng_ = np.random.default_rng(1)
    states, controls = rng_.normal(size=(5, 3)), rng_.uniform(-1, 1, size=(5, 1))
    nxt, dx, du = car.step_with_jacobians(states, controls)
    v, dt = car.params.speed, car.dt
    for b in range(5):
        z = InitializeAutoDiff(np.concatenate([states[b], controls[b]]))[:, 0]
        out = np.array([z[0] + dt * v * cos(z[2]), z[1] + dt * v * sin(z[2]), z[2] + dt * z[3]])
        np.testing.assert_allclose(ExtractValue(out).ravel(), nxt[b], atol=1e-12)
        np.testing.assert_allclose(ExtractGradient(out), np.hstack([dx[b], du[b]]), atol=1e-12)


def test_another_model_plugs_in_through_step_with_jacobians():
    model = DoubleIntegrator()
    problem = PlanningProblem(Workspace(0, 0, 25, 25), (Circle((11.5, 14.0), 2.0),),
                              np.array([2.0, 12.5, 0.0, 0.0]), GOAL, horizon=400)
    result = TrajoptPlanner(model).plan(problem.tightened(0.3), rng())
    assert result.found
    assert model.states_within_bounds(result.nominal_states)
    assert np.abs(result.nominal_states[:, 2:]).max() > 1.1  # the velocity bound binds
    assert problem.tightened(0.3).solved_by(result.nominal_states)


def test_minimum_effort_double_integrator_matches_its_closed_form():
    """A known optimum (Drake-style): from rest, reach a goal disc straight ahead with least
    effort ``sum_t dt |u_t|^2``, each control held ``h`` steps over ``T = K h`` steps.

    From rest, ``p_T = p_0 + sum_k c_k u_k`` with ``c_k = dt^2 sum_{i in segment k} (T - 1 -
    i)``, so the cheapest way to move ``d`` (to the disc's nearest point, ``eps`` inside) is
    ``u_k = c_k d / sum c^2`` at cost ``h dt |d|^2 / sum c^2``; no bound binds here.
    """
    model = DoubleIntegrator()
    start, goal = np.array([2.0, 12.5, 0.0, 0.0]), Circle((12.0, 12.5), 3.0)
    problem = PlanningProblem(Workspace(0, 0, 25, 25), (), start, goal, horizon=400)
    options = TrajoptOptions(max_iterations=200, optimality_tolerance=1e-8)
    result = TrajoptPlanner(model, options).plan(problem, rng())
    assert result.found and result.info["converged"]
    h, dt = options.hold_steps, model.dt
    n_steps = len(result.controls)
    assert n_steps == 100  # the straight-line guess's travel time at line_speed 1
    i = np.arange(n_steps).reshape(-1, h)
    c = dt**2 * (n_steps - 1 - i).sum(axis=1)
    d = 10.0 - (3.0 - options.eps)
    expected = np.repeat(c * d / np.sum(c**2), h)
    np.testing.assert_allclose(result.controls[:, 0], expected, atol=1e-5)
    np.testing.assert_allclose(result.controls[:, 1], 0.0, atol=1e-5)
    cost = dt * np.sum(result.controls**2)
    assert cost == pytest.approx(h * dt * d**2 / np.sum(c**2), rel=1e-5)
    assert np.abs(result.nominal_states[:, 2:]).max() < 1.1  # the velocity bound is slack
