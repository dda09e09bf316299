"""The experiment config and its plain sections (problems, calibration, evaluation,
comparison), and the training config of the learned model.

The sections chosen by ``name`` (system, planner, score) are defined with their kinds and
looked up in :mod:`cct_drake.registry` (:data:`SystemConfig`, :data:`ScoreSection`,
:data:`~cct_drake.config.planners.PlannerConfig`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal

from pydantic import (
    AfterValidator,
    Field,
    PrivateAttr,
    ValidationInfo,
    field_validator,
    model_serializer,
    model_validator,
)

from cct_drake.bounds import (
    NonNegativeFloat,
    NonNegativeInt,
    PositiveFloat,
    PositiveFloatRange,
    PositiveInt,
    PositiveIntRange,
    Probability,
)
from cct_drake.config.base import ConfigError, validate
from cct_drake.config.execution import ExecutionSection, default_execution, is_open_loop
from cct_drake.config.planners import PlannerConfig
from cct_drake.dynamics.quadrotor_system import QuadrotorDynamicsConfig
from cct_drake.planners.rrt import RRTOptions
from cct_drake.registry import PLANNERS, SCORES, SYSTEMS
from cct_drake.scores.auto import AutoScoreConfig
from cct_drake.scores.full_state import FullStateScoreConfig
from cct_drake.sections import Section, booleans_refused, registered

SystemConfig = registered(SYSTEMS)
"""A system section: the class registered under its ``name``."""

ScoreSection = registered(SCORES)
"""A score section: the class registered under its ``name``."""


def _registered_planner(name: str) -> str:
    if name not in PLANNERS:
        raise ValueError(f"unknown planner {name!r}; known: {PLANNERS.names()}")
    return name


PlannerName = Annotated[str, AfterValidator(_registered_planner)]
"""The name of a registered planner."""

MAX_PROBLEMS = 100_000
"""The most calibration or test problems a config may ask for: 1000 times the paper's 100,
days of planning on a workstation. Checked when the config is read, so that a typo
(``n_problems: 1e12``) is one line naming the bound rather than a MemoryError."""

ProblemCount = Annotated[int, Field(ge=1, le=MAX_PROBLEMS)]
"""A number of problems: at least 1, at most :data:`MAX_PROBLEMS`."""


class InlineObstacle(Section):
    """One obstacle of ``problems.obstacles``: ``{polygon: [[x, y], ...]}`` or
    ``{circle: [cx, cy, r]}``."""

    polygon: list[tuple[float, float]] | None = None
    circle: tuple[float, float, PositiveFloat] | None = None

    @model_validator(mode="after")
    def _one_shape(self):
        if (self.polygon is None) == (self.circle is None):
            raise ValueError("give exactly one of polygon: [[x, y], ...] or circle: [cx, cy, r]")
        return self


PROBLEM_EXTRAS = {"map_simplify_tolerance": None, "map": None, "obstacles": None,
                  "n_polygons": 0, "polygon_vertices": (3, 8), "polygon_radius": (1.0, 3.0)}
"""Keys beyond the paper's, with their defaults: dumped only when set, so that a circle
world's config dumps (and its calibrations' identities) as before."""


class ProblemsConfig(Section):
    """The distribution of planning problems (paper Sec. V-A).

    Beyond the paper's circle worlds (:mod:`cct_drake.maps`): ``map`` is a GeoJSON or WKT
    file or a ROS map_server YAML (a relative path is read from the config file's folder)
    giving the workspace, fixed obstacles and optionally a fixed goal;
    ``map_simplify_tolerance`` is an occupancy grid's simplification tolerance in world units
    (default one cell, :mod:`cct_drake.occupancy_grid`); ``obstacles`` lists fixed obstacles inline;
    ``n_polygons`` random star-shaped polygons of ``polygon_vertices`` vertices and size
    ``polygon_radius`` join the ``n_obstacles`` random circles in every problem.
    """

    workspace: tuple[float, float, float, float] = (0.0, 0.0, 25.0, 25.0)
    n_obstacles: NonNegativeInt = 5
    obstacle_radius: PositiveFloatRange = (1.0, 3.0)
    goal_radius: PositiveFloat = 5.0
    min_goal_distance: NonNegativeFloat = 15.0
    horizon: PositiveInt = 500
    # before map: the map's field check reads the grid with it
    map_simplify_tolerance: NonNegativeFloat | None = None
    map: str | None = None
    obstacles: list[InlineObstacle] | None = None
    n_polygons: NonNegativeInt = 0
    polygon_vertices: PositiveIntRange = (3, 8)
    polygon_radius: PositiveFloatRange = (1.0, 3.0)

    @field_validator("workspace")
    @classmethod
    def _ordered_box(cls, box):
        if not (box[2] > box[0] and box[3] > box[1]):
            raise ValueError("must be [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin")
        return box

    _config_dir: str | None = PrivateAttr(default=None)

    @field_validator("map")
    @classmethod
    def _readable_map(cls, path, info: ValidationInfo):
        from cct_drake.maps import load_map

        # a MapError is this key's one-line error
        load_map(_resolved(path, info.context), info.data.get("map_simplify_tolerance"))
        return path

    @model_validator(mode="after")
    def _goal_fits(self, info: ValidationInfo):
        # the dump keeps the path as written; the folder it is read from stays with the config
        folder = (info.context or {}).get("config_dir")
        object.__setattr__(self, "_config_dir",
                           None if folder is None else str(Path(folder).resolve()))
        if self.map_simplify_tolerance is not None and self.map is None:
            # (with a map that is not a grid, the map's own check refuses the tolerance)
            raise ValueError("map_simplify_tolerance: there is no map to simplify (it applies "
                             "to an occupancy-grid map, a map_server .yaml)")
        if self.map is not None:
            if "workspace" in self.model_fields_set:
                raise ValueError("workspace: the map gives the workspace; remove this key")
            self.world()  # inline obstacles inside the map's workspace
            return self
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
        if self.obstacles is not None:
            self.world()
        return self

    def world(self):
        """The fixed world (:class:`cct_drake.maps.World`): the map's or the box, with the
        inline obstacles added, checked."""
        from cct_drake.maps import World, check_world, inline_obstacles, load_map
        from cct_drake.shapes import Workspace

        base = (load_map(self.map_file(), self.map_simplify_tolerance) if self.map is not None
                else World(Workspace(*self.workspace), ()))
        inline = inline_obstacles([o.model_dump() for o in self.obstacles or []])
        if not inline:
            return base
        named = [(f"map obstacle {i}", o) for i, o in enumerate(base.obstacles)] + inline
        goal = None if base.goal is None else ("map goal", base.goal)
        return check_world(base.workspace, named, goal, "problems")

    def map_file(self) -> str | None:
        """The map's path, a relative one taken from the config file's folder."""
        return None if self.map is None else _resolved(self.map, self.context())

    def context(self) -> dict | None:
        """The validation context this section was read with (the config's folder)."""
        return None if self._config_dir is None else {"config_dir": self._config_dir}

    @model_serializer(mode="wrap")
    def _dump_set_extras(self, handler):
        data = handler(self)
        for key, default in PROBLEM_EXTRAS.items():
            if data.get(key) == default or data.get(key) == list(default or []):
                data.pop(key, None)
        if self.map is not None:  # the map's workspace, not the default box
            data.pop("workspace", None)
        return data


def _resolved(path: str, context: dict | None) -> str:
    """``path``, read from the context's ``config_dir`` when relative."""
    folder = (context or {}).get("config_dir")
    if folder is None or Path(path).is_absolute():
        return path
    return str(Path(folder) / path)


CALIBRATION_METHODS = ("sup-over-plans", "deployment-matched")
PILOT_OPTIONS = ("pilot_fraction", "pilot_iterations", "pilot_margin")

class CalibrationConfig(Section):
    """How the calibration set is built (paper Sec. V-A, CP application).

    ``score`` is one score (a name, or a mapping for a time-normalized one's options) or a list
    of them; every score is measured on the same calibration plans and executions.

    ``method`` is the paper's ``sup-over-plans`` (a problem's score is the largest deviation
    over ``plans_per_problem`` plans of the original problem) or ``deployment-matched``
    (:mod:`cct_drake.workflows.calibration.matched`: a pilot radius per level from the first
    ``pilot_fraction`` of the problems, refined by ``pilot_iterations`` fixed-point rounds and
    widened by ``pilot_margin``; the quantile from one deployed plan per remaining problem,
    planned on the problem tightened by the pilot). ``unplanned`` says what a problem without
    a plan scores: ``skip`` (left out of the quantile) or ``infinite``. ``pac_delta`` takes
    the PAC quantile instead of the paper's marginal one, for either method
    (:mod:`cct_drake.conformal.quantile`): with probability at least ``1 - pac_delta`` over
    the calibration set, the coverage given that set is at least ``1 - α``.
    """

    n_problems: ProblemCount = 100
    plans_per_problem: PositiveInt = 10
    max_attempts_per_problem: PositiveInt | None = None
    """Planner calls allowed per problem to collect the plans (default: 3 x plans)."""
    score: list[ScoreSection] = Field(
        default_factory=lambda: [FullStateScoreConfig()], min_length=1
    )
    method: Literal[CALIBRATION_METHODS] = "sup-over-plans"
    unplanned: Literal["skip", "infinite"] = "skip"
    pilot_fraction: Probability = 0.4
    pilot_iterations: NonNegativeInt = 3
    pilot_margin: NonNegativeFloat = 0.1
    pac_delta: Probability | None = None

    @model_validator(mode="after")
    def _pilot_options_belong(self):
        if self.method != "deployment-matched":
            foreign = sorted(self.model_fields_set & set(PILOT_OPTIONS))
            if foreign:
                raise ValueError(f"{foreign[0]}: only the deployment-matched method takes "
                                 "this option")
        elif not 1 <= round(self.pilot_fraction * self.n_problems) < self.n_problems:
            raise ValueError(f"pilot_fraction: {self.pilot_fraction} of {self.n_problems} "
                             "problems leaves no problem for the pilot or for the quantile")
        return self

    @model_serializer(mode="wrap")
    def _dump_own_options(self, handler):
        # The pilot options are dumped only for the method that takes them, so that a dumped
        # config validates again.
        data = handler(self)
        if self.method != "deployment-matched":
            for key in PILOT_OPTIONS:
                data.pop(key, None)
        if self.pac_delta is None:  # the paper's quantile: dumps and hashes as before
            data.pop("pac_delta", None)
        return data

    def n_pilot(self) -> int:
        """Problems of the pilot split (deployment-matched), the first of the calibration set."""
        return round(self.pilot_fraction * self.n_problems)

    @field_validator("score", mode="before")
    @classmethod
    def _one_or_many(cls, value):
        items = value if isinstance(value, list) else [value]
        return [{"name": v} if isinstance(v, str) else v for v in items]

    @model_validator(mode="after")
    def _scores_usable(self):
        names = [s.name for s in self.score]
        if len(set(names)) != len(names):
            raise ValueError(f"score: each score may appear once, got {names}")
        for spec in self.score:
            n_fit = spec.n_fit(self.n_problems)
            if spec.fitted and not 1 <= n_fit < self.n_problems:
                raise ValueError(
                    f"score: fit_fraction {spec.fit_fraction} of {self.n_problems} problems "
                    f"leaves {n_fit} to fit the profile and {self.n_problems - n_fit} for the "
                    "quantile; both need at least one"
                )
            if spec.name == AutoScoreConfig.name:
                self._check_auto_fit_split(spec)
        return self

    def _check_auto_fit_split(self, spec) -> None:
        """``auto`` halves its fit split (the pilot split with the deployment-matched method)
        to fit the candidates' shapes on one half and judge them on the other; a split of one
        problem would fit and judge on the same problem."""
        matched = self.method == "deployment-matched"
        n_fit = self.n_pilot() if matched else spec.n_fit(self.n_problems)
        if n_fit < 2:
            option, fraction = (("pilot_fraction", self.pilot_fraction) if matched
                                else ("fit_fraction", spec.fit_fraction))
            raise ValueError(f"score: auto's {option} {fraction} of {self.n_problems} problems "
                             f"leaves {n_fit} to choose the score on; it needs at least 2")

    @property
    def attempts(self) -> int:
        return self.max_attempts_per_problem or 3 * self.plans_per_problem


class EvaluationConfig(Section):
    """The test set and the risk levels (paper Sec. V-A, evaluation metrics)."""

    n_problems: ProblemCount = 100
    alphas: list[Probability] = Field(
        default_factory=lambda: [0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1], min_length=1
    )
    baseline: bool = True
    task_within_state_bounds: bool = False
    """The stricter reading of task completion: the true trajectory must also stay within the
    planner's state bounds (the quadrotor's speed and tilt limits). By default it need not:
    the task is the paper's (free at every step, in the goal at the end); the bounds
    constrain the nominal plan, not the task."""


class ComparisonConfig(Section):
    """How ``cct-drake compare`` calibrates (paper Rem. ``practical-score``).

    By default (``calibration_planners`` omitted) every compared planner is calibrated with
    its own plans (with the calibration section's method), so that each one's certificate
    covers the plans it deploys. ``calibration_planners`` instead names the planners whose
    plans form one calibration set shared by every compared planner: with several names, each
    problem's score is the largest over their plans (a mixed set; the paper approximates the
    sup over feasible plans with RRT plans). Each name takes its options as
    :meth:`ExperimentConfig.planner_named` finds them.
    """

    calibration_planners: list[PlannerName] | None = Field(default=None, min_length=1)


class ExperimentConfig(Section):
    """A whole experiment: system, problems, planner, calibration, evaluation, and the
    execution (open loop by default)."""

    seed: NonNegativeInt = 0
    system: SystemConfig
    problems: ProblemsConfig = ProblemsConfig()
    planner: PlannerConfig = RRTOptions()
    calibration: CalibrationConfig = CalibrationConfig()
    evaluation: EvaluationConfig = EvaluationConfig()
    planners: list[PlannerConfig] = Field(default_factory=list)
    """Planners compared by ``cct-drake compare`` and selectable by ``solve --planner``."""
    comparison: ComparisonConfig = ComparisonConfig()
    execution: ExecutionSection = Field(default_factory=default_execution)
    """The tracking law plans are executed under, in calibration and deployment alike
    (:mod:`cct_drake.config.execution`)."""

    @model_serializer(mode="wrap")
    def _dump_closed_loop_only(self, handler):
        # The paper's open-loop execution dumps and hashes as configs did before the section.
        data = handler(self)
        if is_open_loop(self.execution):
            data.pop("execution", None)
        return data

    @model_validator(mode="after")
    def _unique_planners(self):
        names = [p.name for p in self.planners]
        if len(set(names)) != len(names):
            raise ValueError(f"planners: names must be unique, got {names}")
        return self

    def planner_named(self, name: str):
        """The config of planner ``name``: from ``planners``, ``planner``, or the defaults."""
        for p in (*self.planners, self.planner):
            if p.name == name:
                return p
        try:
            return PLANNERS.get(name).config()
        except ValueError as err:
            raise ConfigError(str(err)) from None

    def updated(self, changes: dict) -> ExperimentConfig:
        """A copy with ``changes`` merged in section by section, validated like a file.

        Example
        -------
        >>> from cct_drake.config import parse_config
        >>> cfg = parse_config({"system": {"name": "dubins", "betas": [0.1]}})
        >>> cfg.updated({"calibration": {"n_problems": 20}}).calibration.n_problems
        20
        """
        return validate(_deep_merge(self.model_dump(mode="json"), changes), type(self),
                        "updated config", self.problems.context())


def _deep_merge(base: dict, changes: dict) -> dict:
    out = dict(base)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = value
    return out


class TrainDataConfig(Section):
    """Training data: trajectories of the noiseless dynamics under random held controls."""

    n_trajectories: PositiveInt = 20000
    steps_per_trajectory: PositiveInt = 40
    hold_steps: PositiveIntRange = (1, 20)
    validation_fraction: Probability = 0.2


class TrainNetworkConfig(Section):
    """The MLP ``h_φ``: hidden widths (tanh) and the state coordinates it sees."""

    hidden: list[PositiveInt] = Field(default_factory=lambda: [32, 32], min_length=1)
    state_inputs: list[NonNegativeInt] = Field(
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

    seed: NonNegativeInt = 0
    system: booleans_refused(QuadrotorDynamicsConfig) = QuadrotorDynamicsConfig()
    data: TrainDataConfig = TrainDataConfig()
    network: TrainNetworkConfig = TrainNetworkConfig()
    training: TrainOptimizerConfig = TrainOptimizerConfig()


