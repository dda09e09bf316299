"""Typed, strict experiment configs (YAML), validated with pydantic.

Each section maps one-to-one onto an object of the package (see
:mod:`cct_drake.workflows.build`). Unknown keys, wrong types and out-of-range values are errors
that name the offending key; :func:`load_config` turns them into a one-line
:class:`ConfigError`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator


class ConfigError(ValueError):
    """A config that cannot be used; the message is one line naming the key."""


class Section(BaseModel):
    """Base of every config section: unknown keys are errors, values are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)


Probability = Annotated[float, Field(gt=0.0, lt=1.0)]
PositiveFloat = Annotated[float, Field(gt=0.0)]
PositiveInt = Annotated[int, Field(ge=1)]


class DubinsSystemConfig(Section):
    """The Dubins car (paper Sec. V-A (i)); one true system per ``betas`` entry.

    Defaults: unit speed, ``dt = 0.1`` s and ``|u| <= 1`` rad/s. A 25-unit workspace is
    crossed in a few hundred steps, the turning radius (1 unit) is small next to the
    obstacles (radius 1-3), and the RRT holding controls 1-20 steps solves most sampled
    problems within the paper's 2,000 iterations.
    """

    name: Literal["dubins"]
    dt: PositiveFloat = 0.1
    speed: PositiveFloat = 1.0
    max_turn_rate: PositiveFloat = 1.0
    betas: list[Annotated[float, Field(ge=0.0, lt=1.0)]] = Field(min_length=1)


class QuadrotorDynamicsConfig(Section):
    """Parameters of the planar quadrotor (:class:`cct_drake.dynamics.QuadrotorParams`).

    Defaults are the paper's ``m``, ``g``, ``I`` and disturbance, and the bounds chosen in
    :mod:`cct_drake.dynamics.quadrotor` (``dt = 0.05`` s, ``|δT| <= 5``, ``|τ| <= 2``,
    ``|v| <= 5``, ``|ω| <= 5``, ``|θ| <= π/2``).
    """

    dt: PositiveFloat = 0.05
    mass: PositiveFloat = 1.0
    gravity: PositiveFloat = 9.8
    inertia: PositiveFloat = 0.25
    max_thrust_delta: PositiveFloat = 5.0
    max_torque: PositiveFloat = 2.0
    max_speed: PositiveFloat = 5.0
    max_angular_rate: PositiveFloat = 5.0
    max_tilt: Annotated[float, Field(gt=0.0, le=math.pi / 2)] = math.pi / 2
    noise_std: Annotated[float, Field(ge=0.0)] = 1.0
    noise_clip: Annotated[float, Field(ge=0.0)] = 3.0


class QuadrotorSystemConfig(QuadrotorDynamicsConfig):
    """The planar quadrotor case study (paper Sec. V-A (ii)): one stochastic true system.

    ``nominal_model`` is the planners' model: a checkpoint path written by
    ``cct-drake train-nominal`` (relative paths are taken from the working directory), the
    checkpoint shipped in ``cct_drake/data`` when omitted, or ``analytic`` for the noiseless
    equations themselves. Each calibration plan is executed ``noise_draws_per_plan`` times on
    the true system (Rem. stochastic-dynamics).
    """

    name: Literal["quadrotor"]
    nominal_model: str | None = None
    noise_draws_per_plan: PositiveInt = 1


SystemConfig = Annotated[
    DubinsSystemConfig | QuadrotorSystemConfig, Field(discriminator="name")
]


class ProblemsConfig(Section):
    """The distribution of planning problems (paper Sec. V-A)."""

    workspace: tuple[float, float, float, float] = (0.0, 0.0, 25.0, 25.0)
    n_obstacles: Annotated[int, Field(ge=0)] = 5
    obstacle_radius: tuple[PositiveFloat, PositiveFloat] = (1.0, 3.0)
    goal_radius: PositiveFloat = 5.0
    min_goal_distance: Annotated[float, Field(ge=0.0)] = 15.0
    horizon: PositiveInt = 500

    @field_validator("workspace")
    @classmethod
    def _ordered_box(cls, box):
        if not (box[2] > box[0] and box[3] > box[1]):
            raise ValueError("must be [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin")
        return box

    @field_validator("obstacle_radius")
    @classmethod
    def _ordered_radii(cls, radii):
        if radii[0] > radii[1]:
            raise ValueError("must be [min, max] with min <= max")
        return radii

    @model_validator(mode="after")
    def _goal_fits(self):
        width = self.workspace[2] - self.workspace[0]
        height = self.workspace[3] - self.workspace[1]
        if 2 * self.goal_radius > min(width, height):
            raise ValueError(
                f"goal_radius: a goal of radius {self.goal_radius} does not fit in a "
                f"{width:g} x {height:g} workspace"
            )
        if self.min_goal_distance >= math.hypot(width, height):
            raise ValueError(
                f"min_goal_distance: {self.min_goal_distance} is not below the workspace "
                f"diagonal {math.hypot(width, height):.4g}, so no goal can be placed"
            )
        return self


