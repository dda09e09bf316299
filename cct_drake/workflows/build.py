"""From config sections to the package's objects, one function per section.

The built-in systems, planners and scores are registered here (:mod:`cct_drake.registry`),
each with its config class and the function that builds it; :func:`nominal_model` and
:func:`make_planner` look the section's kind up instead of testing its class.
"""

from __future__ import annotations

import hashlib
import logging
from functools import lru_cache
from importlib import resources
from pathlib import Path

from cct_drake.config import (
    AutoScoreConfig,
    DisplacementCapsuleScoreConfig,
    DisplacementNormalizedScoreConfig,
    DubinsSystemConfig,
    ExperimentConfig,
    FullStateScoreConfig,
    PlannerConfig,
    PositionScoreConfig,
    ProblemsConfig,
    PythonTrueSystemConfig,
    QuadrotorDynamicsConfig,
    QuadrotorSystemConfig,
    RRTTrajoptConfig,
    ScoreConfig,
    SystemConfig,
    TimeNormalizedScoreConfig,
    TrajoptConfig,
)
from cct_drake.conformal import Score, score_class
from cct_drake.conformal.scores import Measure
from cct_drake.controllers import TrackingLaw
from cct_drake.dynamics import (
    DrakeQuadrotor,
    DrakeQuadrotorParams,
    Dubins,
    DubinsParams,
    Dynamics,
    LearnedModel,
    MLPNetwork,
    PlanarQuadrotor,
    QuadrotorParams,
)
from cct_drake.planners import Planner, RRTOptions, RRTPlanner
from cct_drake.planners import ompl as ompl_planners
from cct_drake.problems import PlanningProblem, ProblemDistribution, Workspace
from cct_drake.registry import CONTROLLERS, PLANNERS, SCORES, SYSTEMS, Kind, SystemKind
from cct_drake.workflows.seeds import task_rng
from cct_drake.workflows.systems import (  # noqa: F401 (TrueSystem, true_systems re-exported)
    TrueSystem,
    true_systems,
)

logger = logging.getLogger(__name__)


def nominal_model(system: SystemConfig) -> Dynamics:
    """The nominal model ``f̂`` the planners use (built by the system's registered kind)."""
    return SYSTEMS.get(system.name).build(system)


def _dubins_nominal(system: DubinsSystemConfig) -> Dubins:
    return Dubins(DubinsParams(system.dt, system.speed, system.max_turn_rate, beta=0.0))


def _dubins_true_systems(system: DubinsSystemConfig) -> list[TrueSystem]:
    """One slowed car per ``betas`` entry, then one per ``true_systems`` entry."""
    common = (system.dt, system.speed, system.max_turn_rate)
    slowed = [TrueSystem(f"beta={beta:g}", beta, Dubins(DubinsParams(*common, beta=beta)))
              for beta in system.betas]
    others = []
    for spec in system.true_systems:
        if isinstance(spec, PythonTrueSystemConfig):
            continue  # plugged in by workflows.systems.true_systems
        car = Dubins(DubinsParams(*common, beta=spec.beta, turn_gain=spec.turn_gain,
                                  heading_drift=spec.heading_drift, noise_std=spec.noise_std,
                                  noise_clip=spec.noise_clip))
        others.append(TrueSystem(spec.label or spec.default_label(), spec.beta, car,
                                 system.noise_draws_per_plan if car.stochastic else 1))
    return slowed + others


def _quadrotor_true_systems(system: QuadrotorSystemConfig) -> list[TrueSystem]:
    """The noisy quadrotor (paper Sec. V-A (ii)), or the ``true_systems`` listed: the
    equations or the vehicle simulated by Drake."""
    params = quadrotor_params(system, stochastic=True)
    own = [spec for spec in system.true_systems or ()  # python entries: plugged in later
           if not isinstance(spec, PythonTrueSystemConfig)]
    if not own:
        return [TrueSystem("quadrotor", None, PlanarQuadrotor(params),
                           system.noise_draws_per_plan)]
    systems = []
    for spec in own:
        true = PlanarQuadrotor(params)
        if spec.simulator == "drake":
            options = spec.model_dump(include=set(DrakeQuadrotorParams.__dataclass_fields__))
            true = DrakeQuadrotor(params, DrakeQuadrotorParams(**options))
        systems.append(TrueSystem(spec.label, None, true, system.noise_draws_per_plan))
    return systems


def _quadrotor_from_identity(params: dict) -> Dynamics:
    """The true quadrotor of a calibration's identity (the equations, or Drake's vehicle)."""
    params = dict(params)
    if params.pop("simulator", None) != "drake":
        return PlanarQuadrotor(QuadrotorParams(**params))
    drake = {k: params.pop(k) for k in DrakeQuadrotorParams.__dataclass_fields__ if k in params}
    return DrakeQuadrotor(QuadrotorParams(**params), DrakeQuadrotorParams(**drake))


