"""The quadrotor simulated by Drake: the package's equations in the limit, a true system of
its own otherwise, and a registered true system of the quadrotor case study."""

import numpy as np
import pytest

from cct_drake.config import parse_config
from cct_drake.controllers import LQRTracker, OpenLoop, execute
from cct_drake.dynamics import (
    DrakeQuadrotor,
    DrakeQuadrotorParams,
    PlanarQuadrotor,
    QuadrotorParams,
)
from cct_drake.workflows import build

NO_LAG_NO_DRAG = DrakeQuadrotorParams(rotor_time_constant=0.0, linear_drag=0.0,
                                      angular_drag=0.0)
X0 = np.array([5.0, 5.0, 0.0, 0.0, 0.0, 0.0])


def _controls(dt: float, seconds: float = 1.0) -> np.ndarray:
    steps = round(seconds / dt)
    held = np.random.default_rng(0).uniform(-1, 1, (10, 2)) * [5.0, 0.5]
    return np.repeat(held, steps // 10, axis=0)


def _largest_difference(dt: float, params: DrakeQuadrotorParams, stochastic: bool) -> float:
    base = QuadrotorParams(dt=dt, stochastic=stochastic)
    controls = _controls(dt)
    simulated = DrakeQuadrotor(base, params).rollout(X0, controls, np.random.default_rng(1))
    equations = PlanarQuadrotor(base).rollout(X0, controls, np.random.default_rng(1))
    return float(np.abs(simulated - equations).max())


@pytest.mark.parametrize("stochastic", [False, True])
def test_without_lag_and_drag_it_is_the_analytic_quadrotor_to_first_order_in_dt(stochastic):
    """Over 1 s of held controls (and, stochastic, the same noise draws) the simulated vehicle
    stays within 0.05 of the package's explicit-Euler equations at Δt = 0.01 (measured 0.017
    without noise, 0.030 with it), and the difference falls about tenfold with Δt (the Euler
    step's first-order error)."""
    coarse = _largest_difference(0.01, NO_LAG_NO_DRAG, stochastic)
    fine = _largest_difference(0.001, NO_LAG_NO_DRAG, stochastic)
    assert coarse < 0.05
    assert fine < 0.2 * coarse


def test_rotor_lag_and_drag_make_it_another_system():
    assert _largest_difference(0.001, DrakeQuadrotorParams(), False) > 0.05


def test_lqr_tracks_the_simulated_vehicle_better_than_open_loop():
    base = QuadrotorParams(dt=0.01)
    nominal = PlanarQuadrotor(QuadrotorParams(dt=0.01, stochastic=False))
    true = DrakeQuadrotor(base)
    controls = 0.5 * _controls(0.01, 2.0)
    deviation = {}
    for law in (OpenLoop(nominal), LQRTracker(nominal)):
        plan = law.track(controls, x_init=X0)
        states = execute(true, plan, X0, np.random.default_rng(2))
        deviation[law.name] = np.linalg.norm(states - plan.nominal_states, axis=1).max()
    assert deviation["lqr"] < 0.25 * deviation["open-loop"], deviation


def test_it_is_a_true_system_of_the_quadrotor_config_and_of_a_calibration_file():
    config = parse_config({"system": {"name": "quadrotor", "dt": 0.01, "true_systems": [
        {"label": "quadrotor"},
        {"label": "drake", "simulator": "drake", "rotor_time_constant": 0.05}]}})
    paper, drake = build.true_systems(config.system)
    assert isinstance(paper.dynamics, PlanarQuadrotor) and paper.label == "quadrotor"
    assert isinstance(drake.dynamics, DrakeQuadrotor)
    assert drake.dynamics.params.rotor_time_constant == 0.05 and drake.dynamics.stochastic
    identity = drake.dynamics.identity()
    assert build.dynamics_from_identity(identity).identity() == identity
    # the paper's system keeps its identity, and a config without the list dumps as before
    assert "simulator" not in paper.dynamics.identity()
    assert "true_systems" not in parse_config(
        {"system": {"name": "quadrotor"}}).model_dump(mode="json")["system"]


def test_drake_options_belong_to_a_drake_true_system():
    with pytest.raises(ValueError, match="linear_drag: only a true system with simulator: drake"):
        parse_config({"system": {"name": "quadrotor", "true_systems": [
            {"label": "a", "linear_drag": 0.2}]}})
