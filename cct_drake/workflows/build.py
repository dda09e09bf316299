"""From config sections to the package's objects, one function per section."""

from __future__ import annotations

import hashlib
import logging
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from cct_drake.config import (
    DubinsSystemConfig,
    ExperimentConfig,
    PlannerConfig,
    ProblemsConfig,
    QuadrotorDynamicsConfig,
    QuadrotorSystemConfig,
    RRTConfig,
    RRTTrajoptConfig,
    ScoreConfig,
    SystemConfig,
    TrajoptConfig,
    TrajoptOptionsConfig,
)
from cct_drake.conformal import CapsuleComponents, TrajectoryScore, score_class
from cct_drake.dynamics import (
    Dubins,
    DubinsParams,
    Dynamics,
    LearnedModel,
    MLPNetwork,
    PlanarQuadrotor,
    QuadrotorParams,
)
from cct_drake.planners import Planner, RRTOptions, RRTPlanner
from cct_drake.problems import PlanningProblem, ProblemDistribution, Workspace
from cct_drake.workflows.seeds import task_rng
from cct_drake.workflows.systems import TrueSystem, true_systems  # noqa: F401 (re-exported)

if TYPE_CHECKING:  # Drake loads only when a trajopt planner is built
    from cct_drake.planners import TrajoptOptions

logger = logging.getLogger(__name__)


def nominal_model(system: SystemConfig) -> Dynamics:
    """The nominal model ``f̂`` the planners use."""
    if isinstance(system, DubinsSystemConfig):
        return Dubins(DubinsParams(system.dt, system.speed, system.max_turn_rate, beta=0.0))
    if isinstance(system, QuadrotorSystemConfig):
        analytic = PlanarQuadrotor(quadrotor_params(system, stochastic=False))
        if system.nominal_model == "analytic":
            return analytic
        path = system.nominal_model or str(SHIPPED_QUADROTOR_MODEL)
        try:
            network = load_network(path)
        except OSError as err:
            raise ValueError(f"system.nominal_model: cannot read {path} ({err.strerror})") from None
        _check_trained_for(network, system)
        return LearnedModel(network, analytic, source=path, checkpoint_sha256=file_sha256(path))
    raise TypeError(f"unsupported system config {type(system).__name__}")


SHIPPED_QUADROTOR_MODEL = Path(str(resources.files("cct_drake") / "data" / "quadrotor_mlp.pt"))
"""The learned quadrotor model trained by ``experiments/configs/train_quadrotor_nominal.yaml``."""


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


def load_network(path: str) -> MLPNetwork:
    """The network of a checkpoint, read once per process and version of the file (every task
    builds the model)."""
    return _load_network(*_file_key(path))


@lru_cache(maxsize=8)
def _load_network(path: str, mtime_ns: int, size: int) -> MLPNetwork:
    logger.info("loading the learned nominal model %s", path)
    return MLPNetwork.load(path)


def _check_trained_for(network: MLPNetwork, system: QuadrotorSystemConfig) -> None:
    # The noise does not enter the noiseless training data; everything else shapes it.
    trained = network.metadata.get("system", {})
    for key in QuadrotorDynamicsConfig.model_fields:
        if key in ("noise_std", "noise_clip") or key not in trained:
            continue
        if abs(trained[key] - getattr(system, key)) > 1e-12:
            raise ValueError(
                f"system.{key}: the nominal model was trained with {trained[key]:g}, "
                f"the config has {getattr(system, key):g}; retrain with cct-drake train-nominal"
            )


def dynamics_from_identity(identity: dict) -> Dynamics:
    """The true system a calibration's identity describes (``{"name": ..., **params}``)."""
    params = {k: v for k, v in identity.items() if k != "name"}
    kinds = {"dubins": (Dubins, DubinsParams), "quadrotor": (PlanarQuadrotor, QuadrotorParams)}
    if identity.get("name") not in kinds:
        raise ValueError(f"unknown true system {identity.get('name')!r} in the calibration")
    model, parameters = kinds[identity["name"]]
    try:
        return model(parameters(**params))
    except TypeError as err:
        raise ValueError(f"the calibration's true system has unknown parameters ({err})") from None