class RRTConfig(Section):
    """The kinodynamic RRT (:class:`cct_drake.planners.RRTOptions`)."""

    name: Literal["rrt"] = "rrt"
    max_iterations: PositiveInt = 2000
    goal_bias: Annotated[float, Field(ge=0.0, le=1.0)] = 0.05
    hold_steps: tuple[PositiveInt, PositiveInt] = (1, 20)

    @field_validator("hold_steps")
    @classmethod
    def _ordered_hold(cls, hold):
        if hold[0] > hold[1]:
            raise ValueError("must be [min, max] with min <= max")
        return hold


PlannerConfig = RRTConfig


class CalibrationConfig(Section):
    """How the calibration set is built (paper Sec. V-A, CP application)."""

    n_problems: PositiveInt = 100
    plans_per_problem: PositiveInt = 10
    max_attempts_per_problem: PositiveInt | None = None
    """Planner calls allowed per problem to collect the plans (default: 3 x plans)."""
    score: Literal["full-state"] = "full-state"

    @property
    def attempts(self) -> int:
        return self.max_attempts_per_problem or 3 * self.plans_per_problem


class EvaluationConfig(Section):
    """The test set and the risk levels (paper Sec. V-A, evaluation metrics)."""

    n_problems: PositiveInt = 100
    alphas: list[Probability] = Field(
        default_factory=lambda: [0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1], min_length=1
    )
    baseline: bool = True


class ExperimentConfig(Section):
    """A whole experiment: system, problems, planner, calibration, evaluation."""

    seed: Annotated[int, Field(ge=0)] = 0
    system: SystemConfig
    problems: ProblemsConfig = ProblemsConfig()
    planner: PlannerConfig = RRTConfig()
    calibration: CalibrationConfig = CalibrationConfig()
    evaluation: EvaluationConfig = EvaluationConfig()


class TrainDataConfig(Section):
    """Training data: trajectories of the noiseless dynamics under random held controls."""

    n_trajectories: PositiveInt = 20000
    steps_per_trajectory: PositiveInt = 40
    hold_steps: tuple[PositiveInt, PositiveInt] = (1, 20)
    validation_fraction: Probability = 0.2

    @field_validator("hold_steps")
    @classmethod
    def _ordered_hold(cls, hold):
        if hold[0] > hold[1]:
            raise ValueError("must be [min, max] with min <= max")
        return hold


class TrainNetworkConfig(Section):
    """The MLP ``h_φ``: hidden widths (tanh) and the state coordinates it sees."""

    hidden: list[PositiveInt] = Field(default_factory=lambda: [32, 32], min_length=1)
    state_inputs: list[Annotated[int, Field(ge=0)]] = Field(
        default_factory=lambda: [2, 3, 4, 5], min_length=1
    )


class TrainOptimizerConfig(Section):
    """Adam on the mean squared error of the standardised increments."""

    epochs: PositiveInt = 60
    batch_size: PositiveInt = 1024
    learning_rate: PositiveFloat = 3e-3
    final_learning_rate: PositiveFloat = 3e-5


class TrainConfig(Section):
    """``cct-drake train-nominal``: learn the quadrotor's nominal model from data."""

    seed: Annotated[int, Field(ge=0)] = 0
    system: QuadrotorDynamicsConfig = QuadrotorDynamicsConfig()
    data: TrainDataConfig = TrainDataConfig()
    network: TrainNetworkConfig = TrainNetworkConfig()
    training: TrainOptimizerConfig = TrainOptimizerConfig()


def _first_error(err: ValidationError) -> str:
    first = err.errors()[0]
    loc = ".".join(str(p) for p in first["loc"])
    msg = first["msg"].removeprefix("Value error, ")
    if first["type"] == "extra_forbidden":
        msg = "unknown key"
    return f"{loc}: {msg}" if loc else msg


def parse_config(data: dict, source: str = "config", model=ExperimentConfig):
    """Validate a config mapping as ``model``; raise :class:`ConfigError` in one line."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping at the top level")
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise ConfigError(f"{source}: {_first_error(err)}") from None


def load_config(path, model=ExperimentConfig):
    """Read and validate a YAML config file (an :class:`ExperimentConfig` by default)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as err:
        raise ConfigError(f"{path}: cannot read config ({err.strerror})") from None
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML ({str(err).splitlines()[0]})") from None
    return parse_config(data, str(path), model)
