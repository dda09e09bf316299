"""A certificate can be trusted: calibrations refuse what they were not made for, an all-
unplanned calibration certifies nothing, and a stale resume is refused (issue 11)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.config import parse_config
from cct_drake.conformal import CalibrationMismatch
from cct_drake.dynamics import MLPNetwork
from cct_drake.dynamics.quadrotor_system import SHIPPED_QUADROTOR_MODEL
from cct_drake.workflows import build
from cct_drake.workflows.batch.store import ResultStore, StoreMismatch
from cct_drake.workflows.calibration import calibrate

CONFIGS = Path(__file__).resolve().parents[1] / "experiments" / "configs"
SMALL = {
    "seed": 1,
    "system": {"name": "dubins", "betas": [0.05, 0.2]},
    "calibration": {"n_problems": 12, "plans_per_problem": 2},
    "evaluation": {"n_problems": 4, "alphas": [0.5, 0.2]},
}


def _write(tmp_path: Path, name: str, config: dict) -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(config))
    return path


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """A config and the calibration file ``cct-drake calibrate`` writes for it."""
    tmp = tmp_path_factory.mktemp("trust")
    config = _write(tmp, "small.yaml", SMALL)
    out = tmp / "cal.json"
    res = CliRunner().invoke(app, ["calibrate", str(config), "--out", str(out), "--quiet",
                                   "--workers", "1"])
    assert res.exit_code == 0, res.output
    return tmp, config, out


def _solve(config, cal, *extra):
    return CliRunner().invoke(app, ["solve", str(config), "--seed", "1", "--alpha", "0.5",
                                    "--calibration", str(cal), *extra])


def test_solve_takes_the_true_system_from_the_file(calibrated, tmp_path):
    _, config, cal = calibrated
    out = tmp_path / "solve.json"
    res = _solve(config, cal, "--beta", "0.2", "--json", str(out))
    assert res.exit_code == 0, res.output
    assert json.loads(out.read_text())["beta"] == 0.2
    # the file holds two true systems: --beta must choose
    res = _solve(config, cal)
    assert res.exit_code == 2 and "several true systems" in res.output


@pytest.mark.parametrize("change, extra, field", [
    ({}, ["--beta", "0.1"], "true_system.beta"),
    ({"system": {**SMALL["system"], "speed": 2.0}}, ["--beta", "0.05"], "nominal_model.speed"),
    ({"problems": {"n_obstacles": 3}}, ["--beta", "0.05"], "problems.n_obstacles"),
    ({"calibration": {**SMALL["calibration"], "score": "position"}}, ["--beta", "0.05"],
     "score"),
    ({}, ["--beta", "0.05", "--planner", "trajopt"], "planner"),
])
def test_a_mismatched_calibration_is_refused_with_exit_2(calibrated, change, extra, field):
    tmp, _, cal = calibrated
    config = _write(tmp, "changed.yaml", {**SMALL, **change})
    res = _solve(config, cal, *extra)
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "mismatch" in lines[0]


def test_an_all_unplanned_calibration_yields_no_certificate(tmp_path):
    starved = {**SMALL, "system": {"name": "dubins", "betas": [0.1]},
               "planner": {"name": "rrt", "max_iterations": 1}}
    config = _write(tmp_path, "starved.yaml", starved)
    cal_path = tmp_path / "cal.json"
    res = CliRunner().invoke(app, ["calibrate", str(config), "--out", str(cal_path), "--quiet",
                                   "--workers", "1"])
    assert res.exit_code == 0, res.output
    assert "had no plan" in res.output  # the > 5 % warning
    entry = json.loads(cal_path.read_text())["calibrations"][0]
    assert entry["scores"] == [] and entry["metadata"]["problems_without_plans"] == 12
    out = tmp_path / "solve.json"
    res = _solve(config, cal_path, "--json", str(out))
    assert res.exit_code == 0, res.output
    doc = json.loads(out.read_text())
    assert doc["q"] is None and not doc["found"] and not doc["certified"]
    assert doc["max_certified_level"] is None
    assert "not certifiable at this level" in res.output
    assert "certified" not in res.output.replace("not certifiable", "")


def test_unplanned_infinite_scores_count_against_the_quantile():
    config = parse_config({**SMALL, "system": {"name": "dubins", "betas": [0.1]},
                           "planner": {"name": "rrt", "max_iterations": 60},
                           "calibration": {**SMALL["calibration"], "unplanned": "infinite"}})
    cal = calibrate(config, workers=1, progress=False)["beta=0.1"]
    skipped = calibrate(config.updated({"calibration": {"unplanned": "skip"}}), workers=1,
                        progress=False)["beta=0.1"]
    unplanned = cal.metadata["problems_without_plans"]
    assert 0 < unplanned < 12, "the budget should leave some problems unplanned"
    assert np.isinf(cal.scores).sum() == unplanned and cal.n == 12
    assert skipped.n == 12 - unplanned
    np.testing.assert_array_equal(np.sort(skipped.scores), np.sort(cal.scores)[:skipped.n])


def test_certify_refuses_another_nominal_model(calibrated):
    cal_path = calibrated[2]
    from cct_drake.conformal import load_calibrations
    from cct_drake.dynamics import Dubins, DubinsParams

    cal = load_calibrations(cal_path)[0]
    problem = build.sample_problem(parse_config(SMALL), "test", 0)
    with pytest.raises(CalibrationMismatch, match=r"nominal_model\.max_turn_rate"):
        cal.certify(np.zeros((5, 1)), problem, Dubins(DubinsParams(max_turn_rate=2.0)), 0.5)


def _checkpoint_copy(tmp_path: Path) -> Path:
    path = tmp_path / "model.pt"
    shutil.copy(SHIPPED_QUADROTOR_MODEL, path)
    return path


def _retrained(path: Path) -> None:
    """Rewrite the checkpoint with the same weights and other bytes (new metadata)."""
    network = MLPNetwork.load(path)
    network.metadata["note"] = "retrained"
    network.save(path)


def test_a_changed_checkpoint_changes_the_identity_and_refuses_a_resume(tmp_path):
    checkpoint = _checkpoint_copy(tmp_path)
    config = parse_config({"system": {"name": "quadrotor", "nominal_model": str(checkpoint)},
                           "problems": {"horizon": 250}})
    before = build.nominal_model(config.system).identity()
    with ResultStore(tmp_path / "store.sqlite") as store:
        assert store.bind_run(config) is False
    _retrained(checkpoint)
    after = build.nominal_model(config.system).identity()
    assert before["checkpoint_sha256"] != after["checkpoint_sha256"]
    with ResultStore(tmp_path / "store.sqlite") as store, pytest.raises(StoreMismatch,
                                                                         match="nominal model"):
        store.bind_run(config)


def test_solve_refuses_a_calibration_of_another_checkpoint(tmp_path):
    checkpoint = _checkpoint_copy(tmp_path)
    config = _write(tmp_path, "quad.yaml", {
        "system": {"name": "quadrotor", "nominal_model": str(checkpoint)},
        "problems": {"horizon": 250},
        "planner": {"name": "rrt", "max_iterations": 30, "hold_steps": [5, 50]},
        "calibration": {"n_problems": 2, "plans_per_problem": 1},
        "evaluation": {"n_problems": 1, "alphas": [0.5]},
    })
    cal = tmp_path / "cal.json"
    res = CliRunner().invoke(app, ["calibrate", str(config), "--out", str(cal), "--quiet",
                                   "--workers", "1"])
    assert res.exit_code == 0, res.output
    _retrained(checkpoint)
    res = _solve(config, cal)
    assert res.exit_code == 2, res.output
    assert "nominal_model.checkpoint_sha256" in res.output
