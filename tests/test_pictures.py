"""Every figure is drawn for a found, a not-found and a failed-certificate plan, and names
what it draws in its legend."""

import dataclasses
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from PIL import Image

from cct_drake.config import load_config
from cct_drake.conformal import Calibration
from cct_drake.viz import animate_execution, plot_comparison, plot_solve, plot_summary
from cct_drake.workflows.reproduce import Claim, quadrotor_claims
from cct_drake.workflows.solve import select_system, solve_problem

ROOT = Path(__file__).resolve().parents[1]
CONFIG = load_config(ROOT / "experiments" / "configs" / "dubins_quick.yaml")
CALIBRATION = Calibration.load(ROOT / "experiments" / "calibrations" / "dubins_beta=0.05.json")


def _labels(ax) -> list[str]:
    legend = ax.get_legend()
    return [] if legend is None else [t.get_text() for t in legend.get_texts()]


@pytest.fixture(scope="module")
def found():
    system = select_system(CONFIG, 0.05)
    for seed in range(10):
        report = solve_problem(CONFIG, seed, 0.5, CALIBRATION, system)
        if report.evaluation is not None and report.evaluation.certificate.certified:
            return report
    pytest.fail("no certified plan in 10 problems")


def _failed_certificate(report):
    ev = report.evaluation
    cert = dataclasses.replace(ev.certificate, certified=False, reason="leaves the free set",
                               failed_step=5)
    return dataclasses.replace(report, evaluation=dataclasses.replace(ev, certificate=cert))


def _not_found():
    system = select_system(CONFIG, 0.05)
    return solve_problem(CONFIG, 0, 0.001, CALIBRATION, system)  # q infinite: no plan


def _capsule(report):
    """The same plan drawn with a capsule tube: each step's segment reaches back towards the
    start and the radius grows along the plan."""
    ev = report.evaluation
    cert = ev.certificate
    pos = report.problem.positions(cert.nominal_states)
    segments = np.stack([pos - 0.2 * (pos - pos[0]), pos], axis=1)
    radii = np.linspace(0.01, 0.3, len(pos))
    cert = dataclasses.replace(cert, segments=segments, radii=radii)
    return dataclasses.replace(report, evaluation=dataclasses.replace(ev, certificate=cert))


def test_solve_plot_found(found, tmp_path):
    fig = plot_solve(found, index=3)
    ax = fig.axes[0]
    labels = _labels(ax)
    for label in ("obstacle", "goal", "start", "nominal", "true", "tightened goal"):
        assert label in labels, labels
    assert any(lbl.startswith("tightened by ") for lbl in labels)
    assert any(lbl.startswith("tube (every") for lbl in labels)
    assert "problem 3" in ax.get_title() and "β=0.05" in ax.get_title()
    assert ax.get_xlabel() == "x" and ax.get_ylabel() == "y"
    goal = next(p for p in ax.patches if p.get_label() == "goal")
    ws = found.problem.workspace  # the goal is clipped to the workspace
    clip = goal.get_clip_path().get_fully_transformed_path().get_extents()
    corners = ax.transData.transform([[ws.xmin, ws.ymin], [ws.xmax, ws.ymax]])
    assert np.allclose(clip.get_points(), corners)
    fig.savefig(tmp_path / "found.png")
    plt.close(fig)


def test_solve_plot_failed_certificate_and_not_found(found, tmp_path):
    fig = plot_solve(_failed_certificate(found), index=3)
    assert "certificate fails" in _labels(fig.axes[0])
    assert "NOT certified" in fig.axes[0].get_title()
    fig.savefig(tmp_path / "failed.png")
    fig = plot_solve(_not_found(), index=0)
    assert "no plan" in fig.axes[0].get_title()
    assert {"obstacle", "goal", "start"} <= set(_labels(fig.axes[0]))
    fig.savefig(tmp_path / "none.png")
    plt.close("all")


def test_capsule_plot_draws_widths_and_tightened_obstacles(found, tmp_path):
    fig = plot_solve(_capsule(found))
    ax = fig.axes[0]
    assert any(lbl.startswith("tightened by the largest radius") for lbl in _labels(ax))
    capsules = [p for p in ax.patches if isinstance(p, plt.Polygon)]
    assert capsules, "capsules are drawn as shapes with a width"
    widths = [np.ptp(p.get_xy(), axis=0).min() for p in capsules]
    assert max(widths) > 0.5  # the last capsules are 2 x 0.3 wide
    fig.savefig(tmp_path / "capsule.png")
    plt.close(fig)


def _summary(n_found, q):
    rows = []
    for beta in (0.05, 0.2):
        for level, n, qq in zip((0.3, 0.6, 0.9), n_found, q, strict=True):
            rows.append({"system": "dubins", "beta": beta, "alpha": round(1 - level, 10),
                         "level": level, "n_problems": 50, "q": qq,
                         "coverage": np.nan if n == 0 else 0.8,
                         "planner_success_rate": n / 50,
                         "task_completion_rate": np.nan if n == 0 else 0.9,
                         "baseline_task_completion_rate": np.nan if n == 0 else 0.1,
                         "score": "full-state", "n_found": n, "n_baseline": n})
    return pd.DataFrame(rows)


