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
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
    model_serializer,
    model_validator,
)


class ConfigError(ValueError):
    """A config that cannot be used; the message is one line naming the key."""


class Section(BaseModel):
    """Base of every config section: unknown keys are errors, values are immutable.

    Numbers must be finite (YAML's ``.inf`` and ``.nan`` are refused) and a boolean is only
    a value of a boolean key: pydantic would otherwise read ``n_obstacles: true`` as 1.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _booleans_only_for_flags(cls, data):
        if not isinstance(data, dict):
            return data
        for key, value in data.items():
            field = cls.model_fields.get(key)
            if field is None or field.annotation in (bool, bool | None):
                continue
            if _holds_bool(value):
                raise ValueError(f"{key}: expected a number or text, got a boolean")
        return data


def _holds_bool(value) -> bool:
    """Whether ``value`` is a boolean or a list holding one (sections check their own)."""
    if isinstance(value, bool):
        return True
    return isinstance(value, list | tuple) and any(_holds_bool(v) for v in value)


Probability = Annotated[float, Field(gt=0.0, lt=1.0)]
PositiveFloat = Annotated[float, Field(gt=0.0)]
PositiveInt = Annotated[int, Field(ge=1)]


def _ordered(pair):
    if pair[0] > pair[1]:
        raise ValueError("must be [min, max] with min <= max")
    return pair


PositiveFloatRange = Annotated[tuple[PositiveFloat, PositiveFloat], AfterValidator(_ordered)]
PositiveIntRange = Annotated[tuple[PositiveInt, PositiveInt], AfterValidator(_ordered)]


class DubinsMismatchConfig(Section):
    """One true Dubins car with a mismatch of any kind (:class:`~cct_drake.dynamics.DubinsParams`).

    ``label`` names its rows in the result tables (default: its non-nominal parameters, e.g.
    ``gain=0.8``).
    """

    label: str | None = None
    beta: Annotated[float, Field(ge=0.0, lt=1.0)] = 0.0
    turn_gain: PositiveFloat = 1.0
    heading_drift: float = 0.0
    noise_std: Annotated[float, Field(ge=0.0)] = 0.0
    noise_clip: Annotated[float, Field(ge=0.0)] = 3.0

    def default_label(self) -> str:
        nominal = DubinsMismatchConfig()
        names = {"beta": "beta", "turn_gain": "gain", "heading_drift": "drift",
                 "noise_std": "noise", "noise_clip": "clip"}
        parts = [f"{short}={getattr(self, key):g}" for key, short in names.items()
                 if getattr(self, key) != getattr(nominal, key)]
        return "_".join(parts) or "nominal"


class DubinsSystemConfig(Section):
    """The Dubins car (paper Sec. V-A (i)); one true system per ``betas`` entry (the paper's
    slowdown), then one per ``true_systems`` entry (mismatches of other kinds).

    Defaults: unit speed, ``dt = 0.1`` s and ``|u| <= 1`` rad/s. A 25-unit workspace is
    crossed in a few hundred steps, the turning radius (1 unit) is small next to the
    obstacles (radius 1-3), and the RRT holding controls 1-20 steps solves most sampled
    problems within the paper's 2,000 iterations. A noisy true system executes each
    calibration plan ``noise_draws_per_plan`` times (Rem. stochastic-dynamics).
    """

    name: Literal["dubins"]
    dt: PositiveFloat = 0.1
    speed: PositiveFloat = 1.0
    max_turn_rate: PositiveFloat = 1.0
    betas: list[Annotated[float, Field(ge=0.0, lt=1.0)]] = Field(default_factory=list)
    true_systems: list[DubinsMismatchConfig] = Field(default_factory=list)
    noise_draws_per_plan: PositiveInt = 1

    @model_validator(mode="after")
    def _some_true_system(self):
        if not self.betas and not self.true_systems:
            raise ValueError("betas: give at least one true system (betas or true_systems)")
        labels = [f"beta={b:g}" for b in self.betas] + [
            t.label or t.default_label() for t in self.true_systems]
        if len(set(labels)) != len(labels):
            raise ValueError(f"true_systems: labels must be unique, got {labels}")
        return self


class QuadrotorDynamicsConfig(Section):
    """Parameters of the planar quadrotor (:class:`cct_drake.dynamics.QuadrotorParams`).

    Defaults are the paper's ``m``, ``g``, ``I`` and disturbance, and the bounds chosen in
    :mod:`cct_drake.dynamics.quadrotor` (``dt = 0.01`` s, ``|δT| <= 20``, ``|τ| <= 4``,
    ``|v| <= 20``, ``|ω| <= 8``, ``|θ| <= π/2``).
    """

    dt: PositiveFloat = 0.01
    mass: PositiveFloat = 1.0
    gravity: PositiveFloat = 9.8
    inertia: PositiveFloat = 0.25
    max_thrust_delta: PositiveFloat = 20.0
    max_torque: PositiveFloat = 4.0
    max_speed: PositiveFloat = 20.0
    max_angular_rate: PositiveFloat = 8.0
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
    obstacle_radius: PositiveFloatRange = (1.0, 3.0)
    goal_radius: PositiveFloat = 5.0
    min_goal_distance: Annotated[float, Field(ge=0.0)] = 15.0
    horizon: PositiveInt = 500

    @field_validator("workspace")
    @classmethod
    def _ordered_box(cls, box):
        if not (box[2] > box[0] and box[3] > box[1]):
            raise ValueError("must be [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin")
        return box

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
    hold_steps: PositiveIntRange = (1, 20)
    goal_check: Literal["motion-end", "every-step"] = "motion-end"


class TrajoptOptionsConfig(Section):
    """Options of the trajectory optimizer, key for key those of
    :class:`cct_drake.planners.TrajoptOptions` (see there for their meaning)."""

    solver: Literal["snopt", "ipopt"] = "snopt"
    hold_steps: PositiveInt = 10
    segments_per_constraint: PositiveInt = 4
    cost: Literal["control-effort", "path-length"] = "control-effort"
    eps: Annotated[float, Field(ge=0.0)] = 1e-3
    feasibility_tolerance: PositiveFloat = 1e-6
    optimality_tolerance: PositiveFloat = 1e-4
    max_iterations: PositiveInt = 15
    time_limit_s: PositiveFloat | None = None
    line_speed: PositiveFloat = 1.0
    active_distance: PositiveFloat = 3.0
    max_rounds: PositiveInt = 3
    feasibility_first: bool = True


class TrajoptConfig(TrajoptOptionsConfig):
    """Trajectory optimization from a straight-line seed, or from an RRT plan (``seed: rrt``,
    which is ``rrt+trajopt`` with the default RRT)."""

    name: Literal["trajopt"] = "trajopt"
    seed: Literal["straight-line", "rrt"] = "straight-line"


class RRTTrajoptConfig(Section):
    """The RRT's plan on the (tightened) problem, optimised by trajopt; RRT plan on failure."""

    name: Literal["rrt+trajopt"] = "rrt+trajopt"
    rrt: RRTConfig = RRTConfig()
    trajopt: TrajoptOptionsConfig = TrajoptOptionsConfig()


