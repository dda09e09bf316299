"""Building a calibration set: plan on calibration problems, execute on the true systems.

For each of ``n_problems`` calibration problems, drawn independently of the test problems,
the planner is run on the *original* problem until it has returned ``plans_per_problem``
nominally feasible plans (or ``max_attempts_per_problem`` calls were made). Each plan is
executed on every true system and the problem's score is the largest deviation over its plans
and time steps (paper eq. ``ideal-score`` approximated as in Rem. ``practical-score``). A problem
on which no plan was found scores 0, the supremum over the (apparently) empty set of feasible
plans being no constraint; how many such problems there were is recorded in the metadata.

The plans of a problem do not depend on the true system, so they are computed once and
executed on all of them.

With a result store, each problem's scores are stored as they finish under the hash of the
config sections the calibration depends on, so an interrupted calibration resumes and a
finished one is reused (not recomputed) by any later run with the same sections.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import partial

import numpy as np

import cct_drake
from cct_drake.config import ExperimentConfig
from cct_drake.conformal import Calibration
from cct_drake.planners import Planner
from cct_drake.problems import PlanningProblem
from cct_drake.workflows import build
from cct_drake.workflows.executors import Executor
from cct_drake.workflows.pool import run_tasks
from cct_drake.workflows.seeds import task_rng
from cct_drake.workflows.store import ResultStore, calibration_key


def collect_plans(
    planner: Planner, problem: PlanningProblem, seed: int, index: int, n_plans: int,
    max_attempts: int,
) -> list[np.ndarray]:
    """Up to ``n_plans`` control sequences solving ``problem``, one planner seed per attempt."""
    plans = []
    for attempt in range(max_attempts):
        result = planner.plan(problem, task_rng(seed, "calibration", index, "plan", attempt))
        if result.found:
            plans.append(result.controls)
            if len(plans) == n_plans:
                break
    return plans


@dataclass(frozen=True)
class ProblemScores:
    """Scores of one calibration problem on each true system."""

    index: int
    n_plans: int
    scores: dict[str, float]


def score_problem(config: ExperimentConfig, index: int) -> ProblemScores:
    """Plan on calibration problem ``index`` and score it on every true system."""
    nominal = build.nominal_model(config.system)
    planner = build.make_planner(config.planner, nominal)
    score = build.make_score(config.calibration.score)
    problem = build.sample_problem(config, "calibration", index)
    cal = config.calibration
    plans = collect_plans(planner, problem, config.seed, index, cal.plans_per_problem,
                          cal.attempts)
    scores = {}
    for s, system in enumerate(build.true_systems(config.system)):
        worst = 0.0
        for p, controls in enumerate(plans):
            rng = task_rng(config.seed, "calibration", index, "execute", s, p)
            nominal_states = nominal.rollout(problem.x_init, controls)
            true_states = system.dynamics.rollout(problem.x_init, controls, rng)
            worst = max(worst, score.score(nominal_states, true_states))
        scores[system.label] = worst
    return ProblemScores(index, len(plans), scores)


def calibrate(
    config: ExperimentConfig, workers: int | None = None, progress: bool = True,
    store: ResultStore | None = None, executor: Executor | None = None,
) -> dict[str, Calibration]:
    """One :class:`Calibration` per true system of ``config``, keyed by the system's label.

    ``store`` keeps every calibration problem's scores as it finishes (and supplies those
    finished earlier); ``executor`` says where problems run (default: a local pool of
    ``workers`` processes).
    """
    nominal = build.nominal_model(config.system)
    build.make_planner(config.planner, nominal)  # compile before the pool forks
    record = None
    if store is not None:
        record = store.phase("calibration", calibration_key(config), asdict,
                             lambda d: ProblemScores(**d))
    results = run_tasks(
        partial(score_problem, config), range(config.calibration.n_problems), workers,
        desc="calibration", progress=progress, executor=executor, record=record,
    )
    n_plans = [r.n_plans for r in results]
    calibrations = {}
    for system in build.true_systems(config.system):
        calibrations[system.label] = Calibration(
            np.array([r.scores[system.label] for r in results]),
            system=nominal.name,
            score=build.make_score(config.calibration.score),
            metadata={
                "version": cct_drake.__version__,
                "label": system.label,
                "true_system": system.dynamics.describe(),
                "nominal_model": nominal.describe(),
                "seed": config.seed,
                "plans_per_problem": n_plans,
                "problems_without_plans": int(sum(n == 0 for n in n_plans)),
                "config": config.model_dump(mode="json"),
            },
        )
    return calibrations
