import numpy as np
import pytest

from cct_drake.dynamics import Dubins, DubinsParams, PlanarQuadrotor, QuadrotorParams


def test_straight_line_and_slowdown_by_hand():
    controls = np.zeros((10, 1))
    nominal = Dubins(DubinsParams(dt=0.1)).rollout(np.zeros(3), controls)
    slowed = Dubins(DubinsParams(dt=0.1, beta=0.2)).rollout(np.zeros(3), controls)
    np.testing.assert_allclose(nominal[-1], [1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(slowed[-1], [0.8, 0.0, 0.0], atol=1e-12)


def test_full_circle_returns_to_start():
    car = Dubins(DubinsParams(dt=0.001, max_turn_rate=1.0))
    steps = round(2 * np.pi / 0.001)
    states = car.rollout(np.zeros(3), np.ones((steps, 1)))
    assert np.max(np.abs(states[:, 1] - 1.0)) <= 1.0 + 1e-3  # a circle of radius 1 about (0, 1)
    np.testing.assert_allclose(states[-1, :2], [0.0, 0.0], atol=2e-3)


def test_deviation_is_beta_times_displacement_for_equal_headings():
    """Headings agree (turn rate is not slowed), so p - p̂ = -β (p̂ - p_0) exactly."""
    rng = np.random.default_rng(3)
    controls = rng.uniform(-1, 1, (50, 1))
    x0 = np.array([2.0, 3.0, 0.4])
    nominal = Dubins().rollout(x0, controls)
    true = Dubins(DubinsParams(beta=0.15)).rollout(x0, controls)
    np.testing.assert_allclose(true[:, :2] - nominal[:, :2], -0.15 * (nominal[:, :2] - x0[:2]),
                               atol=1e-12)
    np.testing.assert_array_equal(true[:, 2], nominal[:, 2])


def test_batched_rollout_matches_single():
    rng = np.random.default_rng(0)
    car = Dubins()
    controls = rng.uniform(-1, 1, (4, 30, 1))
    batch = car.rollout(np.zeros(3), controls)
    for b in range(4):
        np.testing.assert_array_equal(batch[b], car.rollout(np.zeros(3), controls[b]))


@pytest.mark.parametrize("params", [DubinsParams(), DubinsParams(beta=0.2, dt=0.05),
                                    DubinsParams(turn_gain=0.8, heading_drift=0.05)])
def test_rollout_is_the_step_loop_bit_for_bit(params):
    """The noiseless car's rollout runs over whole trajectories (``_rollout_in_time``); its
    states must equal the per-step loop's exactly (circle-world tables depend on them)."""
    car = Dubins(params)
    rng = np.random.default_rng(11)
    for horizon in (0, 1, 7, 250):
        x0 = np.column_stack([rng.uniform(0, 25, (3, 2)), rng.uniform(-10, 10, 3)])
        controls = rng.uniform(-2, 2, (3, horizon, 1))
        loop = np.empty((3, horizon + 1, 3))
        loop[:, 0] = x0
        for t in range(horizon):
            loop[:, t + 1] = car.step(loop[:, t], controls[:, t])
        assert np.array_equal(car.rollout(x0, controls), loop)
        assert np.array_equal(car.rollout(x0[1], controls[1]), loop[1])


def test_jacobians_match_finite_differences():
    rng = np.random.default_rng(1)
    car = Dubins()
    x, u = rng.normal(size=(8, 3)), rng.uniform(-1, 1, (8, 1))
    _, dx, du = car.step_with_jacobians(x, u)
    h = 1e-6
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        np.testing.assert_allclose(dx[:, :, i], (car.step(x + e, u) - car.step(x - e, u)) / (2 * h),
                                   atol=1e-8)
    np.testing.assert_allclose(du[:, :, 0], (car.step(x, u + h) - car.step(x, u - h)) / (2 * h),
                               atol=1e-8)


def test_compiled_step_matches_numpy_step():
    rng = np.random.default_rng(2)
    car = Dubins(DubinsParams(beta=0.1, turn_gain=0.9, heading_drift=0.05))
    compiled = car.compiled_step()
    x, u = rng.normal(size=(100, 3)), rng.uniform(-1, 1, (100, 1))
    out = np.empty(3)
    expected = car.step(x, u)
    for i in range(100):
        compiled.function(x[i], u[i], compiled.params, out)
        np.testing.assert_allclose(out, expected[i], rtol=1e-15, atol=1e-15)


def test_numpy_step_is_the_hand_written_formula():
    """The batch step runs the compiled function's source; check it against the module
    docstring's equations written out here."""
    rng = np.random.default_rng(4)
    p = DubinsParams(dt=0.2, speed=1.5, beta=0.1, turn_gain=0.9, heading_drift=0.05)
    x, u = rng.normal(size=(50, 3)), rng.uniform(-1, 1, (50, 1))
    v = p.speed * (1 - p.beta)
    expected = np.column_stack([x[:, 0] + p.dt * v * np.cos(x[:, 2]),
                                x[:, 1] + p.dt * v * np.sin(x[:, 2]),
                                x[:, 2] + p.dt * (p.turn_gain * u[:, 0] + p.heading_drift)])
    np.testing.assert_allclose(Dubins(p).step(x, u), expected, rtol=1e-14, atol=1e-14)


def test_only_deterministic_models_offer_a_compiled_step():
    assert Dubins(DubinsParams(noise_std=0.1)).compiled_step() is None
    assert PlanarQuadrotor(QuadrotorParams()).compiled_step() is None
    assert PlanarQuadrotor(QuadrotorParams(stochastic=False)).compiled_step() is not None


@pytest.mark.parametrize("kw", [dict(dt=0), dict(speed=-1), dict(beta=1.0), dict(beta=-0.1)])
def test_bad_parameters_are_refused(kw):
    with pytest.raises(ValueError):
        DubinsParams(**kw)


def test_bad_control_shape_is_refused():
    with pytest.raises(ValueError, match="controls must have shape"):
        Dubins().rollout(np.zeros(3), np.zeros((5, 2)))
