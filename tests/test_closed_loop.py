"""Closed-loop execution through the workflows: config, identity, calibration, deployment."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.config import parse_config
from cct_drake.conformal import CalibrationMismatch
from cct_drake.workflows import build
from cct_drake.workflows.batch.store import calibration_key, config_hash
from cct_drake.workflows.calibration import METHODS, calibrate_scores, calibration_identity
from cct_drake.workflows.compare import run_comparison
from cct_drake.workflows.evaluate import evaluate_plan
from cct_drake.workflows.experiment import run_experiment
from cct_drake.workflows.solve import solve_problem
from cct_drake.workflows.systems import system_by_id

CONFIGS = Path(__file__).resolve().parents[1] / "experiments" / "configs"
LQR = {"controller": "lqr"}
SMALL = {
    "seed": 2,
    "system": {"name": "dubins", "betas": [0.05],
               "true_systems": [{"label": "gain=0.9", "turn_gain": 0.9}]},
    "planner": {"name": "rrt", "max_iterations": 2000},
    "calibration": {"n_problems": 12, "plans_per_problem": 2},
    "evaluation": {"n_problems": 4, "alphas": [0.5], "baseline": True},
}


def test_open_loop_is_the_default_and_dumps_and_hashes_as_before():
    config = parse_config(SMALL)
    assert config.execution.name == "open-loop"
    assert "execution" not in config.model_dump(mode="json")
    explicit = parse_config({**SMALL, "execution": {"controller": "open-loop"}})
    old_sections = ("seed", "system", "problems", "planner", "calibration")
    assert calibration_key(explicit) == config_hash(config, old_sections)
    closed = parse_config({**SMALL, "execution": LQR})
    assert closed.model_dump(mode="json")["execution"] == LQR
    assert config_hash(closed) != config_hash(config)


def _identity(config):
    nominal = build.nominal_model(config.system)
    system = build.true_systems(config.system)[0]
    return calibration_identity(config, METHODS[config.calibration.method], system,
                                config.calibration.score[0], [config.planner], nominal)


def test_the_identity_records_a_closed_loop_law_with_its_weights():
    assert "execution" not in _identity(parse_config(SMALL))
    recorded = _identity(parse_config({**SMALL, "execution": {
        "controller": "lqr", "control_weights": [9.0]}}))["execution"]
    assert recorded == {"controller": "lqr", "state_weights": [100.0] * 3,
                        "control_weights": [9.0], "terminal_weights": [100.0] * 3}


@pytest.fixture(scope="module")
def calibrations():
    """Open- and closed-loop calibrations of the same plans (same seeds)."""
    return {law: calibrate_scores(parse_config({**SMALL, "execution": {"controller": law}}),
                                  workers=1, progress=False)
            for law in ("open-loop", "lqr")}


@pytest.mark.slow
def test_a_calibration_under_one_law_is_refused_for_another(calibrations):
    open_config, closed_config = parse_config(SMALL), parse_config({**SMALL, "execution": LQR})
    closed = calibrations["lqr"]["beta=0.05", "full-state"]
    opened = calibrations["open-loop"]["beta=0.05", "full-state"]
    for cal, expected in ((closed, _identity(open_config)), (opened, _identity(closed_config))):
        with pytest.raises(CalibrationMismatch, match="execution: ") as err:
            cal.check(expected)
        assert "\n" not in str(err.value)
    closed.check(_identity(closed_config))
    opened.check(_identity(open_config))
    # a library caller evaluating a plan under another law is refused as well
    config = parse_config(SMALL)
    nominal = build.nominal_model(config.system)
    problem = build.sample_problem(config, "test", 0)
    plan = build.make_planner(config.planner, nominal).plan(problem, np.random.default_rng(0))
    true = build.true_systems(config.system)[0].dynamics
    with pytest.raises(CalibrationMismatch, match="execution: "):
        evaluate_plan(plan, problem, nominal, true, closed, 0.5, np.random.default_rng(0))


@pytest.mark.slow
def test_feedback_shrinks_the_radius_of_a_turn_gain_error_not_of_a_slowdown(calibrations):
    """The same plans: under LQR the 10 % turn-gain error's radius falls below a tenth of the
    open loop's; the slowdown's along-track error is not the turn rate's to correct."""
    q = {law: {label: cal.q(0.5) for (label, _), cal in cals.items()}
         for law, cals in calibrations.items()}
    assert q["lqr"]["gain=0.9"] < 0.1 * q["open-loop"]["gain=0.9"]
    assert q["lqr"]["beta=0.05"] > 0.5 * q["open-loop"]["beta=0.05"]


