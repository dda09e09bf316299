"""Tracking laws: known Riccati answers, exact nominal tracking, and feedback that helps."""

import numpy as np
import pytest

from cct_drake.controllers import (
    LQROptions,
    LQRTracker,
    OpenLoop,
    execute,
    riccati_gains,
    wrap_angle,
)
from cct_drake.dynamics import Dubins, DubinsParams, PlanarQuadrotor, QuadrotorParams


def _double_integrator(dt=0.1):
    a = np.array([[1.0, dt], [0.0, 1.0]])
    b = np.array([[0.5 * dt**2], [dt]])
    return a, b


def test_one_step_gain_is_the_hand_solution():
    a, b = _double_integrator()
    q, r, qf = np.diag([2.0, 0.5]), np.array([[0.3]]), np.diag([5.0, 1.0])
    k = riccati_gains(a[None], b[None], q, r, qf)[0]
    expected = -np.linalg.solve(r + b.T @ qf @ b, b.T @ qf @ a)
    np.testing.assert_allclose(k, expected, rtol=1e-14)


def test_long_horizon_gain_is_drakes_infinite_horizon_lqr():
    from pydrake.math import DiscreteAlgebraicRiccatiEquation

    a, b = _double_integrator()
    q, r = np.diag([1.0, 0.1]), np.array([[0.01]])
    horizon = 2000
    k = riccati_gains(np.repeat(a[None], horizon, 0), np.repeat(b[None], horizon, 0), q, r, q)
    p = DiscreteAlgebraicRiccatiEquation(a, b, q, r)
    k_inf = -np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    np.testing.assert_allclose(k[0], k_inf, rtol=1e-9)
    # the closed loop of the stationary gain is stable
    assert np.max(np.abs(np.linalg.eigvals(a + b @ k_inf))) < 1


