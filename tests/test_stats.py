"""The Wilson interval against known answers."""

import math

import numpy as np
import pytest

from cct_drake.stats import guarantee_floor, guarantee_se, wilson_interval


@pytest.mark.parametrize("k, n, low, high", [
    # Tabulated 95 % Wilson intervals (4 decimals); at k = 0 and k = n the closed forms
    # z²/(n + z²) and n/(n + z²).
    (8, 10, 0.4902, 0.9433),
    (50, 100, 0.4038, 0.5962),
    (1, 3, 0.0615, 0.7923),
    (0, 10, 0.0, 1.96**2 / (10 + 1.96**2)),
    (10, 10, 10 / (10 + 1.96**2), 1.0),
])
def test_known_answers(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=1e-4)
    assert hi == pytest.approx(high, abs=1e-4)


def test_symmetric_in_successes_and_failures():
    lo, hi = wilson_interval(3, 17)
    lo_c, hi_c = wilson_interval(14, 17)
    assert (lo, hi) == pytest.approx((1 - hi_c, 1 - lo_c))


def test_vectorised_and_empty_cells():
    lo, hi = wilson_interval([0, 5], [0, 10])
    assert np.isnan(lo[0]) and np.isnan(hi[0])
    assert 0 < lo[1] < 0.5 < hi[1] < 1
    assert wilson_interval(5, 10, z=2.58)[0] < wilson_interval(5, 10)[0]  # 99 % is wider


@pytest.mark.parametrize("n_calibration", [None, 0, -3])
def test_guarantee_floor_without_a_calibration_is_nan(n_calibration):
    """No calibration scores, no floor (a size of 0 gave a finite one)."""
    assert math.isnan(guarantee_floor(0.1, 100, n_calibration))


def test_guarantee_floor_width_and_binomial_rule():
    assert guarantee_floor(0.1, 100, 98) == 1 - 0.1 - 3 * guarantee_se(0.1, 100, 98)
    assert guarantee_floor(0.1, 100, 98, width=2) == 1 - 0.1 - 2 * guarantee_se(0.1, 100, 98)
    # an infinite calibration set has no spread: the binomial SE alone
    assert guarantee_floor(0.1, 100, math.inf, width=2) == 1 - 0.1 - 2 * guarantee_se(0.1, 100)
    assert math.isnan(guarantee_floor(0.1, 0, 98))
