"""The calibration interface: what every calibration method answers, each answer given once.

A calibration, whatever its method (the paper's
:class:`~cct_drake.conformal.calibration.Calibration`, the deployment-matched
:class:`~cct_drake.conformal.matched.MatchedCalibration`, the per-level
:class:`~cct_drake.conformal.per_level.LevelwiseCalibration`), gives at a level ``alpha``:
the scores behind its quantile (:meth:`BoundCalibration.scores_at`) and the score whose tube
it certifies with (:meth:`~BoundCalibration.score_at`). From those two, and the radius the
problem is tightened by (:meth:`~BoundCalibration.tightening_q`, ``q_α`` itself unless the
method says otherwise), follow ``q_α``, its rank, the tube, the tightened problem, the
certificate and whether an execution is covered, the same for every method. What a calibration
is bound to (its identity, :mod:`cct_drake.conformal.identity`) is checked here too.
"""

from __future__ import annotations

import abc
import math

import numpy as np

from cct_drake.conformal.certificate import Certificate, certify
from cct_drake.conformal.identity import (
    CalibrationMismatch,
    PlannerForm,
    execution_mismatch,
    fields,
    identity_mismatch,
    planner_mismatch,
    version_mismatch,
)
from cct_drake.conformal.quantile import conformal_quantile, conformal_rank
from cct_drake.dynamics import Dynamics
from cct_drake.problems import PlanningProblem, Tube
from cct_drake.scores import Score

TIE_RTOL = 1e-9
"""Relative slack of :meth:`BoundCalibration.covered`. Deviations equal in exact arithmetic
can differ in the last bits (every Dubins plan's first step deviates by exactly
``beta * v * dt``, whatever its heading); such a tie with the quantile is covered, as it would
be without rounding."""


def pac_entry(delta: float | None) -> dict:
    """A calibration file entry's ``pac_delta`` key: none for the paper's marginal quantile,
    so that files without the option read and write as before."""
    return {} if delta is None else {"pac_delta": delta}


def encode_scores(scores) -> list:
    """Scores for JSON: ``+inf`` (an unplanned problem's score) as the string ``"inf"``."""
    return ["inf" if math.isinf(v) else float(v) for v in scores]


def decode_scores(values) -> np.ndarray:
    """The inverse of :func:`encode_scores`."""
    return np.array([math.inf if v == "inf" else v for v in values], dtype=float)