def _random_controls(model, steps, rng, hold=10):
    held = rng.uniform(model.control_lower, model.control_upper,
                       (steps // hold, model.control_dim))
    return np.repeat(held, hold, axis=0)


@pytest.mark.parametrize("model", [Dubins(), PlanarQuadrotor(QuadrotorParams(stochastic=False))])
def test_closed_loop_without_mismatch_is_the_nominal_trajectory(model):
    rng = np.random.default_rng(3)
    controls = _random_controls(model, 200, rng)
    x0 = np.zeros(model.state_dim)
    x0[:2] = 10.0
    plan = LQRTracker(model).track(controls, x_init=x0)
    assert np.array_equal(execute(model, plan, x0), model.rollout(x0, controls))


def test_open_loop_execution_is_the_rollout():
    true = PlanarQuadrotor(QuadrotorParams(dt=0.01))
    nominal = PlanarQuadrotor(QuadrotorParams(dt=0.01, stochastic=False))
    controls = _random_controls(nominal, 100, np.random.default_rng(0))
    plan = OpenLoop(nominal).track(controls, x_init=np.zeros(6))
    assert plan.gains is None
    got = execute(true, plan, np.zeros(6), np.random.default_rng(5))
    assert np.array_equal(got, true.rollout(np.zeros(6), controls, np.random.default_rng(5)))


def test_feedback_tracks_the_noisy_quadrotor_better_than_open_loop():
    """Over 20 noise draws of a 2.5-s plan (the disturbance N(0, 1) clipped at 3, Δt = 0.01),
    the closed loop's largest position deviation is below a quarter of the open loop's on
    every draw (measured: 0.03 against 1.1 on average, worst ratio 0.12): open loop it grows
    like t^3.4, closed loop the feedback holds it near the noise's one-step size."""
    true = PlanarQuadrotor(QuadrotorParams(dt=0.01))
    nominal = PlanarQuadrotor(QuadrotorParams(dt=0.01, stochastic=False))
    controls = 0.3 * _random_controls(nominal, 250, np.random.default_rng(1), hold=25)
    x0 = np.array([10.0, 10.0, 0, 0, 0, 0])
    closed = LQRTracker(nominal).track(controls, x_init=x0)
    opened = OpenLoop(nominal).track(controls, x_init=x0)
    for seed in range(20):
        dev = {}
        for name, plan in (("closed", closed), ("open", opened)):
            states = execute(true, plan, x0, np.random.default_rng(seed))
            dev[name] = np.linalg.norm(states[:, :2] - plan.nominal_states[:, :2], axis=1).max()
        assert dev["closed"] < 0.25 * dev["open"], (seed, dev)


def _largest_deviation(true, law, controls, x0):
    plan = law.track(controls, x_init=x0)
    states = execute(true, plan, x0)
    return np.linalg.norm(states[:, :2] - plan.nominal_states[:, :2], axis=1).max()


def test_feedback_corrects_turn_errors_not_a_slowdown():
    """The turn rate is the car's only lever. A 10 % turn-gain error and a 0.01 rad/s heading
    drift are corrected (the largest position deviation falls below a tenth); a 10 % slowdown
    is not: on a straight line its along-track error (0.1 of the distance) is exactly the open
    loop's, and on a curved plan the feedback's turns make the deviation larger."""
    nominal = Dubins()
    curved = np.repeat([[0.5], [-0.5], [0.0]], 100, axis=0)
    x0 = np.array([5.0, 5.0, 0.0])
    for true in (Dubins(DubinsParams(turn_gain=0.9)), Dubins(DubinsParams(heading_drift=0.01))):
        open_dev = _largest_deviation(true, OpenLoop(nominal), curved, x0)
        assert _largest_deviation(true, LQRTracker(nominal), curved, x0) < 0.1 * open_dev
    slowed = Dubins(DubinsParams(beta=0.1))
    straight = np.zeros((300, 1))
    open_dev = _largest_deviation(slowed, OpenLoop(nominal), straight, x0)
    assert open_dev == pytest.approx(3.0)
    assert _largest_deviation(slowed, LQRTracker(nominal), straight, x0) == pytest.approx(3.0)
    assert (_largest_deviation(slowed, LQRTracker(nominal), curved, x0)
            > _largest_deviation(slowed, OpenLoop(nominal), curved, x0))


def test_heading_error_is_wrapped():
    nominal = Dubins()
    controls = np.zeros((20, 1))
    x0 = np.array([5.0, 5.0, np.pi - 0.01])
    plan = LQRTracker(nominal).track(controls, x_init=x0)
    # the same pose, written 2 pi lower: no correction is due
    states = plan.nominal_states[:1].copy()
    states[0, 2] -= 2 * np.pi
    np.testing.assert_allclose(plan.unsaturated(0, states), controls[:1], atol=1e-12)
    np.testing.assert_allclose(wrap_angle(np.array([np.pi, -np.pi, 3 * np.pi / 2])),
                               [-np.pi, -np.pi, -np.pi / 2])


def test_controls_are_saturated_at_the_bounds():
    nominal = Dubins()
    plan = LQRTracker(nominal).track(np.zeros((20, 1)), x_init=np.array([5.0, 5.0, 0.0]))
    far = plan.nominal_states[:1] + np.array([[0.0, 50.0, 0.0]])
    assert abs(plan.unsaturated(0, far)[0, 0]) > 1
    assert abs(plan.saturate(plan.unsaturated(0, far))[0, 0]) == nominal.params.max_turn_rate
    saturated = []
    execute(nominal, plan, far[0], saturated=saturated)
    assert saturated[0] and len(saturated) == 20


def test_weights_of_the_wrong_length_are_one_line_errors():
    with pytest.raises(ValueError, match=r"execution.state_weights: 2 weights for the dubins"):
        LQRTracker(Dubins(), LQROptions(state_weights=(1.0, 1.0)))
    with pytest.raises(ValueError, match="state_weights"):
        LQROptions(state_weights=(1.0, -1.0, 1.0))


def test_identity_writes_the_default_weights_out():
    identity = LQRTracker(Dubins()).identity()
    assert identity == {"controller": "lqr", "state_weights": [100.0] * 3,
                        "control_weights": [4.0], "terminal_weights": [100.0] * 3}
    assert OpenLoop(Dubins()).identity() == {"controller": "open-loop"}
