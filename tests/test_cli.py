"""End-to-end runs of the command line on small configs."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.config import load_config
from cct_drake.dynamics import Dubins, DubinsParams

CONFIGS = Path(__file__).resolve().parents[1] / "experiments" / "configs"
SOLVE_KEYS = {
    "problem", "system", "dt", "beta", "alpha", "q", "planner", "found", "certified",
    "controls", "nominal_states", "true_states", "covered", "task_completed",
    "planning_time_s",
}
RESULT_COLUMNS = {"system", "beta", "alpha", "problem_id", "planner", "found", "certified",
                  "covered", "task_completed", "q", "planning_time_s", "iterations"}
SUMMARY_COLUMNS = ["system", "beta", "alpha", "n_problems", "q", "coverage",
                   "planner_success_rate", "task_completion_rate",
                   "baseline_task_completion_rate"]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("quick")
    result = CliRunner().invoke(app, ["experiment", str(CONFIGS / "dubins_quick.yaml"),
                                      "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    return out


@pytest.mark.slow
def test_quick_experiment_writes_every_output(quick_run):
    for name in ["results.csv", "summary.csv", "config.yaml", "run.json", "figure.png",
                 "figure.pdf", "calibration_beta=0.05.json"]:
        assert (quick_run / name).is_file(), name
    results = pd.read_csv(quick_run / "results.csv")
    summary = pd.read_csv(quick_run / "summary.csv")
    assert RESULT_COLUMNS <= set(results.columns)
    assert list(summary.columns[: len(SUMMARY_COLUMNS)]) == SUMMARY_COLUMNS
    assert (summary.few_plans == (summary.n_found < 10)).all()
    measured = summary.dropna(subset=["coverage"])
    assert (measured.coverage_low <= measured.coverage).all()
    assert (measured.coverage <= measured.coverage_high).all()
    config = yaml.safe_load((quick_run / "config.yaml").read_text())
    n_test, alphas = config["evaluation"]["n_problems"], config["evaluation"]["alphas"]
    betas = config["system"]["betas"]
    assert len(summary) == len(betas) * len(alphas)
    # One row per system x beta x alpha x problem x planner (the method and the baseline).
    assert len(results) == 2 * len(betas) * len(alphas) * n_test
    assert set(results.planner) == {"rrt", "nominal-rrt"}
    # A plan is counted certified only if it was found; every tightened plan is certified.
    method = results[results.planner == "rrt"]
    assert (method.certified == method.found).all()


@pytest.mark.slow
def test_quick_experiment_keeps_the_guarantee(quick_run):
    """Task completion >= 1 - α within sampling error, and above the baseline at high 1 - α.

    The slack is 3 binomial standard deviations of a rate measured on ``n_found`` plans; rows
    with fewer than 10 plans are too small to judge.
    """
    summary = pd.read_csv(quick_run / "summary.csv")
    judged = summary[summary.n_found >= 10]
    assert len(judged) >= 10
    level = 1 - judged.alpha
    slack = 3 * np.sqrt(level * judged.alpha / judged.n_found)
    assert (judged.task_completion_rate >= level - slack).all()
    assert (judged.coverage >= level - slack).all()
    high = judged[judged.alpha <= 0.2]
    assert (high.task_completion_rate > high.baseline_task_completion_rate).all()


def _clearances(positions: np.ndarray, problem: dict) -> tuple[np.ndarray, float]:
    """Per-step clearance of ``positions`` (T + 1, 2) to the walls and obstacles, and the
    final position's clearance inside the goal, from a solve JSON's ``problem`` (numpy
    only: an independent check of the package's geometry)."""
    xmin, ymin, xmax, ymax = problem["workspace"]
    walls = np.min([positions[:, 0] - xmin, xmax - positions[:, 0],
                    positions[:, 1] - ymin, ymax - positions[:, 1]], axis=0)
    obstacles = [np.hypot(*(positions - (cx, cy)).T) - r for cx, cy, r in problem["obstacles"]]
    free = np.min([walls, *obstacles], axis=0)
    goal = problem["goal"]["radius"] - np.hypot(*(positions[-1] - problem["goal"]["center"]))
    return free, float(goal)


@pytest.mark.slow
def test_solve_reports_json_and_plot(quick_run, tmp_path):
    """The written plan is re-checked from its controls with the package's dynamics and a
    numpy geometry: rollouts, coverage, certificate and task."""
    cal = quick_run / "calibration_beta=0.1.json"
    out_json, out_png = tmp_path / "solve.json", tmp_path / "solve.png"
    result = CliRunner().invoke(app, [
        "solve", str(CONFIGS / "dubins_quick.yaml"), "--problem", "6", "--alpha", "0.2",
        "--beta", "0.1", "--calibration", str(cal), "--json", str(out_json),
        "--plot", str(out_png),
    ])
    assert result.exit_code == 0, result.output
    doc = json.loads(out_json.read_text())
    assert SOLVE_KEYS <= set(doc)
    assert doc["beta"] == 0.1 and doc["alpha"] == 0.2 and doc["system"] == "dubins"
    assert set(doc["problem"]) == {"workspace", "obstacles", "x_init", "goal", "horizon"}
    assert doc["found"], "test problem 6 is one the RRT solves at this level"
    assert out_png.stat().st_size > 10_000

    system = load_config(CONFIGS / "dubins_quick.yaml").system
    common = (system.dt, system.speed, system.max_turn_rate)
    controls, x_init = np.array(doc["controls"]), np.array(doc["problem"]["x_init"])
    nominal = Dubins(DubinsParams(*common, beta=0.0)).rollout(x_init, controls)
    true = Dubins(DubinsParams(*common, beta=0.1)).rollout(x_init, controls)
    np.testing.assert_allclose(doc["nominal_states"], nominal, atol=1e-12)
    np.testing.assert_allclose(doc["true_states"], true, atol=1e-12)
    # the full-state score of the execution against the tube radius q
    deviation = np.linalg.norm(true - nominal, axis=1).max()
    assert not np.isclose(deviation, doc["q"], rtol=1e-6)  # no tie to round either way
    assert doc["covered"] == bool(deviation <= doc["q"])
    assert not doc["covered"]  # problem 6's execution leaves its tube: the check can fail
    # the certificate: balls of radius q around the nominal path free, the last in the goal
    free, goal = _clearances(nominal[:, :2], doc["problem"])
    in_bounds = np.all(np.abs(controls[:, 0]) <= system.max_turn_rate + 1e-12)
    certified = in_bounds and free.min() >= doc["q"] and goal >= doc["q"]
    assert doc["certified"] == bool(certified) and doc["certified"]
    true_free, true_goal = _clearances(true[:, :2], doc["problem"])
    assert doc["task_completed"] == bool(true_free.min() >= 0 and true_goal >= 0)


@pytest.mark.parametrize("args, message", [
    (["--alpha", "1.2"], "--alpha must lie in (0, 1)"),
    (["--alpha", "0.1", "--beta", "0.33"], "--beta 0.33 is not one of"),
    (["--alpha", "0.1", "--planner", "teleport"], "planner 'teleport' is unknown"),
    (["--alpha", "0.1", "--calibration", "missing.json"], "--calibration missing.json"),
])
def test_solve_bad_input_is_one_line_exit_2(args, message):
    result = CliRunner().invoke(app, ["solve", str(CONFIGS / "dubins_quick.yaml"),
                                      "--seed", "0", *args])
    assert result.exit_code == 2
    assert message in result.output and len(result.output.strip().splitlines()) == 1


def test_calibrate_writes_one_file_holding_every_true_system(tmp_path):
    cfg = yaml.safe_load((CONFIGS / "dubins_quick.yaml").read_text())
    cfg["calibration"].update(n_problems=12, plans_per_problem=2)
    cfg["system"]["betas"] = [0.05, 0.2]
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(cfg))
    result = CliRunner().invoke(app, ["calibrate", str(path), "--out",
                                      str(tmp_path / "cal.json"), "--quiet", "--workers", "1"])
    assert result.exit_code == 0, result.output
    a, b = json.loads((tmp_path / "cal.json").read_text())["calibrations"]
    unplanned = a["metadata"]["problems_without_plans"]
    assert len(a["scores"]) == 12 - unplanned and a["identity"]["true_system"]["beta"] == 0.05
    assert b["identity"]["true_system"]["beta"] == 0.2
    # Same plans executed on a 4x slower car: every score is 4x larger (deviation = β·distance).
    np.testing.assert_allclose(np.array(b["scores"]), 4 * np.array(a["scores"]), rtol=1e-9)


def test_solve_says_on_stderr_what_it_is_doing_before_the_result():
    calibration = CONFIGS.parent / "calibrations" / "dubins_beta=0.05.json"
    # --seed, the problem index's former name, still works
    run = subprocess.run([sys.executable, "-m", "cct_drake.cli", "solve",
                          str(CONFIGS / "dubins_quick.yaml"), "--seed", "3", "--alpha", "0.2",
                          "--planner", "rrt", "--calibration", str(calibration), "--quiet"],
                         check=True, capture_output=True, text=True)
    assert run.stderr.startswith(f"loaded calibration {calibration} (beta=0.05, full-state, "
                                 "sup-over-plans)")
    assert run.stdout.startswith("problem PlanningProblem")
