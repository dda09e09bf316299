"""The capsule score's gauge in closed form against the bisection it replaced."""

import numpy as np
import pytest

from cct_drake.scores.capsule import capsule_gauge


def bisected_gauge(reach, perp, w, extent, width, iterations=60):
    """The former definition: 60 halvings of ``[0, hypot(reach, perp) / width]``."""
    reach, perp, w = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (reach, perp, w)))
    lo, hi = np.zeros(reach.shape), np.hypot(reach, perp) / width
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        inside = np.maximum(reach - mid * extent * w, 0.0) ** 2 + perp**2 <= (mid * width) ** 2
        hi, lo = np.where(inside, mid, hi), np.where(inside, lo, mid)
    return hi


def _inside(q, reach, perp, w, extent, width):
    return np.maximum(reach - q * extent * w, 0.0) ** 2 + perp**2 <= (q * width) ** 2


@pytest.mark.parametrize("extent, width", [(0.2, 0.01), (0.01, 0.2), (0.1, 0.1), (0.0, 0.05),
                                           (3.0, 1e-12)])
def test_the_closed_form_is_the_bisections_gauge(extent, width):
    rng = np.random.default_rng(11)
    n = 20000
    # components as a capsule score sees them: reach and perp per unit radius, w = d / rho
    reach = rng.exponential(0.1, n) * (rng.random(n) > 0.1)
    perp = rng.exponential(0.01, n) * (rng.random(n) > 0.1)
    w = np.where(rng.random(n) < 0.05, 0.0, rng.random(n))
    closed = capsule_gauge(reach, perp, w, extent, width)
    bisected = bisected_gauge(reach, perp, w, extent, width)
    # the bisection ends within 2^-60 of its first bracket: 1e-12 apart on every shape a fit
    # gives; a flat capsule (width 1e-12) has brackets up to 1e11 wide, resolved to ~1e-7
    resolution = np.hypot(reach, perp) / width * 2.0**-60
    assert np.all(np.abs(closed - bisected) <= np.maximum(1e-12 * closed, 2 * resolution))
    if width >= 1e-3:
        np.testing.assert_allclose(closed, bisected, rtol=1e-12, atol=1e-15)
    # the defining property: the point is inside at the gauge (to rounding), outside below it
    assert np.all(_inside(closed * (1 + 1e-12), reach, perp, w, extent, width))
    positive = closed > 0
    assert not np.any(_inside(closed[positive] * (1 - 1e-9), reach[positive], perp[positive],
                              w[positive], extent, width))


def test_the_gauge_in_its_two_regimes():
    # beside the segment the radius binds: perp / width
    assert capsule_gauge(0.1, 0.02, 1.0, 1.0, 0.01) == pytest.approx(2.0, rel=1e-15)
    # on the axis beyond the end: reach = q (extent + width)
    assert capsule_gauge(0.21, 0.0, 1.0, 0.2, 0.01) == pytest.approx(1.0, rel=1e-15)
    # no segment (w = 0): the ball's gauge
    assert capsule_gauge(0.3, 0.4, 0.0, 5.0, 0.5) == pytest.approx(1.0, rel=1e-15)
    assert capsule_gauge(0.0, 0.0, 0.5, 0.2, 0.01) == 0.0
