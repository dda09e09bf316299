"""The calibration methods' shared step: plan on calibration problems, execute on the true
systems, and keep each problem's deviations.

For each of ``n_problems`` calibration problems, drawn independently of the test problems, the
planner is run on the *original* problem until it has returned ``plans_per_problem`` nominally
feasible plans (or ``max_attempts_per_problem`` calls were made). Each plan is executed on
every true system, under the config's tracking law (``execution``: open loop, the paper's, by
default; :mod:`cct_drake.controllers`), and the problem's score is the largest deviation over
its plans and time steps (paper eq. ``ideal-score`` approximated as in Rem.
``practical-score``). A stochastic true system executes each plan ``draws`` times, each with
its own noise stream, and the maximum runs over the draws too (Rem. ``stochastic-dynamics``). A
problem on which no plan was found is left out of the quantile or scores ``+inf``
(``calibration.unplanned``, see :mod:`cct_drake.conformal.calibration`); how many such problems
there were is recorded in the metadata. A deterministic planner (trajectory optimization from a
fixed seed) returns the same plan at every attempt, so it is asked once.

The paper's ``sup-over-plans`` method (:mod:`~cct_drake.workflows.calibration.sup_over_plans`)
takes its quantile of these scores; ``deployment-matched``
(:mod:`~cct_drake.workflows.calibration.matched`) starts its pilot from them.

The plans of a problem do not depend on the true system, so they are computed once and
executed on all of them; likewise every score of the config is computed from the same plans
and executions.

With a result store, each problem's scores are stored as they finish under the hash of the
config sections the calibration depends on, so an interrupted calibration resumes and a
finished one is reused (not recomputed) by any later run with the same sections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial

import numpy as np

import cct_drake
from cct_drake.config import ExperimentConfig, measured_scores
from cct_drake.controllers import execute
from cct_drake.planners import Planner
from cct_drake.problems import PlanningProblem
from cct_drake.scores import Score
from cct_drake.workflows import build
from cct_drake.workflows.batch.pool import run_tasks
from cct_drake.workflows.batch.seeds import task_rng
from cct_drake.workflows.batch.store import calibration_key
from cct_drake.workflows.systems import true_systems


def collect_plans(
    planner: Planner, problem: PlanningProblem, seed: int, index: int, n_plans: int,
    max_attempts: int,
) -> list[np.ndarray]:
    """Up to ``n_plans`` control sequences solving ``problem``, one planner seed per attempt
    (one attempt for a deterministic planner, whose every attempt gives the same plan)."""
    plans = []
    if planner.deterministic:
        n_plans = max_attempts = 1
    for attempt in range(max_attempts):
        result = planner.plan(problem, task_rng(seed, "calibration", index, "plan", attempt))
        if result.found:
            plans.append(result.controls)
            if len(plans) == n_plans:
                break
    return plans


@dataclass(frozen=True)
class ProblemScores:
    """Per-step deviations of one calibration problem on each true system, for each score.

    ``envelopes[label][score]`` is an array ``(H + 1,)``: the largest deviation at each step
    over the problem's plans (zero after they end), under the score's norm and divided by its
    state scale (:meth:`~cct_drake.conformal.Score.normalized_deviations`). A score of the
    problem is a function of it (:meth:`~cct_drake.conformal.Score.from_deviations`), so every
    score is computed from the same plans and executions. ``aborted``: a recorded execution
    of one of its plans ended early (:mod:`cct_drake.workflows.recorded`), so the problem
    scores ``+inf`` whatever its envelope.
    """

    index: int
    n_plans: int
    envelopes: dict[str, dict[str, np.ndarray]]
    aborted: bool = False

    def score(self, score: Score, label: str, key: str) -> float:
        """The problem's score under ``score`` on true system ``label``, from its envelope
        ``key``: ``+inf`` when it has no plan (counted only where ``calibration.unplanned``
        is ``infinite``; its callers leave it out otherwise) or when ``aborted`` (an
        execution cut short says nothing about how far the rest would have gone)."""
        if self.n_plans == 0 or self.aborted:
            return math.inf
        return score.from_deviations(self.envelopes[label][key])

    def to_json(self) -> dict:
        """JSON-ready form for the result store (floats round-trip exactly)."""
        envelopes = {label: {name: env.tolist() for name, env in scores.items()}
                     for label, scores in self.envelopes.items()}
        return {"index": self.index, "n_plans": self.n_plans, "envelopes": envelopes,
                "aborted": self.aborted}

    @classmethod
    def from_json(cls, data: dict) -> ProblemScores:
        """The inverse of :meth:`to_json` (a record stored before ``aborted`` was written
        reads as not aborted)."""
        envelopes = {label: {name: np.asarray(env, dtype=float) for name, env in scores.items()}
                     for label, scores in data["envelopes"].items()}
        return cls(data["index"], data["n_plans"], envelopes, data.get("aborted", False))


def calibration_plans(config: ExperimentConfig, index: int, planner: Planner
                      ) -> tuple[PlanningProblem, list[np.ndarray]]:
    """Calibration problem ``index`` of ``config`` and the plans ``planner`` returns for it
    (the planning step of :func:`score_problem`, shared with ``cct-drake export-plans``)."""
    problem = build.sample_problem(config, "calibration", index)
    cal = config.calibration
    return problem, collect_plans(planner, problem, config.seed, index, cal.plans_per_problem,
                                  cal.attempts)


def add_execution(envelope: dict[str, np.ndarray], measures: dict, nominal_states,
                  true_states) -> None:
    """Raise every score's envelope (in place) to one execution's deviations from its plan's
    nominal trajectory, step by step."""
    for name, measure in measures.items():
        dev = measure.normalized_deviations(nominal_states, true_states)
        part = envelope[name][..., : dev.shape[-1]]
        np.maximum(part, dev, out=part)


def envelope_measures(config: ExperimentConfig, nominal) -> dict:
    """What every problem's envelope collects, keyed by the envelope's name (one per score,
    one per ``auto`` candidate)."""
    return {key: build.deviation_score(spec, nominal)
            for key, spec in measured_scores(config.calibration.score).items()}


def score_problem(config: ExperimentConfig, index: int) -> ProblemScores:
    """Plan on calibration problem ``index`` and measure its deviations on every true system."""
    nominal = build.nominal_model(config.system)
    planner = build.make_planner(config.planner, nominal)
    measures = envelope_measures(config, nominal)
    problem, plans = calibration_plans(config, index, planner)
    law = build.tracking_law(config, nominal)
    # each plan's gains are computed once, before any execution, and serve every true system
    tracked = [law.track(controls, x_init=problem.x_init) for controls in plans]
    envelopes = {}
    for s, system in enumerate(true_systems(config.system)):
        env = {name: measure.empty_envelope(problem.horizon + 1)
               for name, measure in measures.items()}
        for p, plan in enumerate(tracked):
            for d in range(system.draws):
                rng = task_rng(config.seed, "calibration", index, "execute", s, p, d)
                true_states = execute(system.dynamics, plan, problem.x_init, rng)
                add_execution(env, measures, plan.nominal_states, true_states)
        envelopes[system.label] = env
    return ProblemScores(index, len(plans), envelopes)


def calibration_keys(config: ExperimentConfig) -> list[tuple[str, str]]:
    """``(true system label, score name)`` of every calibration a config makes."""
    return [(system.label, spec.name) for system in true_systems(config.system)
            for spec in config.calibration.score]


def score_problems(config: ExperimentConfig, indices, workers=None, progress=True, store=None,
                   executor=None) -> list[ProblemScores]:
    """:func:`score_problem` of every calibration problem in ``indices``, in order."""
    nominal = build.nominal_model(config.system)
    build.make_planner(config.planner, nominal)  # compile before the pool forks
    record = None
    if store is not None:
        record = store.phase("calibration", calibration_key(config), ProblemScores.to_json,
                             ProblemScores.from_json)
    return run_tasks(partial(score_problem, config), indices, workers, desc="calibration",
                     progress=progress, executor=executor, record=record)


def calibration_metadata(config: ExperimentConfig, system, nominal, n_plans: list[int],
                         n_quantile: int) -> dict:
    """Provenance of a calibration, with the count of problems that had no plan."""
    unplanned = int(sum(k == 0 for k in n_plans))
    return {
        "version": cct_drake.__version__,
        "label": system.label,
        "true_system": system.dynamics.describe(),
        "nominal_model": nominal.describe(),
        "seed": config.seed,
        "plans_per_problem": n_plans,
        "n_problems": len(n_plans),
        "problems_without_plans": unplanned,
        "unplanned": config.calibration.unplanned,
        "n_quantile_problems": n_quantile,
        "config": config.model_dump(mode="json"),
    }
