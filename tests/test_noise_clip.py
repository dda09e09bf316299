"""The Dubins car's noise clip defaults to three standard deviations of its noise."""

import numpy as np
import pytest

from cct_drake.config import parse_config
from cct_drake.dynamics import Dubins, DubinsParams
from cct_drake.workflows import build


def _cars(entries):
    config = parse_config({"system": {"name": "dubins", "betas": [], "true_systems": entries}})
    return build.true_systems(config.system)


def test_a_noisy_car_without_a_clip_is_clipped_at_three_sigma():
    (car,) = _cars([{"noise_std": 0.02}])
    assert car.dynamics.params.noise_clip == pytest.approx(0.06)
    assert DubinsParams(noise_std=0.5).noise_clip == pytest.approx(1.5)
    # the clip binds: no velocity disturbance beyond 3 sigma in 20 000 draws (and some at it)
    noisy, exact = Dubins(DubinsParams(noise_std=0.5)), Dubins()
    states, controls = np.zeros((20_000, 3)), np.zeros((20_000, 1))
    noise = (noisy.step(states, controls, np.random.default_rng(0))
             - exact.step(states, controls)) / noisy.dt
    assert np.abs(noise).max() == pytest.approx(1.5)

def test_an_explicit_clip_and_a_deterministic_car_keep_their_values():
    explicit, gain = _cars([{"noise_std": 0.02, "noise_clip": 0.5}, {"turn_gain": 0.9}])
    assert explicit.dynamics.params.noise_clip == 0.5
    assert gain.dynamics.params.noise_clip == 3.0  # unused, as recorded in calibrations
    assert DubinsParams().noise_clip == 3.0


def test_a_bad_noise_std_is_still_one_clear_error():
    with pytest.raises(ValueError, match="noise_std"):
        _cars([{"noise_std": -1.0}])
    with pytest.raises(ValueError, match="noise_std"):
        DubinsParams(noise_std="a")