def _quadrotor_nominal(system: QuadrotorSystemConfig) -> Dynamics:
    analytic = PlanarQuadrotor(quadrotor_params(system, stochastic=False))
    if system.nominal_model == "analytic":
        return analytic
    path = system.nominal_model or str(shipped_quadrotor_model(system))
    try:
        network = load_network(path)
    except OSError as err:
        raise ValueError(f"system.nominal_model: cannot read {path} ({err.strerror})") from None
    _check_trained_for(network, system)
    return LearnedModel(network, analytic, source=path, checkpoint_sha256=file_sha256(path))


SHIPPED_QUADROTOR_MODEL = Path(str(resources.files("cct_drake") / "data" / "quadrotor_mlp.pt"))
"""The learned quadrotor model for Δt = 0.01 s, trained by
``experiments/configs/train_quadrotor_nominal_dt0.01.yaml``."""

SHIPPED_QUADROTOR_MODELS = (
    SHIPPED_QUADROTOR_MODEL,
    SHIPPED_QUADROTOR_MODEL.with_name("quadrotor_mlp_dt0.001.pt"),
)
"""Every shipped learned quadrotor model; a config that names none gets the one trained for
its dynamics (:func:`shipped_quadrotor_model`). The Δt = 0.001 s model is trained by
``experiments/configs/train_quadrotor_nominal.yaml`` (the paper-faithful setting)."""


def shipped_quadrotor_model(system: QuadrotorDynamicsConfig) -> Path:
    """The shipped checkpoint trained for the dynamics of ``system``.

    Raises
    ------
    ValueError
        No shipped model was trained for them: one line naming, per checkpoint, the first
        field that differs (or why it cannot be read).
    """
    reasons = []
    for path in SHIPPED_QUADROTOR_MODELS:
        try:
            mismatch = _trained_mismatch(load_network(str(path), announce=False), system)
        except OSError as err:
            mismatch = f"cannot read it ({err.strerror})"
        if mismatch is None:
            return path
        reasons.append(f"{path.name}: {mismatch}")
    raise ValueError(f"no shipped nominal model fits ({'; '.join(reasons)}); set "
                     "system.nominal_model or train one with cct-drake train-nominal")


def quadrotor_params(system: QuadrotorDynamicsConfig, stochastic: bool) -> QuadrotorParams:
    """The dynamics parameters of a quadrotor config section."""
    fields = system.model_dump(include=set(QuadrotorDynamicsConfig.model_fields))
    return QuadrotorParams(**fields, stochastic=stochastic)


def _file_key(path: str) -> tuple:
    """A file's path with its modification time and size: a cache key that a rewritten file
    (a retrained checkpoint) does not match."""
    stat = Path(path).stat()
    return path, stat.st_mtime_ns, stat.st_size


def file_sha256(path: str) -> str:
    """SHA-256 of a file's bytes (a checkpoint's identity), read once per version of the file."""
    return _sha256(*_file_key(path))


@lru_cache(maxsize=8)
def _sha256(path: str, mtime_ns: int, size: int) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def load_network(path: str, announce: bool = True) -> MLPNetwork:
    """The network of a checkpoint, read once per process and version of the file (every task
    builds the model); ``announce`` logs its path once (the model a run plans with)."""
    key = _file_key(path)
    if announce:
        _announce(*key)
    return _load_network(*key)


@lru_cache(maxsize=8)
def _announce(path: str, mtime_ns: int, size: int) -> None:
    logger.info("loading the learned nominal model %s", path)


@lru_cache(maxsize=8)
def _load_network(path: str, mtime_ns: int, size: int) -> MLPNetwork:
    return MLPNetwork.load(path)


def _trained_mismatch(network: MLPNetwork, system: QuadrotorDynamicsConfig) -> str | None:
    """The first dynamics field the network was trained with another value of, or None.

    The noise does not enter the noiseless training data; everything else shapes it.
    """
    trained = network.metadata.get("system", {})
    for key in QuadrotorDynamicsConfig.model_fields:
        if key in ("noise_std", "noise_clip") or key not in trained:
            continue
        if abs(trained[key] - getattr(system, key)) > 1e-12:
            return f"system.{key} trained with {trained[key]:g}, the config has " \
                   f"{getattr(system, key):g}"
    return None


def _check_trained_for(network: MLPNetwork, system: QuadrotorDynamicsConfig) -> None:
    mismatch = _trained_mismatch(network, system)
    if mismatch is not None:
        raise ValueError(f"{mismatch}: the nominal model does not fit; retrain with "
                         "cct-drake train-nominal")


def dynamics_from_identity(identity: dict) -> Dynamics:
    """The true system a calibration's identity describes (``{"name": ..., **params}``), by
    its registered system's ``from_identity``."""
    params = {k: v for k, v in identity.items() if k != "name"}
    name = identity.get("name")
    if name not in SYSTEMS or SYSTEMS.get(name).from_identity is None:
        raise ValueError(f"unknown true system {name!r} in the calibration")
    try:
        return SYSTEMS.get(name).from_identity(params)
    except TypeError as err:
        raise ValueError(f"the calibration's true system has unknown parameters ({err})") from None


