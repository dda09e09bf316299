"""The deployment-matched calibration: its guarantee on synthetic draws, and the workflow."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cct_drake.config import parse_config
from cct_drake.conformal import (
    CalibrationMismatch,
    MatchedCalibration,
    MatchedLevel,
    load_calibrations,
    save_calibrations,
)
from cct_drake.conformal.quantile import conformal_quantile
from cct_drake.workflows import build
from cct_drake.workflows.calibration import calibrate_scores
from cct_drake.workflows.calibration.matched import _quantiles
from cct_drake.workflows.experiment import run_experiment

ALPHA = 0.2
N_A, N_B = 30, 30


def _plan(rng, difficulty, radius):
    """A synthetic planner and true system: a plan is found less often on harder problems
    and larger radii, and the plans found on a larger radius deviate more (longer detours),
    so that being found and the score are strongly dependent."""
    found = rng.random(difficulty.shape) < np.exp(-0.4 * difficulty * radius)
    score = (0.5 + difficulty) * (1.0 + 0.5 * radius) * rng.exponential(size=difficulty.shape)
    return found, score


def _rows(found, score):
    """Per-problem rows in the format of
    :func:`cct_drake.workflows.calibration.matched.deployed_scores`."""
    return [{"sys|score": [float(s) if f else None]} for f, s in zip(found, score, strict=True)]


def _trial(rng):
    """One calibration draw and one test problem; (test plan found, covered, naive covered)."""
    d_a, d_b, d_test = rng.random(N_A), rng.random(N_B), rng.random(1)
    # pilot split: the paper's sup over 10 plans of the original problem, then 2 rounds
    sup = np.max([_plan(rng, d_a, 0.0)[1] for _ in range(10)], axis=0)
    radius = conformal_quantile(sup, ALPHA)
    for _ in range(2):
        radius = _quantiles(_rows(*_plan(rng, d_a, radius)), ("sys", "score"), [ALPHA])[0]
    pilot = radius * 1.1
    found_b, score_b = _plan(rng, d_b, pilot)
    level = MatchedLevel(ALPHA, pilot, score_b[found_b], np.flatnonzero(found_b) + N_A)
    cal = MatchedCalibration({ALPHA: level}, "synthetic")
    found, score = _plan(rng, d_test, pilot)
    # naive: one plan per B problem of the *original* problem, deployed on the pilot problem
    naive_q = conformal_quantile(_plan(rng, d_b, 0.0)[1], ALPHA)
    return bool(found[0]), bool(score[0] <= cal.q(ALPHA)), bool(score[0] <= naive_q)


def test_coverage_over_returned_plans_is_at_least_one_minus_alpha():
    """P(S <= q_B | plan found) >= 1 - α over fresh calibration and test draws.

    Bound: 1 - α - 3.3 binomial standard deviations of the rate over the found test plans
    (false-failure rate about 5e-4 when the coverage is exactly 1 - α). The naive radius,
    measured on plans of the original problem, must fall clearly short of 1 - α in this
    model: the test can fail.
    """
    rng = np.random.default_rng(2026)
    trials = [_trial(rng) for _ in range(3000)]
    found = np.array([t for t in trials if t[0]])
    n = len(found)
    assert n > 800
    slack = 3.3 * math.sqrt(ALPHA * (1 - ALPHA) / n)
    coverage, naive = found[:, 1].mean(), found[:, 2].mean()
    assert coverage >= 1 - ALPHA - slack
    assert naive < 1 - ALPHA - slack


def test_levels_round_trip_and_unknown_levels_are_refused(tmp_path):
    cal = MatchedCalibration({0.1: MatchedLevel(0.1, 2.0, [0.5, 1.0, 1.5], [5, 6, 7], 2)},
                             "dubins", metadata={"label": "beta=0.1"})
    path = tmp_path / "m.json"
    save_calibrations(path, [cal])
    back = load_calibrations(path)[0]
    assert isinstance(back, MatchedCalibration) and back.label == "beta=0.1"
    assert back.tightening_q(0.1) == 2.0 and math.isinf(back.q(0.1))  # n = 3 is too few
    assert back.levels[0.1].n_unplanned == 2
    with pytest.raises(CalibrationMismatch, match=r"alpha=0.3 was not calibrated"):
        back.q(0.3)


MATCHED = {
    "seed": 2,
    "system": {"name": "dubins", "betas": [0.1], "true_systems": [{"turn_gain": 0.95}]},
    "calibration": {"n_problems": 16, "plans_per_problem": 3, "method": "deployment-matched",
                    "pilot_iterations": 1},
    "evaluation": {"n_problems": 6, "alphas": [0.5], "baseline": False},
}


def test_the_workflow_tightens_by_the_pilot_and_certifies_with_the_matched_quantile():
    config = parse_config(MATCHED)
    calibrations = calibrate_scores(config, workers=1, progress=False)
    assert set(calibrations) == {("beta=0.1", "full-state"), ("gain=0.95", "full-state")}
    cal = calibrations["gain=0.95", "full-state"]
    level = cal.level(0.5)
    n_pilot = config.calibration.n_pilot()  # the matched split follows the pilot split
    assert n_pilot == 6 and level.problem_indices.min() >= n_pilot
    assert cal.metadata["pilot_history"][0] and len(cal.metadata["pilot_history"]) == 2
    problem = build.sample_problem(config, "test", 0)
    tight = cal.tighten(problem, 0.5)
    np.testing.assert_allclose(tight.tube.offsets, level.pilot)
    result = run_experiment(config, workers=1, progress=False)
    rows = result.results
    assert set(rows.true_system) == {"beta=0.1", "gain=0.95"}
    assert np.allclose(rows.q_tightened, [cal.tightening_q(0.5) if s == "gain=0.95" else
                                          calibrations["beta=0.1", "full-state"].tightening_q(0.5)
                                          for s in rows.true_system])
    assert (rows.certified <= rows.found).all()


def test_pilot_options_belong_to_the_matched_method():
    with pytest.raises(Exception, match="pilot_margin: only the deployment-matched"):
        parse_config({"system": {"name": "dubins", "betas": [0.1]},
                      "calibration": {"pilot_margin": 0.2}})
