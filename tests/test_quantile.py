import math

import numpy as np
import pytest

from cct_drake.conformal import conformal_quantile, conformal_rank, min_calibration_size


def test_quantile_by_hand():
    scores = [0.5, 0.1, 0.9, 0.3, 0.7]  # sorted: 0.1 0.3 0.5 0.7 0.9
    assert conformal_quantile(scores, 0.5) == 0.5  # rank ceil(6 * 0.5) = 3
    assert conformal_quantile(scores, 0.4) == 0.7  # rank ceil(3.6) = 4
    assert conformal_quantile(scores, 0.2) == 0.9  # rank ceil(4.8) = 5
    assert conformal_quantile(scores, 0.9) == 0.1  # rank ceil(0.6) = 1


def test_rank_is_exact_when_the_product_is_an_integer():
    # 100 * (1 - 0.1) is 90.00000000000001 in floating point; the rank must still be 90.
    assert conformal_rank(99, 0.1) == 90
    assert conformal_quantile(np.arange(1.0, 100.0), 0.1) == 90.0


def test_infinite_when_rank_exceeds_n():
    assert math.isinf(conformal_quantile([1.0, 2.0, 3.0], 0.1))  # rank ceil(3.6) = 4 > 3
    assert math.isinf(conformal_quantile([], 0.5))
    assert min_calibration_size(0.1) == 9
    assert math.isfinite(conformal_quantile(np.ones(9), 0.1))
    assert math.isinf(conformal_quantile(np.ones(8), 0.1))


@pytest.mark.parametrize("alpha", [0.0, 1.0, -0.1, 1.5])
def test_alpha_outside_unit_interval_is_an_error(alpha):
    with pytest.raises(ValueError, match="alpha"):
        conformal_quantile([1.0, 2.0], alpha)


def test_nan_and_minus_infinity_are_errors_but_plus_infinity_is_a_score():
    for bad in (np.nan, -np.inf):
        with pytest.raises(ValueError, match=r"real numbers or \+inf"):
            conformal_quantile([1.0, bad], 0.5)
    # rank ceil(4 * 0.5) = 2 of 3: the infinite score lies above it
    assert conformal_quantile([1.0, 2.0, np.inf], 0.5) == 2.0
    assert conformal_quantile([1.0, np.inf], 0.5) == np.inf  # rank 2 of 2 is the infinite one



@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.5])
def test_marginal_coverage_lies_in_the_conformal_interval(alpha):
    """Coverage over fresh calibration/test draws lies in [1 - α, 1 - α + 1/(n + 1)].

    Each of M trials draws n calibration scores and 100 test scores from a continuous
    distribution; the mean coverage over trials has standard error below 0.3 / sqrt(M). The
    bounds are widened by 4 standard errors: false-failure rate below 1e-4 per alpha.
    """
    rng = np.random.default_rng(12345)
    n, trials, n_test = 49, 2000, 100
    coverage = np.empty(trials)
    for i in range(trials):
        q = conformal_quantile(rng.exponential(size=n), alpha)
        coverage[i] = np.mean(rng.exponential(size=n_test) <= q)
    se = coverage.std(ddof=1) / np.sqrt(trials)
    assert coverage.mean() >= 1 - alpha - 4 * se
    assert coverage.mean() <= 1 - alpha + 1 / (n + 1) + 4 * se