class BoundCalibration(abc.ABC):
    """A calibration of any method: its radii, tubes and certificates at a level, and the
    identity it is bound to.

    Subclasses are dataclasses with ``system`` (the true system's name), ``metadata`` and
    ``identity`` fields and a ``pac_delta`` (None: the paper's marginal quantile), and a class
    attribute ``method`` (the name a calibration file records).
    """

    system: str
    metadata: dict
    identity: dict
    pac_delta: float | None
    method: str

    plans_of_its_planner = False
    """Whether the radius holds only for plans of the calibration's own planner, so that
    :meth:`certify` needs the planner (the deployment-matched method)."""

    alphas: list[float] | None = None
    """The levels it was calibrated at, sorted, when it holds at those only (a calibration by
    level, :class:`~cct_drake.conformal.levels.ByLevel`); None when it holds at every level."""

    # ------------------------------------------------------------------ what a method gives
    @abc.abstractmethod
    def scores_at(self, alpha: float) -> np.ndarray:
        """The scores whose conformal quantile is ``q_α``, shape ``(n,)``."""

    @abc.abstractmethod
    def score_at(self, alpha: float) -> Score:
        """The score whose tube certifies at level ``alpha``."""

    @abc.abstractmethod
    def infinite_cause(self, alpha: float) -> str:
        """Why ``q_α`` (or the tightening radius) is infinite, in a few words."""

    @abc.abstractmethod
    def to_dict(self) -> dict:
        """One entry of a calibration file (:mod:`cct_drake.conformal.file_format`)."""

    @classmethod
    @abc.abstractmethod
    def from_dict(cls, data: dict) -> BoundCalibration:
        """The calibration of one file entry (the inverse of :meth:`to_dict`)."""

    # ------------------------------------------------------------------ the same for all
    def n_scores(self, alpha: float) -> int:
        """How many scores are behind ``q_α``."""
        return int(self.scores_at(alpha).size)

    def q(self, alpha: float) -> float:
        """The conformal quantile ``q_α`` of :meth:`scores_at` (PAC with ``pac_delta``;
        ``inf`` when they are too few for ``alpha``, or when the quantile falls on an
        unplanned problem's infinite score)."""
        return conformal_quantile(self.scores_at(alpha), alpha, self.pac_delta)

    def tightening_q(self, alpha: float) -> float:
        """The radius the problem is tightened by at level ``alpha``: ``q_α`` itself."""
        return self.q(alpha)

    def rank(self, alpha: float) -> int:
        """Rank of ``q_α`` among the sorted scores (may exceed their number)."""
        return conformal_rank(self.n_scores(alpha), alpha, self.pac_delta)

    def tube(self, alpha: float, n_states: int) -> Tube:
        """The certificate's tube at level ``alpha`` over ``n_states`` steps, of radius
        ``q_α`` (infinite when ``q_α`` is)."""
        q = self.q(alpha)
        if math.isinf(q):
            return Tube(np.full(n_states, math.inf))
        return self.score_at(alpha).tube(q, n_states)

    def tighten(self, problem: PlanningProblem, alpha: float) -> PlanningProblem:
        """``M_α``: the problem with its sets shrunk by the tube of :meth:`tightening_q`.

        Raises
        ------
        ValueError
            When that radius or ``q_α`` is infinite: not certifiable at this level.
        """
        radius = self.tightening_q(alpha)
        if math.isinf(radius) or math.isinf(self.q(alpha)):
            raise ValueError(self.infinite_reason(alpha))
        return self.score_at(alpha).tightened(problem, radius)

    def infinite_reason(self, alpha: float) -> str:
        """Why ``q_α`` is infinite, in one line (for reports and errors)."""
        return (f"q is infinite at alpha={alpha:g}: not certifiable at this level "
                f"({self.infinite_cause(alpha)}); use more calibration problems or a larger "
                "alpha")

    def covered(self, nominal_states, true_states, alpha: float) -> bool:
        """Whether a true trajectory stays inside the nominal tube at every step (its score is
        at most ``q_α``, up to :data:`TIE_RTOL`)."""
        score = self.score_at(alpha).score(nominal_states, true_states)
        return score <= self.q(alpha) * (1 + TIE_RTOL)

    @property
    def score_name(self) -> str:
        """The score's name, as the config names it."""
        return self.score.name

    @property
    def label(self) -> str:
        """The true system's label (``beta=0.05``), as its result rows carry it."""
        return self.metadata.get("label", self.system)

    # ------------------------------------------------------------------ the identity
    def _check_pac(self) -> None:
        """Refuse a quantile other than the one the identity records (``pac_delta``)."""
        recorded = self.identity.get("method", {}).get("pac_delta")
        if self.identity and recorded != self.pac_delta:
            raise ValueError(f"pac_delta: {self.pac_delta!r} for the quantile, {recorded!r} in "
                             "the calibration's identity")

    def check(self, expected: dict) -> None:
        """Raise :class:`CalibrationMismatch` unless the identity agrees with ``expected``
        on every field it names, and on every option of the method both ways (nothing is
        checked for a calibration without identity)."""
        if not self.identity:
            return
        found = version_mismatch(self.identity, expected)
        if not found and "method" in expected:  # a whole identity: the law both ways
            found = execution_mismatch(self.identity.get("execution"), expected.get("execution"))
        found = found or identity_mismatch(fields(self.identity), fields(expected))
        if not found and isinstance(expected.get("method"), dict):
            # an option of the method recorded but not expected (a PAC quantile) differs too
            found = identity_mismatch(self.identity.get("method", {}), expected["method"],
                                      "method.", both_ways=True)
        if found:
            raise CalibrationMismatch(f"calibration mismatch: {found}")

    def check_execution(self, execution: dict | None) -> None:
        """Raise :class:`CalibrationMismatch` unless the plans are executed under the law the
        calibration's were (``execution``: the law's identity, None for open loop; nothing is
        checked for a calibration without identity)."""
        found = execution_mismatch(self.identity.get("execution"), execution) \
            if self.identity else None
        if found:
            raise CalibrationMismatch(f"calibration mismatch: {found}")

    def check_nominal(self, nominal: Dynamics) -> None:
        """Raise :class:`CalibrationMismatch` if ``nominal`` is not the calibration's model."""
        self.check({"nominal_model": nominal.identity()})

    def check_planner(self, planner: PlannerForm) -> None:
        """Raise :class:`CalibrationMismatch` unless ``planner`` is one of the planners whose
        plans the calibration was made of (nothing is checked without identity).

        Parameters
        ----------
        planner : PlannerForm
            The deployed planner's form (:func:`cct_drake.workflows.calibration.planner_form`
            of a built planner, its config section or their mapping: the same planner).
        """
        found = planner_mismatch(self.identity.get("planner"), planner) if self.identity \
            else None
        if found:
            raise CalibrationMismatch(f"calibration mismatch: {found}; calibrate with the "
                                      "planner you deploy (cct-drake calibrate --planner)")

    def certify(self, controls, problem: PlanningProblem, nominal: Dynamics, alpha: float,
                planner: PlannerForm | None = None) -> Certificate:
        """Certificate of ``controls`` at level ``alpha`` (re-rolled through ``nominal``).

        Parameters
        ----------
        controls : array_like, shape (T, m)
        problem : PlanningProblem
            Its original sets are checked, whatever margins it carries.
        nominal : Dynamics
        alpha : float
        planner : PlannerForm, optional
            The form of the planner that made the plan
            (:func:`cct_drake.workflows.calibration.planner_form`). Required by, and checked
            for, a method whose radius holds only for its own planner's plans
            (:attr:`plans_of_its_planner`: a deployment-matched calibration). The paper's
            ``sup-over-plans`` guarantee is stated for any control sequence that solves the
            tightened problem, so there a planner is accepted without comparison;
            :meth:`check_planner` checks it strictly (as ``cct-drake solve --calibration``
            does).

        Raises
        ------
        CalibrationMismatch
            When ``nominal`` is not the model the calibration was made with; for a
            deployment-matched calibration, when ``planner`` is missing or not its planner.
        """
        self.check_nominal(nominal)
        if self.plans_of_its_planner:
            if planner is None:
                raise CalibrationMismatch(
                    f"a {self.method} calibration certifies only plans of its planner; pass "
                    "planner= (the planner_form of the planner that made the plan)")
            self.check_planner(planner)
        return certify(controls, problem, nominal, self.tube(alpha, problem.horizon + 1))