def problem_distribution(problems: ProblemsConfig) -> ProblemDistribution:
    if problems.map is not None or problems.obstacles or problems.n_polygons:
        from cct_drake.maps import map_distribution

        return map_distribution(problems)
    return ProblemDistribution(
        workspace=Workspace(*problems.workspace),
        n_obstacles=problems.n_obstacles,
        obstacle_radius=tuple(problems.obstacle_radius),
        goal_radius=problems.goal_radius,
        min_goal_distance=problems.min_goal_distance,
        horizon=problems.horizon,
    )


def make_planner(planner: PlannerConfig, dynamics: Dynamics) -> Planner:
    """A planner on ``dynamics`` from its config section (built by the planner's registered
    kind; Drake loads only for trajopt), warmed up (:meth:`Planner.warm_up`) so that its
    planning times leave out one-off costs."""
    built = PLANNERS.get(planner.name).build(planner, dynamics)
    built.warm_up()
    return built


def _rrt(options: RRTOptions, dynamics: Dynamics) -> RRTPlanner:
    return RRTPlanner(dynamics, options)


def _trajopt(config: TrajoptConfig, dynamics: Dynamics) -> Planner:
    """The optimizer from the straight line, or the ``rrt+trajopt`` the section is when its
    guess comes from an RRT (:meth:`TrajoptConfig.seeded`)."""
    from cct_drake.planners import TrajoptPlanner

    seeded = config.seeded()
    if seeded is not None:
        return _rrt_trajopt(seeded, dynamics)
    return TrajoptPlanner(dynamics, config.options())


def _ompl_planner(config: ompl_planners.OMPLOptions, dynamics: Dynamics) -> Planner:
    return ompl_planners.OMPLPlanner(config.name, dynamics, config)


def _rrt_trajopt(config: RRTTrajoptConfig, dynamics: Dynamics) -> Planner:
    from cct_drake.planners import SeededPlanner, TrajoptPlanner

    return SeededPlanner(_rrt(config.rrt, dynamics), TrajoptPlanner(dynamics, config.trajopt))


def tracking_law(config: ExperimentConfig, nominal: Dynamics) -> TrackingLaw:
    """The law plans are executed under (the ``execution`` section, built by its registered
    controller on the nominal model)."""
    return CONTROLLERS.get(config.execution.name).build(config.execution, nominal)


def deviation_score(spec: ScoreConfig, dynamics: Dynamics
                    ) -> Measure:
    """What a problem's envelope collects for ``spec``, before a fitted time profile or capsule
    shape is applied to the envelopes (:func:`make_score`): the registered score's measure
    (:meth:`cct_drake.conformal.scores.Score.measure_for`)."""
    return score_class(spec.name).measure_for(spec, dynamics)


def make_score(
    spec: ScoreConfig, dynamics: Dynamics, fit_deviations=None, fit_indices=()
) -> Score:
    """The score of ``spec``; a fitted profile is fitted on the given fit split.

    Parameters
    ----------
    spec : ScoreConfig
    dynamics : Dynamics
        The nominal model (its position coordinates and time step).
    fit_deviations : array_like, shape (k, H + 1), optional
        Per-step deviation envelopes (under :func:`deviation_score`) of the fit-split problems;
        required by a fitted profile and only by it.
    fit_indices : sequence of int, length k
        The calibration problems of ``fit_deviations``.
    """
    if spec.fitted != (fit_deviations is not None):
        raise ValueError(f"calibration.score {spec.name!r}: fit deviations are needed by a "
                         "fitted profile and only by it")
    return score_class(spec.name).from_spec(spec, dynamics, fit_deviations, fit_indices)


def problems_identity(problems) -> dict:
    """The problem distribution's dump, with the SHA-256 of its map file's bytes when it reads
    one: the config names a map by its path only, and an edited map at the same path must not
    pass for the one a calibration or a stored run was made on."""
    dump = problems.model_dump(mode="json")
    if problems.map is not None:
        dump["map_sha256"] = file_sha256(problems.map_file())
    return dump


def sample_problem(config: ExperimentConfig, role: str, index: int) -> PlanningProblem:
    """Problem ``index`` of the calibration, test or selection set of ``config`` (``role``)."""
    nominal = nominal_model(config.system)
    rng = task_rng(config.seed, role, index, "problem")
    return problem_distribution(config.problems).sample(
        rng, nominal.initial_state, nominal.position_indices
    )


SYSTEMS.register(SystemKind(DubinsSystemConfig, _dubins_nominal, _dubins_true_systems,
                            lambda params: Dubins(DubinsParams(**params))))
SYSTEMS.register(SystemKind(QuadrotorSystemConfig, _quadrotor_nominal, _quadrotor_true_systems,
                            _quadrotor_from_identity))
PLANNERS.register(Kind(RRTOptions, _rrt))
PLANNERS.register(Kind(TrajoptConfig, _trajopt))
PLANNERS.register(Kind(RRTTrajoptConfig, _rrt_trajopt))
for _ompl in ompl_planners.CONFIGS:
    PLANNERS.register(Kind(_ompl, _ompl_planner))
for _score in (FullStateScoreConfig, PositionScoreConfig, TimeNormalizedScoreConfig,
               DisplacementNormalizedScoreConfig, DisplacementCapsuleScoreConfig,
               AutoScoreConfig):
    SCORES.register(Kind(_score))