PlannerName = Literal["rrt", "trajopt", "rrt+trajopt"]


def _planner_name(value):
    # Configs written before there were several planners omit the name: they mean the RRT.
    if isinstance(value, dict):
        return value.get("name", "rrt")
    return getattr(value, "name", None)


PlannerConfig = Annotated[
    Annotated[RRTConfig, Tag("rrt")]
    | Annotated[TrajoptConfig, Tag("trajopt")]
    | Annotated[RRTTrajoptConfig, Tag("rrt+trajopt")],
    Discriminator(_planner_name),
]


class ScoreConfig(Section):
    """One nonconformity score (:mod:`cct_drake.conformal.scores`).

    ``full-state`` is the paper's; ``position`` takes the norm over the position only;
    ``time-normalized`` divides the deviation (``norm``) by a profile ``σ_t``: ``power``
    (``σ_t = max((t·Δt)^power, floor)``) or ``fitted`` on the first ``fit_fraction`` of the
    calibration problems, whose scores then do not enter the quantile;
    ``displacement-normalized`` divides it by ``floor + ||p̂_t - p̂_0||``, the nominal
    trajectory's distance from the start; ``displacement-capsule`` measures the position
    deviation against a capsule along that displacement, its shape fitted on the first
    ``fit_fraction`` of the calibration problems. ``auto`` chooses one of those five on the
    first ``fit_fraction`` of the calibration problems (:func:`auto_candidates`,
    :mod:`cct_drake.workflows.auto_score`) and takes the chosen one's quantile on the others.
    """

    name: Literal["full-state", "position", "time-normalized", "displacement-normalized",
                  "displacement-capsule", "auto"]
    norm: Literal["full-state", "position"] = "full-state"
    profile: Literal["power", "fitted"] = "fitted"
    power: PositiveFloat = 1.0
    fit_fraction: Probability = 0.3
    floor: PositiveFloat = 1e-3

    def _options(self) -> set[str]:
        if self.name == "time-normalized":
            return {"norm", "profile", "floor",
                    "power" if self.profile == "power" else "fit_fraction"}
        if self.name == "displacement-normalized":
            return {"norm", "floor"}
        if self.name in ("displacement-capsule", "auto"):
            return {"floor", "fit_fraction"}
        return set()

    @model_validator(mode="after")
    def _options_belong(self):
        foreign = self.model_fields_set - {"name"} - self._options()
        if foreign:
            key = sorted(foreign)[0]
            if self.name == "time-normalized":
                owner = f"the {'fitted' if key == 'fit_fraction' else 'power'} profile"
            else:
                owner = {"norm": "a time- or displacement-normalized score",
                         "floor": "a time- or displacement-normalized or capsule score",
                         "fit_fraction": "a fitted score (time-normalized, capsule or auto)"}.get(
                             key, "a time-normalized score")
            raise ValueError(f"{key}: only {owner} takes this option")
        return self

    @model_serializer(mode="wrap")
    def _dump_own_options(self, handler):
        # Dump only the options this score takes, so that a dumped config validates again.
        data = handler(self)
        return {k: v for k, v in data.items() if k == "name" or k in self._options()}

    @property
    def fitted(self) -> bool:
        """Whether the score has a profile or shape fitted on calibration problems."""
        return ((self.name == "time-normalized" and self.profile == "fitted")
                or self.name in ("displacement-capsule", "auto"))

    def n_fit(self, n_problems: int) -> int:
        """How many of ``n_problems`` calibration problems fit the profile (0 if none)."""
        return round(self.fit_fraction * n_problems) if self.fitted else 0


