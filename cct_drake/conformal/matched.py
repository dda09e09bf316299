"""Deployment-matched calibration: the radius measured on the plans that will be deployed.

The paper's method (:class:`~cct_drake.conformal.calibration.Calibration`) scores a
calibration problem by the largest deviation over a few plans of the *original* problem,
made by the calibration planner, and certifies any plan of the *tightened* problem. Deployed
plans differ from those (they avoid inflated obstacles, so they are longer; another planner
makes them differently), and the guarantee then leans on the slack of the max over plans.
This method scores exactly the kind of plan that is deployed.

The method, per true system, score and level ``α``
-------------------------------------------------
Split the i.i.d. calibration problems into ``A`` (the pilot split) and ``B``.

1. On ``A`` alone choose a *pilot* radius ``r_α``
   (:mod:`cct_drake.workflows.calibration.matched`: the paper's quantile on ``A``, refined
   by fixed-point rounds, widened by a margin).
2. On every problem ``M_i`` of ``B``, run the deployed planner on ``M_i`` tightened by the
   pilot tube; if it returns a plan, execute it on the true system and record its score
   ``S_i`` (one plan's deviation; the max over noise draws for a stochastic system).
3. ``q_α`` is the conformal quantile of the ``S_i`` of the problems whose plan was found.

At test time the problem is tightened by the pilot, planned with the same planner, and the
returned plan is certified with ``q_α`` (the ball condition with radius ``q_α``).

Why ``P(certified and task failed | plan returned) <= α``
----------------------------------------------------------
Fix ``A`` (so ``r_α`` is fixed). The problems of ``B`` and the test problem are i.i.d., and each
one's planner run uses its own independent seed, so the pairs ``(found_i, S_i)`` are i.i.d.
Conditioning i.i.d. pairs on the event that each member's own ``found`` holds keeps the selected
members i.i.d. (from the conditional law), whatever their number: given the set of found
problems of ``B`` and that the test plan is found, the scores of those problems and the test
score ``S`` are exchangeable. The split-conformal argument then gives ``P(S <= q_α | found) >= 1
- α`` (with ``pac_delta``, the PAC quantile: with probability at least ``1 - δ`` over ``B``,
``P(S <= q_α | found, B) >= 1 - α``). When ``S <= q_α`` the true trajectory lies in the tube of
radius ``q_α`` around the nominal one at every step; a certified plan's tube lies in the free
set and ends in the goal, so its task is completed. Hence ``P(certified, task failed | found) <=
P(S > q_α | found) <= α``. Tubes grow with ``q``, so when ``q_α <= r_α`` every returned plan (it
solves the pilot-tightened problem) is certified, and task completion over returned plans -- the
paper's metric -- is at least ``1 - α``. The same holds for any score whose tube grows with
``q`` (time-varying and displacement scores included), with a fitted shape fitted on ``A``.

What it does not promise: anything for a plan made by another planner, or on a problem
tightened by another radius, than the one calibrated (the plan is then not of the kind the
scores were measured on: :meth:`MatchedCalibration.certify` therefore needs the planner and
refuses another one); a per-problem guarantee; anything at a level that was not
calibrated (each level has its own pilot and scores). When ``q_α > r_α`` a returned plan may
fail its certificate; the bound on certified failures still holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cct_drake.conformal.base import BoundCalibration, decode_scores, encode_scores, pac_entry
from cct_drake.conformal.levels import ByLevel, level_key
from cct_drake.scores import FullStateScore, Score, score_from_dict


@dataclass(eq=False)
class MatchedLevel:
    """One level of a deployment-matched calibration.

    Attributes
    ----------
    alpha : float
    pilot : float
        The pilot radius ``r_α`` the problems are tightened by (in score units).
    scores : numpy.ndarray, shape (n,)
        Scores of the ``B`` problems whose pilot-tightened plan was found.
    problem_indices : numpy.ndarray of int, shape (n,)
        Those problems.
    n_unplanned : int
        ``B`` problems without a plan at this level (left out, see the module docstring).
    """

    alpha: float
    pilot: float
    scores: np.ndarray
    problem_indices: np.ndarray
    n_unplanned: int = 0

    def __post_init__(self):
        self.scores = np.asarray(self.scores, dtype=float).ravel()
        self.problem_indices = np.asarray(self.problem_indices, dtype=int).ravel()
        if self.scores.shape != self.problem_indices.shape:
            raise ValueError("a matched level needs one problem index per score")
        if np.any(~np.isfinite(self.scores)) or np.any(self.scores < 0):
            raise ValueError("matched scores must be finite and non-negative")
        if not (self.pilot >= 0):
            raise ValueError(f"the pilot radius must be >= 0 (or inf), got {self.pilot}")

    def to_dict(self) -> dict:
        return {"alpha": self.alpha, "pilot": encode_scores([self.pilot])[0],
                "scores": self.scores.tolist(), "problem_indices": self.problem_indices.tolist(),
                "n_unplanned": self.n_unplanned}

    @classmethod
    def from_dict(cls, data: dict) -> MatchedLevel:
        return cls(float(data["alpha"]), float(decode_scores([data["pilot"]])[0]),
                   data["scores"], data["problem_indices"], int(data.get("n_unplanned", 0)))


@dataclass(eq=False)
class MatchedCalibration(ByLevel, BoundCalibration):
    """A deployment-matched calibration: per level, a pilot radius and the matched scores.

    It answers what every calibration answers (:class:`~cct_drake.conformal.base.BoundCalibration`),
    level by level: :meth:`tighten` shrinks a problem by the *pilot* tube, :meth:`q` is the
    quantile ``q_α`` of the matched scores, and :meth:`certify` / :meth:`covered` use ``q_α``.
    Only the calibrated levels exist; any other ``alpha`` is an error.
    """

    levels: dict[float, MatchedLevel]
    system: str
    score: Score = field(default_factory=FullStateScore)
    metadata: dict = field(default_factory=dict)
    identity: dict = field(default_factory=dict)
    pac_delta: float | None = None
    """The PAC quantile's ``δ`` (:mod:`cct_drake.conformal.quantile`), or None (marginal)."""

    method = "deployment-matched"
    kind = method
    plans_of_its_planner = True  # certify needs the planner (see "does not promise" above)

    def __post_init__(self):
        self.levels = self._key_levels({lv.alpha: lv for lv in self.levels.values()})
        self._check_pac()
        used = np.concatenate([lv.problem_indices for lv in self.levels.values()])
        shared = np.intersect1d(used, self.score.fit_indices)
        if shared.size:
            raise ValueError(f"the {self.score.name} score was fitted on calibration problems "
                             f"{shared[:5].tolist()} whose matched scores give the quantile")

    def scores_at(self, alpha: float) -> np.ndarray:
        """The matched scores of level ``alpha``."""
        return self.level(alpha).scores

    def score_at(self, alpha: float) -> Score:
        return self.score

    def tightening_q(self, alpha: float) -> float:
        """The pilot radius ``r_α`` the problem is tightened by."""
        return self.level(alpha).pilot

    def infinite_cause(self, alpha: float) -> str:
        lv = self.level(alpha)
        return ("the pilot radius is infinite" if math.isinf(lv.pilot) else
                f"{lv.scores.size} matched scores need rank {self.rank(alpha)}")

    # ------------------------------------------------------------------ persistence
    def to_dict(self) -> dict:
        return {"method": self.method, "system": self.system, "score": self.score.to_dict(),
                "levels": [lv.to_dict() for lv in self.levels.values()],
                "identity": self.identity, "metadata": self.metadata,
                **pac_entry(self.pac_delta)}

    @classmethod
    def from_dict(cls, data: dict) -> MatchedCalibration:
        levels = [MatchedLevel.from_dict(lv) for lv in data["levels"]]
        return cls({level_key(lv.alpha): lv for lv in levels}, data["system"],
                   score_from_dict(data["score"]), data.get("metadata", {}),
                   data.get("identity", {}), data.get("pac_delta"))

    def __repr__(self) -> str:
        parts = ", ".join(f"1-α={1 - a:.2g}: pilot {lv.pilot:.3g}, q {self.q(a):.3g} "
                          f"(n={lv.scores.size})" for a, lv in sorted(self.levels.items()))
        return (f"MatchedCalibration(system={self.system!r}, label={self.label!r}, "
                f"score={self.score.name!r}; {parts})")
