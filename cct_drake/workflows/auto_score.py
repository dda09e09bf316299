"""The ``auto`` score: choose the nonconformity score from data, on the fit split only.

Which score leaves the most room depends on the mismatch: the displacement scores suit a
slowdown and swallow the goal under a turn-rate gain error, the time-normalized one is the
steadiest, the paper's full-state score erodes the start (``dubins_mismatches.yaml``). So
``auto`` chooses among :func:`~cct_drake.config.auto_candidates`, looking only at the fit
split ``F`` (the first ``fit_fraction`` of the calibration problems):

1. ``F`` is halved. On the first half each candidate's shape is fitted (a fitted profile or
   capsule; nothing for the others); on the second half its scores give a quantile ``q_c`` at
   the config's highest level ``1 - α``.
2. A candidate's *room* is the fraction of the second half's problems whose problem tightened
   by the candidate's tube at ``q_c`` is not empty by construction (the start is free and the
   goal non-empty: :meth:`~cct_drake.problems.PlanningProblem.infeasibility_reason`). The
   candidate with the most room is chosen (the first in the list on a tie: the paper's score).
3. The chosen score's shape is fitted on all of ``F`` and its quantile taken on the other
   problems, exactly as for that score alone.

Why the guarantee is unchanged: the choice and the shape are functions of ``F`` only. Given
``F``, the problems of the quantile split and a test problem are still i.i.d., so the scores
under the chosen (now fixed) score are exchangeable and the split-conformal argument gives
``P(R <= q_α | F) >= 1 - α`` for the chosen score's tube; averaging over ``F`` gives the
marginal guarantee, as for a fitted profile (:mod:`cct_drake.conformal.scores`). Choosing on
the quantile split itself would break this (the choice would favour the score that happened to
be small there).
"""

from __future__ import annotations

import numpy as np

from cct_drake.config import ExperimentConfig, ScoreConfig, auto_candidates
from cct_drake.conformal.quantile import conformal_quantile, conformal_rank
from cct_drake.dynamics import Dynamics
from cct_drake.workflows import build


def reference_alpha(alphas, n: int) -> float:
    """The level the candidates are compared at: the config's highest ``1 - α`` whose
    quantile is finite with ``n`` scores (the lowest level when none is)."""
    finite = [a for a in alphas if conformal_rank(n, a) <= n]
    return min(finite) if finite else max(alphas)


def choose_score(config: ExperimentConfig, results: list, label: str, spec: ScoreConfig,
                 nominal: Dynamics) -> tuple[str, dict]:
    """The chosen candidate's envelope key and what the choice saw.

    Parameters
    ----------
    results : list of ProblemScores
        Every calibration problem's envelopes, in index order (those of the candidates are
        under ``auto/NAME``).
    label : str
        The true system.
    spec : ScoreConfig
        The ``auto`` score (its ``fit_fraction`` and ``floor``).

    Returns
    -------
    key : str
    info : dict
        ``candidate_spec`` (the chosen :class:`ScoreConfig`), ``chosen``, ``room`` and
        ``q_fit`` per candidate, ``reference_alpha`` and the two halves of the fit split.
    """
    n_fit = spec.n_fit(len(results))
    half = max(1, n_fit // 2)
    shape_split = np.arange(half)
    judge_split = np.arange(half, n_fit) if n_fit > half else shape_split
    problems = {int(i): build.sample_problem(config, "calibration", int(i)) for i in judge_split}
    planned = [int(i) for i in judge_split if results[i].n_plans > 0]
    alpha = reference_alpha(config.evaluation.alphas, len(planned))
    rooms, quantiles = {}, {}
    for candidate in auto_candidates(spec):
        key = f"auto/{candidate.name}"
        envelopes = np.stack([r.envelopes[label][key] for r in results])
        score = build.make_score(candidate, nominal,
                                 envelopes[shape_split] if candidate.fitted else None,
                                 shape_split)
        q = conformal_quantile([score.from_deviations(envelopes[i]) for i in planned], alpha)
        quantiles[candidate.name] = q
        if not np.isfinite(q):
            rooms[candidate.name] = 0.0
            continue
        rooms[candidate.name] = float(np.mean([
            p.tightened(score.tube(q, p.horizon + 1)).infeasibility_reason() is None
            for p in problems.values()]))
    chosen = max(rooms, key=lambda name: (rooms[name], -list(rooms).index(name)))
    candidate = next(c for c in auto_candidates(spec) if c.name == chosen)
    return f"auto/{chosen}", {
        "candidate_spec": candidate, "chosen": chosen, "room": rooms,
        "q_fit": {k: (None if not np.isfinite(v) else v) for k, v in quantiles.items()},
        "reference_alpha": alpha, "shape_split": [0, half],
        "judge_split": [int(judge_split[0]), int(judge_split[-1]) + 1],
    }
