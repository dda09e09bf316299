"""Extending the package from outside it: a new dynamics model, a new planner and a new score,
each one module of the example plug-in (tests/plugin_pkg, installed; docs/extending.md), run
from a YAML config through calibration and the certificate."""

from __future__ import annotations

import numpy as np
import pytest

# The model, planner and score are the example plug-in's (tests/plugin_pkg, one module each,
# found through the entry-point group cct_drake.plugins): nothing here registers them.
from installed_plugin import integrator, straight_line, taxicab

from cct_drake.config import ConfigError, load_config
from cct_drake.conformal import conformal_quantile
from cct_drake.planners import Planner
from cct_drake.workflows import build
from cct_drake.workflows.calibration import calibrate, planner_form
from cct_drake.workflows.experiment import run_experiment

SingleIntegrator = integrator.SingleIntegrator
StraightLineOptions, StraightLinePlanner = (straight_line.StraightLineOptions,
                                            straight_line.StraightLinePlanner)
TaxicabScore = taxicab.TaxicabScore

# ------------------------------------------------------------------ the tests

CONFIG = """
seed: 3
system: {name: single-integrator, dt: 0.1, max_speed: 2.0, gains: [0.9, 0.8]}
problems: {n_obstacles: 0, goal_radius: 4.0, horizon: 400}
planner: {name: straight-line, speed_fraction: 0.5}
calibration: {n_problems: 30, plans_per_problem: 1}
evaluation: {n_problems: 10, alphas: [0.5, 0.2], baseline: false}
"""


def _config(tmp_path, text=CONFIG):
    path = tmp_path / "integrator.yaml"
    path.write_text(text)
    return load_config(path)


def test_registered_sections_are_read_and_checked(tmp_path):
    config = _config(tmp_path)
    assert config.planner == StraightLineOptions(0.5) and config.system.gains == [0.9, 0.8]
    assert config.model_dump(mode="json")["planner"] == {"name": "straight-line",
                                                         "speed_fraction": 0.5}
    for bad, message in [("speed_fraction: 0.5", "speed_fraction: 1.5"),
                         ("gains: [0.9, 0.8]", "gains: [0.9, -1]"),
                         ("speed_fraction: 0.5", "hold_steps: [1, 2]")]:
        with pytest.raises(ConfigError) as err:
            _config(tmp_path, CONFIG.replace(bad, message))
        key = message.split(":")[0]
        assert f".{key}" in str(err.value) and "\n" not in str(err.value)
    # an option of other planners names them
    assert "planner.hold_steps: only a" in str(err.value)
    assert "rrt or trajopt planner takes this option" in str(err.value)


def test_calibration_of_a_registered_model_and_planner_is_the_known_one(tmp_path):
    """Straight to the centre, a true integrator of gain g ends (1 - g) d short of it, and the
    deviation grows linearly: each problem's score is (1 - g) d, d the start-goal distance."""
    config = _config(tmp_path)
    calibrations = calibrate(config, workers=1, progress=False)
    assert sorted(calibrations) == ["gain=0.8", "gain=0.9"]
    distances = np.array([
        np.linalg.norm(np.subtract(p.goal.center, p.x_init))
        for p in (build.sample_problem(config, "calibration", i) for i in range(30))])
    for gain, cal in ((0.9, calibrations["gain=0.9"]), (0.8, calibrations["gain=0.8"])):
        np.testing.assert_allclose(cal.scores, (1 - gain) * distances[cal.problem_indices],
                                   rtol=1e-9)
        assert cal.q(0.2) == pytest.approx(conformal_quantile((1 - gain) * distances, 0.2),
                                           rel=1e-9)

    cal = calibrations["gain=0.9"]
    nominal = build.nominal_model(config.system)
    planner = build.make_planner(config.planner, nominal)
    found = certified = 0
    for index in range(10):
        problem = build.sample_problem(config, "test", index)
        plan = planner.plan(cal.tighten(problem, 0.2), np.random.default_rng(index))
        if plan.found:
            found += 1
            certificate = cal.certify(plan.controls, problem, nominal, 0.2)
            certified += certificate.certified
            # the tube holds the true path exactly when the problem scores at most q
            true = SingleIntegrator(0.1, 2.0, 0.9).rollout(problem.x_init, plan.controls)
            deviation = np.max(np.linalg.norm(true - plan.nominal_states, axis=1))
            assert cal.covered(plan.nominal_states, true, 0.2) == (deviation <= cal.q(0.2))
    # a plan that solves the tightened problem is certified on the original one (no
    # obstacles, so only walls and the goal, which both sides see through the same tube)
    assert certified == found >= 2


