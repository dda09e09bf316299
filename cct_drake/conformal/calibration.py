"""Conformal calibration: scores in, tube radii and certificates out.

The guarantee
-------------
Let ``R_1, ..., R_n`` be the scores of ``n`` calibration problems drawn i.i.d. from the problem
distribution, and ``R`` the score of a fresh test problem computed the same way (the largest
deviation, under the chosen :class:`~cct_drake.scores.Score`, between the nominal and
true trajectories of nominally feasible plans of that problem). Because the scores are
exchangeable, ``q_α = conformal_quantile(R_1..R_n, α)`` satisfies ``P(R <= q_α) >= 1 - α``, the
probability taken jointly over the calibration and the test problem (paper eq.
``tube-guarantee``); with ``pac_delta`` the quantile is the PAC one instead
(:mod:`cct_drake.conformal.quantile`): with probability at least ``1 - δ`` over the calibration
set, the coverage given that set is at least ``1 - α``. For the paper's full-state score this
is: with probability at least ``1 - α`` every nominally feasible plan's true trajectory stays
within ``q_α`` of its nominal one at every step. Hence a plan whose nominal tube of radius
``q_α`` lies in the free set and ends in the goal set
(:func:`~cct_drake.conformal.certificate.certify`) completes the task on the true system with
probability at least ``1 - α`` (Props. ``cp-certification`` and ``planner-certification``). The
guarantee is marginal over problems, not per problem, and it covers the plans that the
calibration's sup approximates (Rem. ``practical-score``).

For a score with a per-step profile (:class:`~cct_drake.scores.TimeNormalizedScore`)
the tube is ``r_t = q_α·σ_t`` and the same holds with ``q_α`` replaced by ``r_t`` at step
``t``, provided ``σ`` was fixed independently of the ``n`` problems above (see
:mod:`cct_drake.scores`); a calibration therefore records which calibration problems
its scores come from (``problem_indices``) and refuses a score fitted on any of them. A
displacement-normalized score's tube ``r_t = q_α·(floor + ||p̂_t - p_init||)`` depends on the
plan's own nominal trajectory, and the certificate checks it there.

Closed-loop execution
---------------------
Nothing above asks the plan to be executed open loop. With a tracking law (the config's
``execution`` section, :mod:`cct_drake.controllers`) a plan ``(ū, x̂)``, ``x̂`` the nominal
model's rollout of ``ū``, is executed as ``u_t = sat(ū_t + K_t (x_t - x̂_t))``, the gains
``K_t`` computed from the nominal model along ``x̂`` alone. The law is fixed before
calibration (it is part of the config, and a function of the nominal model and the plan
only), so the map from a plan to its true trajectory is again one fixed, unknown map — the
true system composed with the law — and the calibration problems' and a test problem's scores,
computed the same way under that same map, are exchangeable as before. The guarantee then
reads with "executed under the law" for "executed": with probability at least ``1 - α``
(jointly over the calibration and the test problem; with ``pac_delta`` as stated above) the
*closed-loop* true trajectory stays within the tube around ``x̂``, and a certified plan
completes its task when tracked by that law. The tube is around the same nominal trajectory
``x̂`` as open loop; the feedback only makes the deviations, and so ``q_α``, smaller.

It does not cover a law other than the one the calibration's plans were executed under: other
weights, another controller, open loop after a closed-loop calibration or the reverse, or a
law retuned after looking at the calibration or test problems (it is then no longer fixed
independently of them). A calibration records its law (``identity["execution"]``, absent for
open loop) and :meth:`Calibration.check` refuses one made under another law in one line.

What a calibration is bound to
------------------------------
A radius is only valid for what it was measured on. A calibration therefore records its
*identity* (:attr:`Calibration.identity`): the true system (name and every parameter), the
nominal model (for a learned model, a hash of the checkpoint's bytes), the problem
distribution, the planner and options that made the calibration plans, the score with its
fitted shape, the method, and the tracking law the plans were executed under unless open loop
(made from the config's sections by :func:`cct_drake.workflows.calibration.calibration_identity`).
:meth:`~cct_drake.conformal.base.BoundCalibration.check` compares it with what a caller is
about to certify and raises :class:`~cct_drake.conformal.identity.CalibrationMismatch`, naming
the first differing field; :meth:`~cct_drake.conformal.base.BoundCalibration.check_planner`
compares a planner with the recorded ones (:mod:`cct_drake.conformal.identity`).
:meth:`~cct_drake.conformal.base.BoundCalibration.certify` checks the nominal model itself,
and the planner where the method needs it: the paper's guarantee is for any control sequence
that solves the tightened problem, so a ``sup-over-plans`` calibration certifies the plans of
any planner (``solve`` still refuses another planner, since the sup is approximated by the
calibration planner's plans), while a ``deployment-matched`` radius holds only for plans of
its own planner (:mod:`cct_drake.conformal.matched`), which ``certify`` then requires.

Problems without a plan
-----------------------
A calibration problem on which the planner found no plan has no score. By default
(``unplanned="skip"``) it is left out of the quantile: the scores are those of problems the
calibration planner can solve, and the guarantee is for such problems, which is where plans
are deployed (a test problem whose plan is returned is one the planner solved). With no plan
anywhere, ``n = 0`` and ``q = +inf``. ``unplanned="infinite"`` scores such a problem ``+inf``
instead: the conservative reading, valid whatever the planner misses. Scoring it 0 (the
lowest possible score) would pull ``q`` down and is not offered.

Example
-------
>>> import numpy as np
>>> cal = Calibration(np.arange(1.0, 20.0), system="dubins")
>>> cal.q(0.1)  # rank ceil(20 * 0.9) = 18 of 19
18.0
>>> cal.tightening_q(0.5), cal.n_scores(0.5)
(10.0, 19)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cct_drake.conformal.base import (
    BoundCalibration,
    decode_scores,
    encode_scores,
    pac_entry,
)
from cct_drake.scores import FullStateScore, Score, score_from_dict


@dataclass(eq=False)
class Calibration(BoundCalibration):
    """Calibration scores with their provenance; gives ``q_α``, tubes and certificates.

    Parameters
    ----------
    scores : array_like, shape (n,)
        One score per calibration problem.
    system : str
        Name of the true system the scores were measured on.
    score : Score
        The nonconformity score used (the paper's full-state score by default).
    metadata : dict
        Provenance: the resolved config, seeds, the true system's parameters, plans per problem.
    problem_indices : array_like of int, shape (n,), optional
        Which calibration problems the scores come from (default ``0 .. n - 1``). They must
        not include any problem the score's profile was fitted on (``score.fit_indices``).
    identity : dict, optional
        What the scores depend on (see the module docstring): ``true_system``,
        ``nominal_model``, ``problems``, ``planner``, ``score``, ``method``. Empty for a
        calibration assembled by hand, which is then checked against nothing.
    pac_delta : float, optional
        Take the PAC quantile (:mod:`cct_drake.conformal.quantile`): with probability at
        least ``1 - pac_delta`` over the calibration set, the coverage given the set is at
        least ``1 - α``. By default the paper's marginal quantile.

    Raises
    ------
    ValueError
        When the score's profile was fitted on a problem whose score gives the quantile.
    """

    scores: np.ndarray
    system: str
    score: Score = field(default_factory=FullStateScore)
    metadata: dict = field(default_factory=dict)
    problem_indices: np.ndarray | None = None
    identity: dict = field(default_factory=dict)
    pac_delta: float | None = None

    method = "sup-over-plans"

    def __post_init__(self):
        self.scores = np.asarray(self.scores, dtype=float).ravel()
        self._check_pac()
        if np.any(np.isnan(self.scores)) or np.any(self.scores < 0):
            raise ValueError("calibration scores must be non-negative (+inf for a problem "
                             "without a plan under unplanned='infinite')")
        if self.problem_indices is None:
            self.problem_indices = np.arange(self.n)
        self.problem_indices = np.asarray(self.problem_indices, dtype=int).ravel()
        if self.problem_indices.shape != self.scores.shape:
            raise ValueError(
                f"{self.problem_indices.size} problem indices for {self.n} calibration scores"
            )
        if np.unique(self.problem_indices).size != self.n:
            raise ValueError("calibration problem indices must be distinct")
        shared = np.intersect1d(self.problem_indices, self.score.fit_indices)
        if shared.size:
            raise ValueError(
                f"the {self.score.name} score's profile was fitted on calibration problems "
                f"{shared[:5].tolist()}{'...' if shared.size > 5 else ''} whose scores would "
                "also give the quantile; fit it on a separate split of the problems"
            )

    @property
    def n(self) -> int:
        return int(self.scores.size)

    def scores_at(self, alpha: float) -> np.ndarray:
        """Every score (the method has one score set for every level)."""
        return self.scores

    def score_at(self, alpha: float) -> Score:
        return self.score

    def infinite_cause(self, alpha: float) -> str:
        unplanned = int(np.sum(np.isinf(self.scores)))
        return (f"{self.n} calibration scores need rank {self.rank(alpha)}"
                if self.rank(alpha) > self.n else
                f"the quantile falls on the infinite score of a problem without a plan "
                f"({unplanned} of {self.n})")

    # ------------------------------------------------------------------ persistence
    def to_dict(self) -> dict:
        """One entry of a calibration file."""
        return {
            "method": self.method,
            "system": self.system,
            "score": self.score.to_dict(),
            "scores": encode_scores(self.scores),
            "problem_indices": self.problem_indices.tolist(),
            "identity": self.identity,
            "metadata": self.metadata,
            **pac_entry(self.pac_delta),
        }

    @classmethod
    def from_dict(cls, data: dict) -> Calibration:
        return cls(
            decode_scores(data["scores"]),
            data["system"],
            score_from_dict(data["score"]),
            data.get("metadata", {}),
            data.get("problem_indices"),
            data.get("identity", {}),
            data.get("pac_delta"),
        )

    def __repr__(self) -> str:
        true_system = self.identity.get("true_system") or self.metadata.get("true_system", {})
        beta = true_system.get("beta")
        beta_txt = f", beta={beta}" if beta is not None else ""
        q90 = self.q(0.1)
        return (
            f"Calibration(system={self.system!r}{beta_txt}, score={self.score.name!r}, "
            f"n={self.n}, q_0.9={q90:.4g})"
        )