@pytest.mark.parametrize("calibration", [
    {"method": "deployment-matched", "pilot_iterations": 1},
    {"pac_delta": 0.2, "n_problems": 20},
    {"score": ["full-state", {"name": "auto", "fit_fraction": 0.3, "judge_problems": 4}]},
])
def test_every_method_runs_closed_loop(calibration):
    config = parse_config({**SMALL, "execution": LQR, "calibration": {
        **SMALL["calibration"], **calibration}})
    rows = run_experiment(config, workers=1, progress=False).results
    assert len(rows) and (rows.certified <= rows.found).all()


def test_the_comparison_runs_closed_loop():
    config = parse_config({**SMALL, "execution": LQR, "planners": [SMALL["planner"]]})
    summary = run_comparison(config, workers=1, progress=False).summary
    assert set(summary.true_system) == {"beta=0.05", "gain=0.9"}


@pytest.mark.slow
def test_solve_says_which_law_executed_the_plan(calibrations):
    config = parse_config({**SMALL, "execution": LQR})
    cal = calibrations["lqr"]["gain=0.9", "full-state"]
    system = system_by_id(build.true_systems(config.system), "gain=0.9")
    report = solve_problem(config, 0, 0.5, cal, system).to_dict()
    assert report["execution"]["controller"] == "lqr"
    assert report["execution"]["control_weights"] == [4.0]
    opened = parse_config(SMALL)
    cal = calibrations["open-loop"]["gain=0.9", "full-state"]
    assert solve_problem(opened, 0, 0.5, cal, system).to_dict()["execution"] == {
        "controller": "open-loop"}


def test_solve_refuses_an_open_loop_calibration_file_for_a_closed_loop_config(tmp_path):
    cfg = yaml.safe_load((CONFIGS / "dubins_quick.yaml").read_text())
    cfg["execution"] = LQR
    path = tmp_path / "closed.yaml"
    path.write_text(yaml.safe_dump(cfg))
    calibration = CONFIGS.parent / "calibrations" / "dubins_beta=0.05.json"
    result = CliRunner().invoke(app, ["solve", str(path), "--problem", "0", "--alpha", "0.5",
                                      "--calibration", str(calibration)])
    assert result.exit_code == 2, result.output
    assert "execution: 'open-loop' in the calibration" in result.output
    assert len(result.output.strip().splitlines()) == 1
    json.loads(calibration.read_text())  # the file given is read, never written


@pytest.mark.slow
def test_reproduce_runs_a_closed_loop_configs_folder(tmp_path):
    configs = tmp_path / "configs"
    configs.mkdir()
    (configs / "dubins.yaml").write_text(yaml.safe_dump({
        "seed": 1, "system": {"name": "dubins", "betas": [0.1]}, "problems": {"horizon": 400},
        "calibration": {"n_problems": 4, "plans_per_problem": 1},
        "evaluation": {"n_problems": 3, "alphas": [0.5]}, "execution": LQR}))
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["reproduce", "--out", str(out), "--configs", str(configs),
                                      "--quiet", "--workers", "1"])
    assert result.exit_code == 0, result.output
    recorded = json.loads((out / "dubins" / "calibration_beta=0.1.json").read_text())
    assert recorded["calibrations"][0]["identity"]["execution"]["controller"] == "lqr"