def problem_distribution(problems: ProblemsConfig) -> ProblemDistribution:
    return ProblemDistribution(
        workspace=Workspace(*problems.workspace),
        n_obstacles=problems.n_obstacles,
        obstacle_radius=tuple(problems.obstacle_radius),
        goal_radius=problems.goal_radius,
        min_goal_distance=problems.min_goal_distance,
        horizon=problems.horizon,
    )


def make_planner(planner: PlannerConfig, dynamics: Dynamics) -> Planner:
    """A planner on ``dynamics`` from its config section (Drake loads only for trajopt),
    warmed up (:meth:`Planner.warm_up`) so that its planning times leave out one-off costs."""
    if isinstance(planner, RRTConfig):
        options = RRTOptions(planner.max_iterations, planner.goal_bias, tuple(planner.hold_steps),
                             planner.goal_check)
        built = RRTPlanner(dynamics, options)
    else:
        from cct_drake.planners import SeededPlanner, TrajoptPlanner

        if isinstance(planner, TrajoptConfig):
            built = TrajoptPlanner(dynamics, trajopt_options(planner))
            if planner.seed == "rrt":
                built = SeededPlanner(make_planner(RRTConfig(), dynamics), built)
        elif isinstance(planner, RRTTrajoptConfig):
            built = SeededPlanner(make_planner(planner.rrt, dynamics),
                                  TrajoptPlanner(dynamics, trajopt_options(planner.trajopt)))
        else:
            raise TypeError(f"unsupported planner config {type(planner).__name__}")
    built.warm_up()
    return built


def trajopt_options(options: TrajoptOptionsConfig) -> TrajoptOptions:
    """:class:`TrajoptOptions` from the trajopt section (the keys are the same)."""
    from cct_drake.planners import TrajoptOptions

    keys = TrajoptOptionsConfig.model_fields
    return TrajoptOptions(**{k: getattr(options, k) for k in keys})


def deviation_score(spec: ScoreConfig, dynamics: Dynamics
                    ) -> TrajectoryScore | CapsuleComponents:
    """What a problem's envelope collects for ``spec``, before a fitted time profile or capsule
    shape is applied to the envelopes (:func:`make_score`): the registered score's measure
    (:meth:`cct_drake.conformal.scores.Score.measure_for`)."""
    return score_class(spec.name).measure_for(spec, dynamics)


def make_score(
    spec: ScoreConfig, dynamics: Dynamics, fit_deviations=None, fit_indices=()
) -> TrajectoryScore:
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


def calibration_identity(config: ExperimentConfig, system: TrueSystem, spec: ScoreConfig,
                         planners: list[PlannerConfig], nominal: Dynamics) -> dict:
    """What a calibration of ``config`` on ``system`` under ``spec`` depends on, made with the
    plans of ``planners`` (:attr:`cct_drake.conformal.Calibration.identity`)."""
    cal = config.calibration
    method = {"name": cal.method, "unplanned": cal.unplanned,
              "noise_draws_per_plan": system.draws}
    if cal.method == "sup-over-plans":
        method.update(plans_per_problem=cal.plans_per_problem,
                      max_attempts_per_problem=cal.attempts)
    else:
        method.update(pilot_fraction=cal.pilot_fraction, pilot_iterations=cal.pilot_iterations,
                      pilot_margin=cal.pilot_margin)
    return {
        "true_system": system.dynamics.identity(),
        "nominal_model": nominal.identity(),
        "problems": config.problems.model_dump(mode="json"),
        "planner": [p.model_dump(mode="json") for p in planners],
        "score": spec.model_dump(mode="json"),
        "method": method,
    }


def sample_problem(config: ExperimentConfig, role: str, index: int) -> PlanningProblem:
    """Problem ``index`` of the calibration or test set of ``config``."""
    nominal = nominal_model(config.system)
    rng = task_rng(config.seed, role, index, "problem")
    return problem_distribution(config.problems).sample(
        rng, nominal.initial_state, nominal.position_indices
    )