def test_summary_figure_marks_intervals_few_plans_and_infinite_q(tmp_path):
    fig = plot_summary(_summary([40, 3, 0], [0.5, 1.0, np.inf]))
    coverage, success, completion = fig.axes[:3]
    assert {"β=0.05", "β=0.2", "1 - α (the guarantee)", "fewer than 10 plans"} <= set(
        _labels(coverage))
    assert "q infinite: no plan possible" in _labels(success)
    assert {"tightened (ours)", "nominal baseline"} <= set(_labels(completion))
    hollow = [line for line in coverage.get_lines()
              if line.get_markerfacecolor() == "none" and len(line.get_xdata())]
    assert hollow and all(list(line.get_xdata()) == [0.6] for line in hollow)
    assert coverage.collections, "Wilson intervals are drawn as error bars"
    # The level with an infinite q is not drawn as a success of 0.
    drawn = [x for line in success.get_lines() if line.get_marker() == "o"
             for x in line.get_xdata()]
    assert 0.9 not in drawn
    fig.savefig(tmp_path / "figure.png")
    plt.close(fig)


def test_summary_figure_without_any_plan():
    fig = plot_summary(_summary([0, 0, 0], [np.inf, np.inf, np.inf]))
    assert "q infinite: no plan possible" in _labels(fig.axes[1])
    plt.close(fig)


def test_comparison_figure_names_planners_line_styles_and_effort(tmp_path):
    rows = []
    for planner in ("rrt", "trajopt", "rrt+trajopt"):
        for beta in (0.05, 0.1):
            for alpha in (0.5, 0.3, 0.1):
                rows.append({"planner": planner, "system": "dubins", "beta": beta,
                             "alpha": alpha, "n_problems": 6, "planner_success_rate": 0.5,
                             "task_completion_rate": 1.0, "coverage": 1.0,
                             "median_planning_time_s": 0.01, "p90_planning_time_s": 0.02,
                             "mean_control_effort": 2.0, "mean_path_length": 20.0,
                             "mean_min_clearance": 1.0, "fallback_count": 0})
    fig = plot_comparison(pd.DataFrame(rows))
    labels = _labels(fig.axes[0])
    assert {"rrt", "trajopt", "rrt+trajopt", "β=0.05", "β=0.1",
            "1 - α (the guarantee)"} <= set(labels)
    assert "mean control effort" in [ax.get_ylabel() for ax in fig.axes]
    xs = {tuple(np.round(line.get_xdata(), 4)) for line in fig.axes[1].get_lines()}
    assert len(xs) >= 3, "each planner's points are shifted to stay visible"
    fig.savefig(tmp_path / "compare.png")
    plt.close(fig)


def test_animation_has_time_in_seconds_and_a_legend(found, tmp_path):
    cert, ev = found.evaluation.certificate, found.evaluation
    anim = animate_execution(found.problem, cert.nominal_states, cert.radii, ev.true_states,
                             every=40, dt=found.dt)
    path = tmp_path / "run.gif"
    anim.save(path, writer="pillow")
    ax = anim._fig.axes[0]
    assert ax.get_title().endswith(" s")
    assert {"nominal", "tube now", "true so far", "robot"} <= set(_labels(ax))
    assert Image.open(path).n_frames > 1
    plt.close("all")


def test_report_says_na_when_every_level_has_few_plans():
    s = pd.DataFrame({"level": [0.3, 0.9], "coverage": [1.0, np.nan],
                      "planner_success_rate": [0.06, 0.0], "task_completion_rate": [1.0, np.nan],
                      "baseline_task_completion_rate": [0.3, np.nan], "n_found": [3, 0]})
    claims = quadrotor_claims(s)
    assert claims[0].holds is True and claims[0].verdict() == "n/a (3 plans)"
    assert claims[1].verdict() == "**no**"  # planner success rests on problems, not plans
    many = s.assign(n_found=[30, 0])
    assert quadrotor_claims(many)[0].verdict() == "yes"


def test_report_verdict_is_na_on_few_plans():
    assert Claim("dubins", "p", "m", True, plans=3).verdict() == "n/a (3 plans)"
    assert Claim("dubins", "p", "m", False, plans=9).verdict() == "n/a (9 plans)"
    assert Claim("dubins", "p", "m", True, plans=10).verdict() == "yes"
    assert Claim("dubins", "p", "m", False).verdict() == "**no**"
    assert Claim("dubins", "p", "m", None, plans=2).verdict() == "n/a"


def test_solve_writes_its_plot_and_animation(tmp_path):
    from typer.testing import CliRunner

    from cct_drake.cli import app

    plot, gif = tmp_path / "solve.png", tmp_path / "run.gif"  # problem 0 has a plan at 0.5
    result = CliRunner().invoke(app, [
        "solve", str(ROOT / "experiments" / "configs" / "dubins_quick.yaml"), "--seed", "0",
        "--alpha", "0.5", "--beta", "0.05", "--calibration",
        str(ROOT / "experiments" / "calibrations" / "dubins_beta=0.05.json"),
        "--plot", str(plot), "--animate", str(gif)])
    assert result.exit_code == 0, result.output
    assert plot.stat().st_size > 10_000
    assert Image.open(gif).n_frames > 10
