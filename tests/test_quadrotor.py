"""The planar quadrotor case study: true dynamics, learned model, training, calibration, CLI."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.config import ConfigError, TrainConfig, parse_config
from cct_drake.dynamics import LearnedModel, MLPNetwork, PlanarQuadrotor, QuadrotorParams
from cct_drake.dynamics._mlp_kernel import mlp_step
from cct_drake.dynamics.quadrotor_system import SHIPPED_QUADROTOR_MODEL, SHIPPED_QUADROTOR_MODELS
from cct_drake.planners import _rrt_kernel
from cct_drake.workflows import build
from cct_drake.workflows.batch.seeds import task_rng
from cct_drake.workflows.calibration.problem_scores import collect_plans, score_problem
from cct_drake.workflows.train_nominal import train_nominal

NOISELESS = PlanarQuadrotor(QuadrotorParams(stochastic=False))


def uniform_inputs(rng, batch, dynamics=NOISELESS):
    """States uniform in the state bounds (positions in the workspace) and controls."""
    upper = np.where(np.isinf(dynamics.state_upper), 25.0, dynamics.state_upper)
    lower = np.where(np.isinf(dynamics.state_lower), 0.0, dynamics.state_lower)
    x = rng.uniform(lower, upper, size=(batch, 6))
    u = rng.uniform(dynamics.control_lower, dynamics.control_upper, size=(batch, 2))
    return x, u


@pytest.fixture(scope="module")
def shipped():
    return LearnedModel(MLPNetwork.load(SHIPPED_QUADROTOR_MODEL), NOISELESS)


@pytest.fixture(scope="module", params=SHIPPED_QUADROTOR_MODELS, ids=lambda p: p.name)
def each_shipped(request):
    """Each shipped learned model with the noiseless dynamics it was trained for."""
    network = MLPNetwork.load(request.param)
    trained = {k: v for k, v in network.metadata["system"].items()
               if k in QuadrotorParams.__dataclass_fields__}
    return LearnedModel(network, PlanarQuadrotor(QuadrotorParams(**trained, stochastic=False)))


def random_network(rng, sizes, state_inputs):
    """An untrained network with non-trivial standardisation, to test evaluation paths."""
    return MLPNetwork(
        state_inputs,
        tuple(rng.normal(0, 0.7, (b, a)) for a, b in itertools.pairwise(sizes)),
        tuple(rng.normal(0, 0.3, b) for b in sizes[1:]),
        rng.normal(0, 1, sizes[0]), rng.uniform(0.5, 2, sizes[0]),
        rng.normal(0, 0.1, sizes[-1]), rng.uniform(0.01, 0.2, sizes[-1]),
    )


class Payload:
    """An arbitrary picklable object: weights-only loading must refuse to build it."""


# ------------------------------------------------------------------ true dynamics
def test_hover_is_an_equilibrium_and_free_fall_matches_gravity():
    x = NOISELESS.rollout(np.array([3.0, 4.0, 0, 0, 0, 0]), np.zeros((20, 2)))
    np.testing.assert_allclose(x[-1], [3.0, 4.0, 0, 0, 0, 0], atol=1e-12)
    # dT = -m g switches the thrust off: v_y falls by g dt per step.
    x = NOISELESS.rollout(np.zeros(6), np.tile([-9.8, 0.0], (10, 1)))
    np.testing.assert_allclose(x[-1, 4], -9.8 * NOISELESS.dt * 10)


def test_same_seed_gives_the_same_noisy_rollout_and_another_seed_does_not():
    true = PlanarQuadrotor(QuadrotorParams())
    controls = np.zeros((30, 2))
    a = true.rollout(np.zeros(6), controls, np.random.default_rng(7))
    b = true.rollout(np.zeros(6), controls, np.random.default_rng(7))
    c = true.rollout(np.zeros(6), controls, np.random.default_rng(8))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    with pytest.raises(ValueError, match="rng"):
        true.rollout(np.zeros(6), controls)


def test_disturbance_is_clipped_and_only_enters_the_velocities():
    # A huge standard deviation puts nearly every draw beyond the clip.
    true = PlanarQuadrotor(QuadrotorParams(noise_std=100.0, noise_clip=3.0))
    x, u = uniform_inputs(np.random.default_rng(0), 2000)
    w = (true.step(x, u, np.random.default_rng(1)) - NOISELESS.step(x, u)) / true.dt
    np.testing.assert_allclose(w[:, :3], 0.0, atol=1e-9)
    assert np.all(np.abs(w[:, 3:]) <= 3.0 + 1e-9)
    assert np.mean(np.isclose(np.abs(w[:, 3:]), 3.0)) > 0.95


def test_analytic_jacobians_match_finite_differences():
    x, u = uniform_inputs(np.random.default_rng(2), 50)
    check_jacobians(NOISELESS, x, u)


def check_jacobians(model, x, u, eps=1e-6, tol=1e-6):
    _, dx, du = model.step_with_jacobians(x, u)
    for k in range(6):
        e = np.zeros(6)
        e[k] = eps
        fd = (model.step(x + e, u) - model.step(x - e, u)) / (2 * eps)
        np.testing.assert_allclose(dx[:, :, k], fd, atol=tol)
    for k in range(2):
        e = np.zeros(2)
        e[k] = eps
        fd = (model.step(x, u + e) - model.step(x, u - e)) / (2 * eps)
        np.testing.assert_allclose(du[:, :, k], fd, atol=tol)


def test_compiled_analytic_step_equals_numpy_step():
    x, u = uniform_inputs(np.random.default_rng(3), 100)
    compiled = NOISELESS.compiled_step()
    out = np.empty(6)
    expected = NOISELESS.step(x, u)
    for i in range(len(x)):
        compiled.function(x[i], u[i], compiled.params, out)
        np.testing.assert_allclose(out, expected[i], rtol=1e-15, atol=1e-15)


# ------------------------------------------------------------------ learned model
def test_shipped_network_matches_the_noiseless_dynamics_on_held_out_states(each_shipped):
    # Fresh uniform draws over the state/control box (the training data were trajectories).
    # Stated error: per coordinate, the RMSE of the one-step increment is below 3% of the
    # spread (std) of the true increment, and no error exceeds 0.1 (state units per step).
    noiseless = each_shipped.base
    x, u = uniform_inputs(np.random.default_rng(4), 20000)
    true_inc = noiseless.step(x, u) - x
    err = each_shipped.step(x, u) - noiseless.step(x, u)
    rmse = np.sqrt(np.mean(err**2, axis=0))
    assert np.all(rmse < 0.03 * true_inc.std(axis=0)), rmse / true_inc.std(axis=0)
    assert np.abs(err).max() < 0.1


@pytest.mark.parametrize("sizes, state_inputs", [([6, 32, 32, 6], (2, 3, 4, 5)),
                                                  ([8, 17, 5, 9, 6], (0, 1, 2, 3, 4, 5))])
def test_numpy_and_numba_forward_equal_torch(sizes, state_inputs):
    net = random_network(np.random.default_rng(5), sizes, state_inputs)
    model = LearnedModel(net, NOISELESS)
    x, u = uniform_inputs(np.random.default_rng(6), 300)
    reference = x + net.torch_increment(x, u)
    scale = np.abs(reference) + 1e-3
    assert np.max(np.abs(model.step(x, u) - reference) / scale) < 1e-12
    compiled = model.compiled_step()
    assert compiled.function is mlp_step
    out = np.empty(6)
    for i in range(len(x)):
        mlp_step(x[i], u[i], compiled.params, out)
        assert np.max(np.abs(out - reference[i]) / scale[i]) < 1e-12


def test_learned_jacobians_match_finite_differences(each_shipped):
    x, u = uniform_inputs(np.random.default_rng(7), 50)
    check_jacobians(each_shipped, x, u, eps=1e-6, tol=1e-7)
    net = random_network(np.random.default_rng(8), [8, 17, 5, 9, 6], (0, 1, 2, 3, 4, 5))
    check_jacobians(LearnedModel(net, NOISELESS), x, u, eps=1e-6, tol=1e-7)


def test_checkpoint_round_trip_and_foreign_files_are_refused(tmp_path):
    import torch

    net = random_network(np.random.default_rng(9), [6, 4, 6], (2, 3, 4, 5))
    net.save(tmp_path / "net.pt")
    back = MLPNetwork.load(tmp_path / "net.pt")
    x, u = uniform_inputs(np.random.default_rng(10), 10)
    np.testing.assert_array_equal(back.increment(x, u), net.increment(x, u))

    torch.save({"header": "{}", "tensors": {}, "obj": Payload()}, tmp_path / "evil.pt")
    with pytest.raises(ValueError, match="not a cct_drake MLP checkpoint"):
        MLPNetwork.load(tmp_path / "evil.pt")
    torch.save({"header": json.dumps({"format": "other"}), "tensors": {}}, tmp_path / "other.pt")
    with pytest.raises(ValueError, match="unsupported checkpoint format"):
        MLPNetwork.load(tmp_path / "other.pt")


def test_training_is_seeded_and_reports_validation_error():
    config = TrainConfig.model_validate({
        "data": {"n_trajectories": 300, "steps_per_trajectory": 20},
        "network": {"hidden": [8]},
        "training": {"epochs": 3, "batch_size": 256},
    })
    a = train_nominal(config, progress=False)
    b = train_nominal(config, progress=False)
    x, u = uniform_inputs(np.random.default_rng(11), 50)
    np.testing.assert_array_equal(a.increment(x, u), b.increment(x, u))
    val = a.metadata["validation"]
    assert val["n_transitions"] > 0 and len(val["relative_rmse"]) == 6
    assert a.metadata["system"]["dt"] == 0.01


# ------------------------------------------------------------------ configs and calibration
def quick_config(**system) -> dict:
    with open("experiments/configs/quadrotor_quick.yaml") as f:
        data = yaml.safe_load(f)
    data["system"].update(system)
    # Few iterations with a long horizon: cheap runs that still find plans.
    data["planner"]["max_iterations"] = 5000
    data["problems"]["horizon"] = 300
    data["calibration"].update(n_problems=5, plans_per_problem=2)
    data["evaluation"].update(n_problems=2, alphas=[0.6, 0.3])
    return data


def test_quadrotor_config_is_strict_and_checked_against_the_checkpoint():
    with pytest.raises(ConfigError, match="noise_stdd"):
        parse_config(quick_config(noise_stdd=1.0))
    with pytest.raises(ValueError, match=r"system\.dt"):
        build.nominal_model(parse_config(quick_config(dt=0.02)).system)
    with pytest.raises(ValueError, match=r"system\.nominal_model: cannot read"):
        build.nominal_model(parse_config(quick_config(nominal_model="missing.pt")).system)
    config = parse_config(quick_config())
    (true,) = build.true_systems(config.system)
    assert true.label == "quadrotor" and true.beta is None and true.dynamics.stochastic
    assert isinstance(build.nominal_model(config.system), LearnedModel)
    analytic = build.nominal_model(parse_config(quick_config(nominal_model="analytic")).system)
    assert isinstance(analytic, PlanarQuadrotor) and not analytic.stochastic


def test_a_config_without_a_checkpoint_gets_the_shipped_one_trained_for_its_dynamics():
    for dt, name in ((0.01, "quadrotor_mlp.pt"), (0.001, "quadrotor_mlp_dt0.001.pt")):
        model = build.nominal_model(parse_config(quick_config(dt=dt)).system)
        assert model.source.endswith(name) and model.dt == dt
    with pytest.raises(ValueError, match=r"no shipped nominal model fits \(quadrotor_mlp\.pt: "
                       r"system\.dt .*; quadrotor_mlp_dt0\.001\.pt: system\.dt"):
        build.nominal_model(parse_config(quick_config(dt=0.005)).system)


def test_stochastic_calibration_score_is_the_maximum_over_plans_and_draws():
    config = parse_config(quick_config(noise_draws_per_plan=3))
    nominal = build.nominal_model(config.system)
    (true,) = build.true_systems(config.system)
    score = build.make_score(config.calibration.score[0], nominal)
    index = next(i for i in range(10)
                 if score_problem(config, i).n_plans == config.calibration.plans_per_problem)

    name = config.calibration.score[0].name

    def calibration_score(cfg):
        return score_problem(cfg, index).envelopes["quadrotor"][name].max()

    problem = build.sample_problem(config, "calibration", index)
    planner = build.make_planner(config.planner, nominal)
    plans = collect_plans(planner, problem, config.seed, index, 2, config.calibration.attempts)
    per_draw = np.array([
        [score.score(nominal.rollout(problem.x_init, c),
                     true.dynamics.rollout(problem.x_init, c,
                                           task_rng(config.seed, "calibration", index,
                                                    "execute", 0, p, d)))
         for d in range(3)]
        for p, c in enumerate(plans)
    ])
    assert len(np.unique(per_draw.round(9))) == per_draw.size  # the draws differ
    assert calibration_score(config) == pytest.approx(per_draw.max())
    single = parse_config(quick_config(noise_draws_per_plan=1))
    assert calibration_score(single) == pytest.approx(per_draw[:, 0].max())


# ------------------------------------------------------------------ end to end
@pytest.mark.slow
def test_quick_quadrotor_experiment_and_solve_through_the_cli(tmp_path):
    data = quick_config()
    scores = data["calibration"]["score"]
    n_scores = len(scores) if isinstance(scores, list) else 1
    config = tmp_path / "quadrotor_tiny.yaml"
    config.write_text(yaml.safe_dump(data))
    runner = CliRunner()
    out = tmp_path / "run"
    result = runner.invoke(app, ["experiment", str(config), "--out", str(out), "--workers", "1",
                                 "--quiet"])
    assert result.exit_code == 0, result.output
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary.system.unique()) == ["quadrotor"]
    assert summary.beta.isna().all() and len(summary) == 2 * n_scores
    calibration = out / ("calibration_quadrotor_full-state.json" if n_scores > 1
                         else "calibration_quadrotor.json")
    assert (out / "figure.png").exists() and calibration.exists()

    report = tmp_path / "solve.json"
    result = runner.invoke(app, ["solve", str(config), "--seed", "0", "--alpha", "0.6",
                                 "--calibration", str(calibration),
                                 "--json", str(report), "--quiet"])
    assert result.exit_code == 0, result.output
    doc = json.loads(report.read_text())
    assert doc["system"] == "quadrotor" and doc["beta"] is None and doc["dt"] == 0.01
    assert len(doc["problem"]["x_init"]) == 6


def test_train_nominal_cli_writes_a_loadable_checkpoint(tmp_path):
    config = tmp_path / "train.yaml"
    config.write_text(yaml.safe_dump({
        "data": {"n_trajectories": 200, "steps_per_trajectory": 10},
        "network": {"hidden": [4]}, "training": {"epochs": 1},
    }))
    out = tmp_path / "net.pt"
    result = CliRunner().invoke(app, ["train-nominal", str(config), "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    assert "relative RMSE" in result.output
    assert MLPNetwork.load(out).sizes == [6, 4, 6]
    config.write_text(yaml.safe_dump({"training": {"epochz": 1}}))
    result = CliRunner().invoke(app, ["train-nominal", str(config), "--out", str(out)])
    assert result.exit_code == 2 and "training.epochz: unknown key" in result.output


# ------------------------------------------------------------------ RRT nearest neighbour
@pytest.mark.parametrize("time_weight", [0.0, 0.02])
def test_nearest_neighbour_searches_equal_the_brute_force_scan(time_weight):
    # Random trees in a workspace with a wrapped angle and duplicated nodes (exact ties), with
    # and without the metric's time term (time_weight per step² of a node's depth): the grid
    # search and the bounded linear scan must return the brute-force argmin with the lowest
    # index among ties; the linear scan also with the positions at other coordinates,
    # including a wrapped one (where it must not use its position bound).
    rng = np.random.default_rng(12)
    box = np.array([0.0, 0.0, 25.0, 12.0])
    weights = np.array([1.0, 1.0, 0.5, 0.01])
    wrap = np.array([False, False, True, False])
    for n_nodes in (1, 5, 3000):
        states = np.column_stack([rng.uniform(0, 25, n_nodes), rng.uniform(0, 12, n_nodes),
                                  rng.uniform(-4, 4, n_nodes), rng.uniform(-5, 5, n_nodes)])
        states[n_nodes // 2:] = states[: n_nodes - n_nodes // 2]  # ties
        depth = rng.integers(0, 300, n_nodes)
        depth[n_nodes // 2:] = depth[: n_nodes - n_nodes // 2]
        head = np.full(_rrt_kernel.GRID**2, -1)
        next_in_cell = np.full(n_nodes, -1)
        for k in range(n_nodes):
            cell = _rrt_kernel._cell(states[k, 0], states[k, 1], box)
            next_in_cell[k], head[cell] = head[cell], k
        for _ in range(200):
            sample = np.array([rng.uniform(0, 25), rng.uniform(0, 12), rng.uniform(-4, 4),
                               rng.uniform(-5, 5)])
            diff = np.abs(states - sample)
            diff[:, 2] = np.minimum(diff[:, 2] % (2 * np.pi), 2 * np.pi - diff[:, 2] % (2 * np.pi))
            expected = int(np.argmin(time_weight * depth.astype(float)**2 + diff**2 @ weights))
            got = _rrt_kernel._nearest_grid(states, depth, sample, weights, wrap, time_weight,
                                            0, 1, box, head, next_in_cell)
            assert got == expected
            for i, j in ((0, 1), (3, 1), (2, 0)):
                got = _rrt_kernel._nearest_linear(
                    states, depth, n_nodes, sample, weights, wrap, time_weight,
                    states[:, i].copy(), states[:, j].copy(), i, j, np.empty(n_nodes))
                assert got == expected


def test_rrt_plus_trajopt_plans_with_the_learned_model(shipped):
    from cct_drake.config import RRTConfig, RRTTrajoptConfig

    config = parse_config(quick_config())
    planner = build.make_planner(RRTTrajoptConfig(rrt=RRTConfig(max_iterations=75000)), shipped)
    problem = build.sample_problem(config, "test", 1)
    result = planner.plan(problem, np.random.default_rng(0))
    assert result.found
    assert problem.solved_by(shipped.rollout(problem.x_init, result.controls))
    assert shipped.controls_within_bounds(result.controls)
    assert result.info["optimizer_status"] == "solved"  # the optimizer ran on the MLP
