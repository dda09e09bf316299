"""The ``auto`` score: choose the nonconformity score per level from data, on the fit split.

Which score leaves the planner the most room depends on the mismatch and on the level: the
displacement scores suit a slowdown, and under a turn-rate gain error they solve the most
problems at ``1 - α = 0.5`` but swallow the goal at ``0.9``; the time-normalized score is the
steadiest; the paper's full-state score erodes the start (``dubins_mismatches.yaml``). So at
each level ``α`` of the config, ``auto`` chooses among :func:`~cct_drake.config.auto_candidates`,
looking only at the fit split ``F`` (the first ``fit_fraction`` of the calibration problems;
with the deployment-matched method, its pilot split,
:mod:`~cct_drake.workflows.calibration.matched`):

1. ``F`` is halved. On the first half each candidate's shape is fitted (a fitted profile or
   capsule; nothing for the others); on the second half its scores give a quantile ``q_c``
   at level ``α`` (their largest when they are too few for ``α``).
2. Each candidate's tube at ``q_c`` is judged on ``judge_problems`` *selection* problems:
   fresh draws from the problem distribution, made for the choice alone (their own random
   streams, apart from the calibration and test sets), so that the judgement is not left to
   the few problems of ``F``, whose chance make-up can favour any candidate. ``choose_by``
   says how: ``success`` is the fraction on which the config's
   planner returns a plan of the problem tightened by the tube that the tube certifies (one
   planner seed per problem, the same for every candidate and level, so that candidates are
   compared on the same draws); ``room`` is the fraction left non-empty by construction (the
   start is free and the goal non-empty:
   :meth:`~cct_drake.problems.PlanningProblem.infeasibility_reason`), which needs no
   planning. The best candidate is chosen, the first in the list on a tie (the paper's score
   first), so a candidate with an infinite ``q_c`` (too few scores in the second half for
   ``α``) is never preferred.
3. The chosen score's shape is fitted on all of ``F`` and its quantile taken on the other
   problems, exactly as for that score alone (with the deployment-matched method: its pilot
   and matched plans at that level); the levels are held by a
   :class:`~cct_drake.conformal.LevelwiseCalibration`.

With the deployment-matched method, a level carries that method's statement instead
(:mod:`cct_drake.conformal.matched`: for plans of its own planner on the pilot-tightened
problem), by the same argument with ``F`` the pilot split.

Why the guarantee is unchanged: at each level the choice and the shape are functions of ``F``
and of the selection problems only, both independent of the quantile split and of the test
problems. Given them, the problems of the quantile split and a test problem are still i.i.d., so
the scores under the chosen (now fixed) score are exchangeable and the split-conformal argument
gives ``P(R <= q_α | F) >= 1 - α`` for the chosen score's tube; averaging over ``F`` gives the
marginal guarantee, as for a fitted profile (:mod:`cct_drake.scores`). Choosing on
the quantile split itself would break this (the choice would favour the score that happened to
be small there). Each level's statement is for its own chosen score.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial

import numpy as np

from cct_drake.config import ExperimentConfig, ScoreConfig, auto_candidates, candidate_key
from cct_drake.conformal import certify
from cct_drake.conformal.quantile import conformal_quantile, conformal_rank, level_of_rank
from cct_drake.dynamics import Dynamics
from cct_drake.workflows import build
from cct_drake.workflows.batch.executors import Executor
from cct_drake.workflows.batch.pool import run_tasks
from cct_drake.workflows.batch.seeds import task_rng
from cct_drake.workflows.batch.store import ResultStore, calibration_task_key


@dataclass(frozen=True)
class LevelChoice:
    """What ``auto`` chose at one level, and what it saw.

    Attributes
    ----------
    alpha : float
    chosen : ScoreConfig
        The chosen candidate.
    merit : dict of str to float
        Per candidate, the fraction of selection problems its tube passes (``choose_by``).
    q_fit : dict of str to float or None
        Per candidate, its quantile on the second half of the fit split (None when infinite).
    """

    alpha: float
    chosen: ScoreConfig
    merit: dict[str, float]
    q_fit: dict[str, float | None]

    def to_dict(self) -> dict:
        return {"alpha": self.alpha, "chosen": self.chosen.name, "merit": self.merit,
                "q_fit": self.q_fit}


def choose_scores(config: ExperimentConfig, results: list, label: str, spec: ScoreConfig,
                  nominal: Dynamics, n_fit: int, n_quantile: int, workers: int | None = None,
                  progress: bool = True, store: ResultStore | None = None,
                  executor: Executor | None = None) -> tuple[list[LevelChoice], dict]:
    """The candidate chosen at each of the config's levels, and the splits the choice used.

    Parameters
    ----------
    results : list of ProblemScores
        The envelopes of the calibration problems ``0 .. n_fit - 1`` at least, in index
        order (those of the candidates are under ``auto/NAME``).
    label : str
        The true system.
    spec : ScoreConfig
        The ``auto`` score (its ``floor``, ``choose_by`` and ``judge_problems``).
    n_fit : int
        The fit split ``F``: the first ``n_fit`` problems (``fit_fraction`` of them for the
        paper's method, the pilot split for the deployment-matched one).
    n_quantile : int
        How many problems the final quantile is taken on (a number fixed by the config): with
        a PAC quantile (``calibration.pac_delta``) a candidate is judged at the coverage
        level that quantile's rank targets among them, not with the PAC rank among the few
        scores of ``F``, which would be far larger, or infinite.
    workers, progress, store, executor
        Where the selection problems are judged, and the result store that keeps them
        (:func:`~cct_drake.workflows.batch.pool.run_tasks`).

    Returns
    -------
    choices : list of LevelChoice
        One per level of ``config.evaluation.alphas``, in that order.
    splits : dict
        ``choose_by``, ``judge_problems`` and the two halves of the fit split,
        ``shape_split`` and ``fit_quantile_split`` (``[start, stop)``).
    """
    half = n_fit // 2  # n_fit >= 2 (the config's check): both halves hold a problem
    shape_split = np.arange(half)
    quantile_split = np.arange(half, n_fit)
    candidates = auto_candidates(spec)
    scores = _candidate_scores(results, label, candidates, nominal, shape_split,
                               quantile_split)
    q_fit = []  # per level, per candidate: its quantile on the fit split's second half
    for alpha in config.evaluation.alphas:
        judged_alpha = _judged_alpha(alpha, config.calibration.pac_delta, n_quantile)
        q_fit.append({c.name: _judged_quantile(scores[c.name][1], judged_alpha)
                      for c in candidates})
    tubes = [(scores[name][0], q) for level in q_fit for name, q in level.items()
             if math.isfinite(q)]
    passes = iter(_selection(config, spec.choose_by, spec.judge_problems, tubes, workers,
                             progress, store, executor).mean(axis=0))
    choices = [_choose(float(alpha), level, candidates, passes)
               for alpha, level in zip(config.evaluation.alphas, q_fit, strict=True)]
    return choices, {"choose_by": spec.choose_by, "judge_problems": spec.judge_problems,
                     "shape_split": [0, half],
                     "fit_quantile_split": [int(quantile_split[0]), int(quantile_split[-1]) + 1]}


def _candidate_scores(results: list, label: str, candidates: list[ScoreConfig],
                      nominal: Dynamics, shape_split: np.ndarray,
                      quantile_split: np.ndarray) -> dict[str, tuple]:
    """Per candidate, its score (a fitted shape fitted on ``shape_split``) and the scores of
    the planned problems of ``quantile_split`` under it (the module docstring, step 1; a
    problem with an aborted recorded execution scores ``+inf``)."""
    planned = [int(i) for i in quantile_split if results[i].n_plans > 0]
    scores = {}
    for candidate in candidates:
        key = candidate_key(candidate)
        envelopes = np.stack([r.envelopes[label][key] for r in results])
        score = build.make_score(candidate, nominal,
                                 envelopes[shape_split] if candidate.fitted else None,
                                 shape_split)
        scores[candidate.name] = (score, [results[i].score(score, label, key) for i in planned])
    return scores


def _choose(alpha: float, q_fit: dict[str, float], candidates: list[ScoreConfig],
            passes) -> LevelChoice:
    """The choice at one level from each candidate's quantile ``q_fit`` and, for each finite
    one in turn, the next of ``passes`` (its pass rate on the selection problems); ties go
    to the first candidate."""
    merit = {name: float(next(passes)) if math.isfinite(q) else 0.0 for name, q in q_fit.items()}
    best = max(merit.values())
    chosen = next(c for c in candidates if merit[c.name] == best)
    return LevelChoice(alpha, chosen, merit,
                       {k: q if math.isfinite(q) else None for k, q in q_fit.items()})


def _judged_quantile(judged: list, alpha: float | None) -> float:
    """A candidate's quantile at ``alpha`` on the fit split's second half (its ``judged``
    scores), or their largest when they are too few for ``alpha``: the highest level that
    half resolves, the same rank for every candidate, so that a high level (or a PAC one) is
    still judged rather than left to the tie rule. Infinite for a level that will not be
    certifiable (``alpha`` None) or without scores. Only the choice uses it; the radius is
    the quantile split's."""
    if alpha is None or not judged:
        return math.inf
    return conformal_quantile(judged, max(alpha, 1 / (len(judged) + 1)))


def _judged_alpha(alpha: float, delta: float | None, n_quantile: int) -> float | None:
    """The level a candidate's tube is judged at: ``alpha`` itself, or for a PAC quantile the
    marginal level of its rank among ``n_quantile`` scores (None when that rank exceeds
    ``n_quantile``: the level will not be certifiable whatever is chosen)."""
    if delta is None:
        return alpha
    k = conformal_rank(n_quantile, alpha, delta)
    return None if k > n_quantile else 1 - level_of_rank(k, n_quantile)


def _selection(config: ExperimentConfig, choose_by: str, n_problems: int, tubes: list,
               workers, progress, store, executor) -> np.ndarray:
    """Whether each tube ``(score, q)`` passes each selection problem (the module docstring,
    step 2), ``(n_problems, len(tubes))``: one task per problem on the pool, each kept in the
    result store as it finishes (under the tubes' hash), so an interrupted run resumes."""
    record = None
    if store is not None:
        key = calibration_task_key(config, choose_by=choose_by,
                                   tubes=[[score.to_dict(), q] for score, q in tubes])
        record = store.phase("selection", key)
    rows = run_tasks(partial(_judge_problem, config, choose_by, tubes), range(n_problems),
                     workers, desc="auto (selection)", progress=progress, executor=executor,
                     record=record)
    return np.array(rows, dtype=bool).reshape(n_problems, len(tubes))


def _judge_problem(config: ExperimentConfig, choose_by: str, tubes: list, index: int) -> list:
    """Whether each tube ``(score, q)`` passes selection problem ``index``: the problem it
    tightens is non-empty (``room``) and, for ``success``, the planner returns a plan of it
    that the tube certifies (the same planner seed for every tube)."""
    nominal = build.nominal_model(config.system)
    problem = build.sample_problem(config, "selection", index)
    planner = build.make_planner(config.planner, nominal) if choose_by == "success" else None
    passes = []
    for score, q in tubes:
        tightened = score.tightened(problem, q)
        feasible = tightened.infeasibility_reason() is None
        if not feasible or planner is None:
            passes.append(feasible)
            continue
        plan = planner.plan(tightened, task_rng(config.seed, "selection", index, "plan"))
        tube = score.tube(q, problem.horizon + 1)
        passes.append(bool(plan.found
                           and certify(plan.controls, problem, nominal, tube).certified))
    return passes
