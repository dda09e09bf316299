"""The PAC (training-conditional) quantile: ``calibration.pac_delta``."""

import numpy as np
import pytest

from cct_drake.config import ConfigError, parse_config
from cct_drake.conformal import (
    Calibration,
    CalibrationMismatch,
    conformal_quantile,
    conformal_rank,
    load_calibrations,
    save_calibrations,
)
from cct_drake.conformal.quantile import level_of_rank, min_calibration_size
from cct_drake.stats import beta_cdf
from cct_drake.workflows import build
from cct_drake.workflows.calibration import METHODS, calibrate_scores, calibration_identity
from cct_drake.workflows.systems import true_systems

CASES = [(n, alpha, delta) for n in (5, 19, 40, 99, 300) for alpha in (0.5, 0.3, 0.1)
         for delta in (0.05, 0.1, 0.3, 0.7)]


@pytest.mark.parametrize("n, alpha, delta", CASES)
def test_the_pac_rank_is_the_smallest_rank_with_at_most_delta_below_the_level(n, alpha, delta):
    """Against a scan of every rank from the paper's (never below it, which a large δ alone
    would allow); ``n + 1`` when none will do."""
    marginal = conformal_rank(n, alpha)
    ok = [k for k in range(marginal, n + 1) if beta_cdf(1 - alpha, k, n + 1 - k) <= delta]
    assert conformal_rank(n, alpha, delta) == (ok[0] if ok else n + 1)
    k = conformal_rank(n, alpha, delta)
    if k <= n:  # its level is the inverse: rank k serves 1 - alpha but not a hair above
        level = level_of_rank(k, n, delta)
        assert level >= 1 - alpha - 1e-12
        assert conformal_rank(n, 1 - level * (1 + 1e-6), delta) > k


def test_pac_calibration_sets_cover_at_least_one_minus_alpha_with_probability_one_minus_delta():
    """Uniform scores: the coverage given a calibration set is its quantile itself. Over 4,000
    sets of 40, the fraction covering less than 1 - α is at most δ (+3 standard errors:
    false failure rate about 0.1 %); the marginal quantile's fraction is far above δ, so the
    check can fail."""
    rng = np.random.default_rng(7)
    alpha, delta, draws = 0.3, 0.1, 4000
    sets = rng.uniform(size=(draws, 40))
    pac = np.array([conformal_quantile(s, alpha, delta) for s in sets])
    marginal = np.array([conformal_quantile(s, alpha) for s in sets])
    bound = delta + 3 * np.sqrt(delta * (1 - delta) / draws)
    assert np.mean(pac < 1 - alpha) <= bound
    assert np.mean(marginal < 1 - alpha) > 0.3
    assert np.mean(marginal) >= 1 - alpha - 3 * marginal.std() / np.sqrt(draws)


def test_a_calibration_takes_the_pac_quantile_and_keeps_it_in_its_file(tmp_path):
    scores = np.arange(1.0, 41.0)
    cal = Calibration(scores, system="dubins", pac_delta=0.1)
    assert cal.q(0.3) == conformal_quantile(scores, 0.3, 0.1) > Calibration(scores, "d").q(0.3)
    assert cal.rank(0.3) == conformal_rank(40, 0.3, 0.1)
    save_calibrations(tmp_path / "c.json", [cal, Calibration(scores, "dubins")])
    back, plain = load_calibrations(tmp_path / "c.json")
    assert back.pac_delta == 0.1 and back.q(0.3) == cal.q(0.3)
    assert plain.pac_delta is None and "pac_delta" not in plain.to_dict()  # as before
    assert min_calibration_size(0.1, 0.1) > min_calibration_size(0.1)


BASE = {"system": {"name": "dubins", "betas": [0.1]}, "planner": {"max_iterations": 500},
        "problems": {"horizon": 300}, "calibration": {"n_problems": 30, "plans_per_problem": 2},
        "evaluation": {"alphas": [0.5, 0.2]}}


def test_the_option_is_dumped_and_bound_only_when_set():
    plain = parse_config(BASE)
    assert "pac_delta" not in plain.model_dump(mode="json")["calibration"]  # hashes unchanged
    pac = parse_config({**BASE, "calibration": {**BASE["calibration"], "pac_delta": 0.1}})
    assert pac.model_dump(mode="json")["calibration"]["pac_delta"] == 0.1
    assert parse_config(pac.model_dump(mode="json")) == pac
    with pytest.raises(ConfigError, match="pac_delta"):
        parse_config({**BASE, "calibration": {"pac_delta": 1.5}})


def _identity(config):
    nominal = build.nominal_model(config.system)
    system = true_systems(config.system)[0]
    return calibration_identity(config, METHODS[config.calibration.method], system,
                                config.calibration.score[0], [config.planner], nominal)


@pytest.mark.parametrize("method", ["sup-over-plans", "deployment-matched"])
def test_a_pac_calibration_is_more_conservative_and_refused_for_a_marginal_config(method):
    section = {**BASE["calibration"], "method": method}
    plain = parse_config({**BASE, "calibration": section})
    pac = parse_config({**BASE, "calibration": {**section, "pac_delta": 0.1}})
    marginal_cal = calibrate_scores(plain, workers=1, progress=False)["beta=0.1", "full-state"]
    pac_cal = calibrate_scores(pac, workers=1, progress=False)["beta=0.1", "full-state"]
    assert pac_cal.pac_delta == 0.1 and pac_cal.identity["method"]["pac_delta"] == 0.1
    if method == "sup-over-plans":  # the same scores, a higher rank
        np.testing.assert_array_equal(pac_cal.scores, marginal_cal.scores)
        assert pac_cal.q(0.5) > marginal_cal.q(0.5)
    pac_cal.check(_identity(pac))
    with pytest.raises(CalibrationMismatch, match=r"method\.pac_delta: 0\.1 in the calibration, "
                                                  "not expected"):
        pac_cal.check(_identity(plain))
    with pytest.raises(CalibrationMismatch, match=r"method\.pac_delta: not recorded"):
        marginal_cal.check(_identity(pac))
