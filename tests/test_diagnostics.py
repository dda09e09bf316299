"""Diagnostics: training-conditional coverage, infinite quantiles, highest certified level."""

import math

import numpy as np
import pytest

from cct_drake.config import parse_config
from cct_drake.conformal import (
    Calibration,
    PowerProfile,
    TimeNormalizedScore,
    diagnose,
    max_certified_level,
)
from cct_drake.dynamics import Dubins
from cct_drake.problems import Circle, PlanningProblem, Workspace
from cct_drake.stats import beta_cdf, binomial_cdf
from cct_drake.workflows import build
from cct_drake.workflows.solve import solve_problem


def test_beta_and_binomial_cdfs_match_closed_forms():
    assert beta_cdf(0.5, 2, 3) == pytest.approx(11 / 16)  # P(Bin(4, 1/2) >= 2)
    for x in [0.0, 0.13, 0.5, 0.97, 1.0]:
        assert beta_cdf(x, 1, 1) == pytest.approx(x)
        assert beta_cdf(x, 1, 7) == pytest.approx(1 - (1 - x) ** 7)
        assert beta_cdf(x, 7, 1) == pytest.approx(x**7)
    for k in range(-1, 13):
        exact = sum(math.comb(12, j) * 0.3**j * 0.7 ** (12 - j) for j in range(max(k + 1, 0)))
        assert binomial_cdf(k, 12, 0.3) == pytest.approx(min(exact, 1.0), abs=1e-12)
    # Large n stays finite and monotone (terms computed in logs).
    assert 0 < binomial_cdf(900, 1000, 0.9) < binomial_cdf(910, 1000, 0.9) < 1
    with pytest.raises(ValueError, match="integer"):
        beta_cdf(0.5, 1.5, 2)


def test_diagnose_by_hand():
    cal = Calibration(np.arange(1.0, 20.0), "dubins")  # n = 19
    d = diagnose(cal, 0.1, epsilon=0.05)
    assert (d.n, d.rank, d.q, d.min_n) == (19, 18, 18.0, 9)
    assert d.coverage_beta == (18, 2) and d.mean_coverage == pytest.approx(0.9)
    # P(Beta(18, 2) >= c) = 1 - P(Bin(19, c) >= 18) = 1 - 19 c^18 (1 - c) - c^19, c = 0.85.
    c = 0.85
    assert d.p_coverage_at_least == pytest.approx(1 - 19 * c**18 * (1 - c) - c**19)
    assert "Beta(18, 2)" in d.message
    assert d.to_dict()["q"] == 18.0


def test_diagnose_explains_an_infinite_quantile():
    d = diagnose(Calibration(np.ones(5), "dubins"), 0.1)
    assert math.isinf(d.q) and d.coverage_beta is None and d.to_dict()["q"] is None
    assert "q is infinite at alpha=0.1" in d.message
    assert "at least 9 calibration problems" in d.message


@pytest.fixture
def straight_run():
    """Straight from (3, 12.5) heading +x for 150 steps, ending 1 inside a radius-3 goal."""
    problem = PlanningProblem(Workspace(0, 0, 25, 25), (Circle((12.0, 15.5), 1.5),),
                              np.array([3.0, 12.5, 0.0]), Circle((20.0, 12.5), 3.0), horizon=200)
    return problem, np.zeros((150, 1))


def test_max_certified_level_is_the_last_certified_rank(straight_run):
    problem, controls = straight_run
    car = Dubins()
    # Constant radius: the goal margin 1 binds; scores 0.05 .. 1.85 give 10 scores <= 1.
    cal = Calibration(np.linspace(0.05, 1.85, 19), "dubins")
    level = max_certified_level(cal, controls, problem, car)
    assert level == pytest.approx(10 / 20)
    assert cal.certify(controls, problem, car, 1 - level).certified
    assert not cal.certify(controls, problem, car, 1 - level - 1 / 20).certified
    # Monotone: certified at every level up to it, at none above.
    for alpha in np.linspace(0.02, 0.98, 49):
        assert cal.certify(controls, problem, car, alpha).certified == (1 - alpha <= level + 1e-9)
    # Per-step radii q·t·Δt: the goal binds at q <= 1/15.
    tn = Calibration(np.linspace(0.01, 0.19, 19), "dubins",
                     TimeNormalizedScore(PowerProfile(car.dt, 1.0, 1e-3)))
    assert max_certified_level(tn, controls, problem, car) == pytest.approx(6 / 20)
    # Not certified at any level when even the smallest score's tube fails.
    assert max_certified_level(Calibration([2.0, 3.0], "dubins"), controls, problem, car) is None


def test_solve_json_reports_max_certified_level():
    config = parse_config({"system": {"name": "dubins", "betas": [0.05]},
                           "planner": {"max_iterations": 2000}})
    system = build.true_systems(config.system)[0]
    cal = Calibration(np.linspace(0.0, 0.05, 20), "dubins")
    found = None
    for index in range(5):
        report = solve_problem(config, index, 0.5, cal, system)
        data = report.to_dict()
        assert "max_certified_level" in data
        if report.plan.found:
            found = data
            break
    assert found is not None
    assert found["certified"] and found["max_certified_level"] >= 0.5
    assert "calibration: n=20" in report.summary()