CALIBRATION_METHODS = ("sup-over-plans", "deployment-matched")
PILOT_OPTIONS = ("pilot_fraction", "pilot_iterations", "pilot_margin")


def auto_candidates(spec: ScoreConfig) -> list[ScoreConfig]:
    """The scores ``auto`` chooses from, in order of preference on a tie (the paper's first):
    full-state, position, and the position-normed time-normalized (fitted),
    displacement-normalized and displacement-capsule scores with ``spec``'s floor."""
    return [ScoreConfig(name="full-state"), ScoreConfig(name="position"),
            ScoreConfig(name="time-normalized", norm="position", floor=spec.floor),
            ScoreConfig(name="displacement-normalized", norm="position", floor=spec.floor),
            ScoreConfig(name="displacement-capsule", floor=spec.floor)]


def measured_scores(scores: list[ScoreConfig]) -> dict[str, ScoreConfig]:
    """The scores whose deviations a calibration problem records, by envelope key: each
    listed score under its name, an ``auto`` score's candidates under ``auto/NAME``."""
    out = {}
    for spec in scores:
        if spec.name == "auto":
            out.update({f"auto/{c.name}": c for c in auto_candidates(spec)})
        else:
            out[spec.name] = spec
    return out


class CalibrationConfig(Section):
    """How the calibration set is built (paper Sec. V-A, CP application).

    ``score`` is one score (a name, or a mapping for a time-normalized one's options) or a list
    of them; every score is measured on the same calibration plans and executions.

    ``method`` is the paper's ``sup-over-plans`` (a problem's score is the largest deviation
    over ``plans_per_problem`` plans of the original problem) or ``deployment-matched``
    (:mod:`cct_drake.workflows.matched`: a pilot radius per level from the first
    ``pilot_fraction`` of the problems, refined by ``pilot_iterations`` fixed-point rounds and
    widened by ``pilot_margin``; the quantile from one deployed plan per remaining problem,
    planned on the problem tightened by the pilot). ``unplanned`` says what a problem without
    a plan scores: ``skip`` (left out of the quantile) or ``infinite``.
    """

    n_problems: PositiveInt = 100
    plans_per_problem: PositiveInt = 10
    max_attempts_per_problem: PositiveInt | None = None
    """Planner calls allowed per problem to collect the plans (default: 3 x plans)."""
    score: list[ScoreConfig] = Field(
        default_factory=lambda: [ScoreConfig(name="full-state")], min_length=1
    )
    method: Literal["sup-over-plans", "deployment-matched"] = "sup-over-plans"
    unplanned: Literal["skip", "infinite"] = "skip"
    pilot_fraction: Probability = 0.4
    pilot_iterations: Annotated[int, Field(ge=0)] = 3
    pilot_margin: Annotated[float, Field(ge=0.0)] = 0.1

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
        if self.method == "deployment-matched" and any(s.name == "auto" for s in self.score):
            raise ValueError("score: auto chooses on the fit split of the sup-over-plans "
                             "method; the deployment-matched method does not take it yet")
        for spec in self.score:
            n_fit = spec.n_fit(self.n_problems)
            if spec.fitted and not 1 <= n_fit < self.n_problems:
                raise ValueError(
                    f"score: fit_fraction {spec.fit_fraction} of {self.n_problems} problems "
                    f"leaves {n_fit} to fit the profile and {self.n_problems - n_fit} for the "
                    "quantile; both need at least one"
                )
        return self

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
    """A whole experiment: system, problems, planner, calibration, evaluation."""

    seed: Annotated[int, Field(ge=0)] = 0
    system: SystemConfig
    problems: ProblemsConfig = ProblemsConfig()
    planner: PlannerConfig = RRTConfig()
    calibration: CalibrationConfig = CalibrationConfig()
    evaluation: EvaluationConfig = EvaluationConfig()
    planners: list[PlannerConfig] = Field(default_factory=list)
    """Planners compared by ``cct-drake compare`` and selectable by ``solve --planner``."""
    comparison: ComparisonConfig = ComparisonConfig()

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
        defaults = {"rrt": RRTConfig, "trajopt": TrajoptConfig, "rrt+trajopt": RRTTrajoptConfig}
        if name not in defaults:
            raise ConfigError(f"planner {name!r} is unknown; known: {sorted(defaults)}")
        return defaults[name]()

    def updated(self, changes: dict) -> ExperimentConfig:
        """A copy with ``changes`` merged in section by section, validated like a file.

        Example
        -------
        >>> cfg = parse_config({"system": {"name": "dubins", "betas": [0.1]}})
        >>> cfg.updated({"calibration": {"n_problems": 20}}).calibration.n_problems
        20
        """
        return parse_config(_deep_merge(self.model_dump(mode="json"), changes), "updated config")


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


