"""Plotting returns figures for every outcome: plan found, not found, certificate failed."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from cct_drake.conformal import Calibration
from cct_drake.dynamics import Dubins, DubinsParams, TrueSystem
from cct_drake.planners import PlanResult, PlanStatus, RRTPlanner
from cct_drake.viz import animate_execution, plot_problem, plot_solve, plot_summary
from cct_drake.workflows.evaluate import evaluate_plan
from cct_drake.workflows.solve import SolveReport


def _report(problem, plan, alpha=0.5, score=0.4):
    car, true = Dubins(), Dubins(DubinsParams(beta=0.05))
    cal = Calibration(np.full(10, score), system="dubins")
    evaluation = None
    if plan.found:
        evaluation = evaluate_plan(plan, problem, car, true, cal, alpha,
                                   np.random.default_rng(0))
    return SolveReport(problem, TrueSystem("beta=0.05", true), "dubins", 0.1, alpha,
                       cal.q(alpha), plan, evaluation)


@pytest.fixture
def plan(blocked_problem, car):
    return RRTPlanner(car).plan(blocked_problem.tightened(0.4), np.random.default_rng(0))


def test_plot_found_and_certified(blocked_problem, plan):
    report = _report(blocked_problem, plan)
    assert report.evaluation.certificate.certified
    fig = plot_solve(report)
    assert "certified" in fig.axes[0].get_title()
    plt.close(fig)


def test_plot_certificate_failed(blocked_problem, plan):
    # Calibrated radius 2.0 > the 0.4 the plan was made for: the certificate fails.
    report = _report(blocked_problem, plan, score=2.0)
    assert not report.evaluation.certificate.certified
    fig = plot_solve(report)
    assert "NOT certified" in fig.axes[0].get_title()
    plt.close(fig)


def test_plot_not_found(blocked_problem):
    report = _report(blocked_problem, PlanResult(PlanStatus.NOT_FOUND, "rrt"))
    fig = plot_solve(report)
    assert "no plan" in fig.axes[0].get_title()
    plt.close(fig)


def test_plot_problem_with_huge_margin_draws_without_error(blocked_problem):
    fig = plot_problem(blocked_problem, margin=20.0)
    plt.close(fig)


def test_animation_has_one_frame_per_kept_step(blocked_problem, plan, tmp_path):
    true = Dubins(DubinsParams(beta=0.05)).rollout(blocked_problem.x_init, plan.controls)
    anim = animate_execution(blocked_problem, plan.nominal_states, 0.4, true, every=50)
    path = tmp_path / "run.gif"
    anim.save(path, writer="pillow")
    assert path.stat().st_size > 1000
    plt.close("all")


def test_summary_figure_from_a_table():
    import pandas as pd

    rows = [dict(system="dubins", beta=b, alpha=a, level=1 - a, coverage=0.9,
                 planner_success_rate=0.5, task_completion_rate=0.95,
                 baseline_task_completion_rate=0.1) for b in (0.05, 0.1) for a in (0.1, 0.5)]
    fig = plot_summary(pd.DataFrame(rows))
    assert len(fig.axes) == 3
    plt.close(fig)


def test_plot_tube_draws_the_problems_per_step_tube(blocked_problem, plan):
    """Per-step ball radii and capsule segments come from the tube, step by step."""
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Polygon

    from cct_drake.problems import Tube
    from cct_drake.viz import plot_tube

    steps = blocked_problem.horizon + 1
    offsets = np.linspace(0.1, 0.6, steps)
    balls = blocked_problem.tightened(Tube(offsets))
    fig = plot_tube(balls, plan.nominal_states, every=10)
    drawn = [p.radius for p in fig.axes[0].patches if isinstance(p, CirclePatch)]
    kept = [*range(0, len(plan.nominal_states), 10), len(plan.nominal_states) - 1]
    np.testing.assert_allclose(drawn, offsets[kept])
    plt.close(fig)

    capsule = blocked_problem.tightened(Tube(offsets, 0.0, 0.0, np.full(steps, 0.2)))
    fig = plot_tube(capsule, plan.nominal_states, every=10)
    polygons = [p for p in fig.axes[0].patches if isinstance(p, Polygon)]
    assert len(polygons) == len(kept) - 1  # at step 0 (no displacement) the capsule is a ball
    pos = plan.nominal_states[kept[-1], :2]
    front = pos + 0.2 * (pos - blocked_problem.start)
    # every vertex of the last capsule lies its step's radius from the segment [p, p + f·δ]
    xy, e = polygons[-1].get_xy(), front - pos
    s = np.clip((xy - pos) @ e / (e @ e), 0.0, 1.0)
    distance = np.linalg.norm(xy - (pos + s[:, None] * e), axis=1)
    np.testing.assert_allclose(distance, offsets[kept[-1]], rtol=1e-9)
    plt.close(fig)
