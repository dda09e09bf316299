"""Extending the package from outside it: a new dynamics model, a new planner and a new score,
each written here (the object and its config class) with its registration lines, and run from
a YAML config through calibration and the certificate (README, "Extending")."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, ClassVar

import numba as nb
import numpy as np
import pytest
from pydantic import Field

from cct_drake.bounds import STRICT, PositiveFloat
from cct_drake.config import ConfigError, Section, load_config
from cct_drake.conformal import conformal_quantile
from cct_drake.dynamics import CompiledStep, Dynamics
from cct_drake.planners import Planner, PlanResult, PlanStatus
from cct_drake.registry import PLANNERS, SYSTEMS, Kind, SystemKind
from cct_drake.workflows import build
from cct_drake.workflows.calibrate import calibrate
from cct_drake.workflows.experiment import run_experiment

# ------------------------------------------------------------------ a dynamics model


@nb.njit(cache=True)
def integrator_step(x, u, params, out):
    # params = [dt * gain]; written once: SingleIntegrator.step runs it on batches too
    out[0] = x[0] + params[0] * u[0]
    out[1] = x[1] + params[0] * u[1]


class SingleIntegrator(Dynamics):
    """``x⁺ = x + Δt g u``: a point moving at the commanded velocity, scaled by a gain ``g``
    (1 for the nominal model, below 1 for a slower true system)."""

    name = "single-integrator"
    state_dim = 2
    control_dim = 2

    def __init__(self, dt: float, max_speed: float, gain: float = 1.0):
        self.dt, self.max_speed, self.gain = dt, max_speed, gain
        self.control_lower = np.full(2, -max_speed)
        self.control_upper = np.full(2, max_speed)
        self.state_lower = np.full(2, -np.inf)
        self.state_upper = np.full(2, np.inf)

    def compiled_step(self) -> CompiledStep:
        return CompiledStep(integrator_step, np.array([self.dt * self.gain]))

    def step(self, states, controls, rng=None):
        return self.compiled_step().batch(states, controls)

    def describe(self) -> dict:
        return {"name": self.name, "dt": self.dt, "max_speed": self.max_speed,
                "gain": self.gain}


class IntegratorSystemConfig(Section):
    """The ``system`` section: the nominal integrator, one true system per ``gains`` entry."""

    name: ClassVar[str] = "single-integrator"
    dt: PositiveFloat = 0.1
    max_speed: PositiveFloat = 1.0
    gains: list[PositiveFloat] = Field(default_factory=lambda: [0.9])


def true_integrators(system: IntegratorSystemConfig) -> list[build.TrueSystem]:
    return [build.TrueSystem(f"gain={g:g}", None, SingleIntegrator(system.dt, system.max_speed, g))
            for g in system.gains]


SYSTEMS.register(SystemKind(IntegratorSystemConfig,
                            lambda s: SingleIntegrator(s.dt, s.max_speed), true_integrators))

# ------------------------------------------------------------------ a planner


@dataclass(frozen=True)
class StraightLineOptions:
    """The ``planner`` section: the fraction of the top speed to drive at."""

    __pydantic_config__: ClassVar = STRICT
    name: ClassVar[str] = "straight-line"
    speed_fraction: Annotated[float, Field(gt=0.0, le=1.0)] = 0.5


class StraightLinePlanner(Planner):
    """Drive straight to the goal's centre at constant speed; a plan only if it verifies."""

    name = "straight-line"
    deterministic = True

    def __init__(self, dynamics: Dynamics, options: StraightLineOptions):
        super().__init__(dynamics)
        self.options = options

    def plan(self, problem, rng) -> PlanResult:
        offset = np.asarray(problem.goal.center) - problem.x_init
        speed = self.options.speed_fraction * self.dynamics.max_speed
        steps = max(1, math.ceil(np.linalg.norm(offset) / (speed * self.dynamics.dt)))
        controls = np.repeat((offset / (steps * self.dynamics.dt))[None], steps, axis=0)
        states = self.verified(problem, controls) if steps <= problem.horizon else None
        status = PlanStatus.FAILED if states is None else PlanStatus.SOLVED
        return PlanResult(status, self.name, None if states is None else controls, states,
                          iterations=1)


PLANNERS.register(Kind(StraightLineOptions, lambda o, d: StraightLinePlanner(d, o)))

# ------------------------------------------------------------------ a score
# The taxicab score and its config section are tests/test_score_extension.py's (one file, its
# two registration lines); here it is read from a YAML config.
from test_score_extension import TaxicabScore  # noqa: E402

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
    cal.check_planner(planner)
    slower = StraightLinePlanner(planner.dynamics, StraightLineOptions(speed_fraction=0.25))
    with pytest.raises(ValueError, match=r"planner\.speed_fraction: 0\.5 in the calibration"):
        cal.check_planner(slower)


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