def _key_path(loc: tuple, data) -> str:
    """The config keys of an error location, without the tags pydantic adds for unions.

    A tagged union (planners, systems) inserts the member's tag (``rrt``) into the location;
    it is dropped when the input at that point has no such key.
    """
    keys, node = [], data
    for part in loc:
        if isinstance(node, dict) and part not in node and isinstance(part, str) and keys:
            continue  # a union tag, not a key of the user's config
        keys.append(str(part))
        if isinstance(node, dict):
            node = node.get(part)
        elif isinstance(node, list) and isinstance(part, int) and part < len(node):
            node = node[part]
        else:
            node = None
    return ".".join(keys)


def _first_error(err: ValidationError, data) -> str:
    first = err.errors()[0]
    loc = _key_path(first["loc"], data)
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
        raise ConfigError(f"{source}: {_first_error(err, data)}") from None


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, except that a key given twice in one mapping is an error (PyYAML
    keeps the last value silently, so a pasted override would hide the original)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r} (line {key_node.start_mark.line + 1})",
                    key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                 _UniqueKeyLoader.construct_mapping)


def load_config(path, model=ExperimentConfig):
    """Read and validate a YAML config file (an :class:`ExperimentConfig` by default)."""
    path = Path(path)
    try:
        data = yaml.load(path.read_text(), Loader=_UniqueKeyLoader)
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a directory, not a config file") from None
    except OSError as err:
        raise ConfigError(f"{path}: cannot read config ({err.strerror})") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a text file") from None
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML ({_yaml_problem(err)})") from None
    return parse_config(data, str(path), model)


def _yaml_problem(err: yaml.YAMLError) -> str:
    """One line of a YAML error: its problem and where, without the quoted source."""
    problem = getattr(err, "problem", None)
    mark = getattr(err, "problem_mark", None)
    if problem is None:
        return str(err).splitlines()[0]
    return problem if mark is None or "line" in problem else f"{problem}, line {mark.line + 1}"
