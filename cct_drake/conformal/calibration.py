"""Conformal calibration: scores in, tube radii and certificates out.

The guarantee
-------------
Let ``R_1, ..., R_n`` be the scores of ``n`` calibration problems drawn i.i.d. from the problem
distribution, and ``R`` the score of a fresh test problem computed the same way (the largest
deviation, under the chosen :class:`~cct_drake.conformal.scores.TrajectoryScore`, between the
nominal and true trajectories of nominally feasible plans of that problem). Because the scores
are exchangeable, ``q_α = conformal_quantile(R_1..R_n, α)`` satisfies ``P(R <= q_α) >= 1 - α``,
the probability taken jointly over the calibration and the test problem (paper eq.
``tube-guarantee``). For the paper's full-state score this is: with probability at least
``1 - α`` every nominally feasible plan's true trajectory stays within ``q_α`` of its nominal
one at every step. Hence a plan whose nominal tube of radius ``q_α`` lies in the free set and
ends in the goal set (:func:`~cct_drake.conformal.certificate.certify`) completes the task on
the true system with probability at least ``1 - α`` (Props. ``cp-certification`` and
``planner-certification``). The guarantee is marginal over problems, not per problem, and it
covers the plans that the calibration's sup approximates (Rem. ``practical-score``).

For a score with a per-step profile (:class:`~cct_drake.conformal.scores.TimeNormalizedScore`)
the tube is ``r_t = q_α·σ_t`` and the same holds with ``q_α`` replaced by ``r_t`` at step
``t``, provided ``σ`` was fixed independently of the ``n`` problems above (see
:mod:`cct_drake.conformal.scores`); a calibration therefore records which calibration problems
its scores come from (``problem_indices``) and refuses a score fitted on any of them. A
displacement-normalized score's tube ``r_t = q_α·(floor + ||p̂_t - p_init||)`` depends on the
plan's own nominal trajectory, and the certificate checks it there.

Example
-------
>>> import numpy as np
>>> cal = Calibration(np.arange(1.0, 20.0), system="dubins")
>>> cal.q(0.1)  # rank ceil(20 * 0.9) = 18 of 19
18.0
>>> Calibration.from_json(cal.to_json()).q(0.5)
10.0
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cct_drake.conformal.certificate import Certificate, certify
from cct_drake.conformal.quantile import conformal_quantile, conformal_rank
from cct_drake.conformal.scores import FullStateScore, TrajectoryScore, score_from_dict
from cct_drake.dynamics import Dynamics
from cct_drake.problems import PlanningProblem, Tube

FORMAT_VERSION = 1
_TIE_RTOL = 1e-9


@dataclass(eq=False)
class Calibration:
    """Calibration scores with their provenance; gives ``q_α``, tubes and certificates.

    Parameters
    ----------
    scores : array_like, shape (n,)
        One score per calibration problem.
    system : str
        Name of the true system the scores were measured on.
    score : TrajectoryScore
        The nonconformity score used (the paper's full-state score by default).
    metadata : dict
        Provenance: the resolved config, seeds, the true system's parameters, plans per problem.
    problem_indices : array_like of int, shape (n,), optional
        Which calibration problems the scores come from (default ``0 .. n - 1``). They must
        not include any problem the score's profile was fitted on (``score.fit_indices``).

    Raises
    ------
    ValueError
        When the score's profile was fitted on a problem whose score gives the quantile.
    """

    scores: np.ndarray
    system: str
    score: TrajectoryScore = field(default_factory=FullStateScore)
    metadata: dict = field(default_factory=dict)
    problem_indices: np.ndarray | None = None

    def __post_init__(self):
        self.scores = np.asarray(self.scores, dtype=float).ravel()
        if np.any(~np.isfinite(self.scores)) or np.any(self.scores < 0):
            raise ValueError("calibration scores must be finite and non-negative")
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

    def q(self, alpha: float) -> float:
        """The conformal quantile ``q_α`` (``inf`` if ``n`` is too small for ``alpha``)."""
        return conformal_quantile(self.scores, alpha)

    def rank(self, alpha: float) -> int:
        """Rank of ``q_α`` among the sorted scores (may exceed ``n``)."""
        return conformal_rank(self.n, alpha)

    def tube(self, alpha: float, n_states: int) -> Tube:
        """The tube at level ``alpha`` over ``n_states`` steps (infinite when ``q_α`` is)."""
        q = self.q(alpha)
        if math.isinf(q):
            return Tube(np.full(n_states, math.inf))
        return self.score.tube(q, n_states)

    def tighten(self, problem: PlanningProblem, alpha: float) -> PlanningProblem:
        """``M_α``: the problem with its sets shrunk by the tube radii at level ``alpha``.

        Raises
        ------
        ValueError
            When ``q_α`` is infinite (too few calibration problems for ``alpha``).
        """
        q = self.q(alpha)
        if math.isinf(q):
            raise ValueError(
                f"q is infinite at alpha={alpha}: {self.n} calibration scores need "
                f"rank {self.rank(alpha)}; use more calibration problems or a larger alpha"
            )
        return problem.original().tightened(self.tube(alpha, problem.horizon + 1))

    def certify(
        self, controls, problem: PlanningProblem, nominal: Dynamics, alpha: float
    ) -> Certificate:
        """Certificate of ``controls`` at level ``alpha`` (re-rolled through ``nominal``)."""
        return certify(controls, problem, nominal, self.tube(alpha, problem.horizon + 1))

    def covered(self, nominal_states, true_states, alpha: float) -> bool:
        """Whether a true trajectory stays inside the nominal tube at every step (its score is
        at most ``q_α``)."""
        # Deviations equal in exact arithmetic can differ in the last bits (every Dubins plan's
        # first step deviates by exactly beta * v * dt, whatever its heading); such a tie with
        # the quantile is covered, as it would be without rounding.
        return self.score.score(nominal_states, true_states) <= self.q(alpha) * (1 + _TIE_RTOL)

    # ------------------------------------------------------------------ persistence
    def to_dict(self) -> dict:
        return {
            "format_version": FORMAT_VERSION,
            "system": self.system,
            "score": self.score.to_dict(),
            "scores": self.scores.tolist(),
            "problem_indices": self.problem_indices.tolist(),
            "metadata": self.metadata,
        }

    @classmethod
    def from_dict(cls, data: dict) -> Calibration:
        if not isinstance(data, dict):
            raise ValueError("not a calibration file: expected a JSON object at the top level")
        if data.get("format_version") != FORMAT_VERSION:
            raise ValueError(
                f"unsupported calibration format {data.get('format_version')!r} "
                f"(this version reads {FORMAT_VERSION})"
            )
        return cls(
            np.asarray(data["scores"], dtype=float),
            data["system"],
            score_from_dict(data["score"]),
            data.get("metadata", {}),
            data.get("problem_indices"),
        )

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1)

    @classmethod
    def from_json(cls, text: str) -> Calibration:
        return cls.from_dict(json.loads(text))

    def save(self, path) -> None:
        Path(path).write_text(self.to_json())

    @classmethod
    def load(cls, path) -> Calibration:
        try:
            return cls.from_json(Path(path).read_text())
        except (KeyError, TypeError, json.JSONDecodeError) as err:
            raise ValueError(f"{path} is not a calibration file: {err}") from err

    def __repr__(self) -> str:
        beta = self.metadata.get("true_system", {}).get("beta")
        beta_txt = f", beta={beta}" if beta is not None else ""
        q90 = self.q(0.1)
        return (
            f"Calibration(system={self.system!r}{beta_txt}, score={self.score.name!r}, "
            f"n={self.n}, q_0.9={q90:.4g})"
        )
