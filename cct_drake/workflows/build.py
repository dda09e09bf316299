"""From config sections to the package's objects, one function per section.

Each kind is registered, with its config class and the function that builds it, in the
module that defines it (:mod:`cct_drake.registry`); :func:`nominal_model`,
:func:`make_planner` and :func:`make_score` look the section's kind up instead of testing its
class.
"""

from __future__ import annotations

from pathlib import Path

from cct_drake.config import (
    ExperimentConfig,
    PlannerConfig,
    ProblemsConfig,
    ScoreConfig,
    SystemConfig,
)
from cct_drake.controllers import TrackingLaw
from cct_drake.dynamics import Dynamics
from cct_drake.files import file_sha256
from cct_drake.planners import Planner
from cct_drake.problems import PlanningProblem, ProblemDistribution, Workspace
from cct_drake.registry import CONTROLLERS, PLANNERS, SYSTEMS
from cct_drake.scores import Measure, Score, score_class
from cct_drake.workflows.batch.seeds import task_rng
from cct_drake.workflows.systems import (  # noqa: F401 (TrueSystem, true_systems re-exported)
    TrueSystem,
    true_systems,
)


def nominal_model(system: SystemConfig) -> Dynamics:
    """The nominal model ``f̂`` the planners use (built by the system's registered kind)."""
    return SYSTEMS.get(system.name).build(system)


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
    built = PLANNERS.get(planner.name).build(dynamics, planner)
    built.warm_up()
    return built


def tracking_law(config: ExperimentConfig, nominal: Dynamics) -> TrackingLaw:
    """The law plans are executed under (the ``execution`` section, built by its registered
    controller on the nominal model)."""
    return CONTROLLERS.get(config.execution.name).build(config.execution, nominal)


def deviation_score(spec: ScoreConfig, dynamics: Dynamics
                    ) -> Measure:
    """What a problem's envelope collects for ``spec``, before a fitted time profile or capsule
    shape is applied to the envelopes (:func:`make_score`): the registered score's measure
    (:meth:`cct_drake.scores.Score.measure_for`)."""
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
    """The problem distribution's dump, its map named by the file's name and the SHA-256 of
    its bytes (and of an occupancy grid's image) when it reads one: an edited map at the same
    path must not pass for the one a calibration or a stored run was made on, and the same
    map reached by another path (a run directory's ``config.yaml`` names it from there) is the
    same map."""
    dump = problems.model_dump(mode="json")
    if problems.map is not None:
        from cct_drake.maps import is_occupancy_map

        dump["map"] = Path(problems.map).name
        dump["map_sha256"] = file_sha256(problems.map_file())
        if is_occupancy_map(problems.map_file()):
            from cct_drake.occupancy_grid import image_file

            dump["map_image_sha256"] = file_sha256(image_file(problems.map_file()))
    return dump


def sample_problem(config: ExperimentConfig, role: str, index: int) -> PlanningProblem:
    """Problem ``index`` of the calibration, test or selection set of ``config`` (``role``)."""
    nominal = nominal_model(config.system)
    rng = task_rng(config.seed, role, index, "problem")
    return problem_distribution(config.problems).sample(
        rng, nominal.initial_state, nominal.position_indices
    )

