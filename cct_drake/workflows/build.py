"""From config sections to the package's objects, one function per section."""

from __future__ import annotations

from dataclasses import dataclass

from cct_drake.config import (
    DubinsSystemConfig,
    ExperimentConfig,
    PlannerConfig,
    ProblemsConfig,
    RRTConfig,
    ScoreConfig,
    SystemConfig,
)
from cct_drake.conformal import (
    FullStateScore,
    PositionScore,
    PowerProfile,
    TimeNormalizedScore,
    TrajectoryScore,
    fit_profile,
)
from cct_drake.dynamics import Dubins, DubinsParams, Dynamics
from cct_drake.planners import Planner, RRTOptions, RRTPlanner
from cct_drake.problems import PlanningProblem, ProblemDistribution, Workspace
from cct_drake.workflows.seeds import task_rng


@dataclass(frozen=True, eq=False)
class TrueSystem:
    """One true system of a case study, with the label its results carry."""

    label: str
    beta: float | None
    dynamics: Dynamics


def nominal_model(system: SystemConfig) -> Dynamics:
    """The nominal model ``f̂`` the planners use."""
    if isinstance(system, DubinsSystemConfig):
        return Dubins(DubinsParams(system.dt, system.speed, system.max_turn_rate, beta=0.0))
    raise TypeError(f"unsupported system config {type(system).__name__}")


def true_systems(system: SystemConfig) -> list[TrueSystem]:
    """The true systems ``f`` the plans are executed on (one per ``beta`` for Dubins)."""
    if isinstance(system, DubinsSystemConfig):
        return [
            TrueSystem(
                f"beta={beta:g}",
                beta,
                Dubins(DubinsParams(system.dt, system.speed, system.max_turn_rate, beta=beta)),
            )
            for beta in system.betas
        ]
    raise TypeError(f"unsupported system config {type(system).__name__}")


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
    """A planner on ``dynamics`` from its config section."""
    if isinstance(planner, RRTConfig):
        options = RRTOptions(planner.max_iterations, planner.goal_bias, tuple(planner.hold_steps))
        return RRTPlanner(dynamics, options)
    raise TypeError(f"unsupported planner config {type(planner).__name__}")


def deviation_score(spec: ScoreConfig, dynamics: Dynamics) -> TrajectoryScore:
    """The plain score whose per-step deviations ``spec`` measures (its norm)."""
    norm = spec.norm if spec.name == TimeNormalizedScore.name else spec.name
    if norm == PositionScore.name:
        return PositionScore(dynamics.position_indices)
    return FullStateScore()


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
    base = deviation_score(spec, dynamics)
    if spec.fitted != (fit_deviations is not None):
        raise ValueError(f"calibration.score {spec.name!r}: fit deviations are needed by a "
                         "fitted profile and only by it")
    if spec.name != TimeNormalizedScore.name:
        return base
    if spec.fitted:
        return TimeNormalizedScore(fit_profile(fit_deviations, fit_indices, spec.floor), base)
    return TimeNormalizedScore(PowerProfile(dynamics.dt, spec.power, spec.floor), base)


def sample_problem(config: ExperimentConfig, role: str, index: int) -> PlanningProblem:
    """Problem ``index`` of the calibration or test set of ``config``."""
    nominal = nominal_model(config.system)
    rng = task_rng(config.seed, role, index, "problem")
    return problem_distribution(config.problems).sample(
        rng, nominal.initial_state, nominal.position_indices
    )