def test_a_registered_planner_is_checked_against_a_calibration_of_its_own(tmp_path):
    """The plug-in planner defines no ``describe()``: the base class's (its name and options
    dataclass) makes it comparable with the calibration's record of its section."""
    config = _config(tmp_path)
    cal = calibrate(config, workers=1, progress=False)["gain=0.9"]
    planner = build.make_planner(config.planner, build.nominal_model(config.system))
    assert planner.describe() == {"name": "straight-line", "speed_fraction": 0.5}
    cal.check_planner(planner_form(planner))
    slower = StraightLinePlanner(planner.dynamics, StraightLineOptions(speed_fraction=0.25))
    with pytest.raises(ValueError, match=r"planner\.speed_fraction: 0\.5 in the calibration"):
        cal.check_planner(planner_form(slower))


def test_a_planner_without_options_must_describe_itself():
    class Bare(Planner):
        name = "bare"

        def plan(self, problem, rng):
            raise AssertionError("not called")

    with pytest.raises(TypeError, match="planner 'bare': it has no options dataclass"):
        Bare(None).identity()


def test_run_experiment_with_a_registered_model_and_planner(tmp_path):
    result = run_experiment(_config(tmp_path), workers=1, progress=False)
    summary = result.summary
    assert sorted(set(summary["true_system"])) == ["gain=0.8", "gain=0.9"]
    assert len(summary) == 4 and set(result.results["planner"]) == {"straight-line"}
    assert (summary["n_problems"] == 10).all()


def test_a_registered_score_calibrates_to_its_known_value(tmp_path):
    """Straight to the centre along direction φ, the deviation is (1 - g) d (cos φ, sin φ) at
    the end: the taxicab score is (1 - g) d (|cos φ| + |sin φ|)."""
    config = _config(tmp_path, CONFIG.replace("plans_per_problem: 1",
                                              "plans_per_problem: 1, score: test-taxicab"))
    cal = calibrate(config, workers=1, progress=False)["gain=0.9"]
    assert type(cal.score) is TaxicabScore
    offsets = np.array([
        np.subtract(p.goal.center, p.x_init[:2])
        for p in (build.sample_problem(config, "calibration", i) for i in range(30))])
    expected = 0.1 * np.sum(np.abs(offsets), axis=1)
    np.testing.assert_allclose(cal.scores, expected[cal.problem_indices], rtol=1e-9)
    with pytest.raises(ConfigError, match="power: only a time-normalized score takes"):
        _config(tmp_path, CONFIG.replace("plans_per_problem: 1", "plans_per_problem: 1, "
                                         "score: {name: test-taxicab, power: 2}"))


@pytest.mark.slow
def test_the_rrt_plans_on_a_registered_model_through_its_compiled_step(tmp_path):
    config = _config(tmp_path, CONFIG.replace("name: straight-line, speed_fraction: 0.5",
                                              "name: rrt, max_iterations: 3000"))
    nominal = build.nominal_model(config.system)
    planner = build.make_planner(config.planner, nominal)
    problem = build.sample_problem(config, "test", 3)
    plan = planner.plan(problem, np.random.default_rng(0))
    assert plan.found and problem.solved_by(nominal.rollout(problem.x_init, plan.controls))
