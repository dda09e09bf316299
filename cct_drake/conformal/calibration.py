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
fitted shape, the method, and the tracking law the plans were executed under unless open loop.
:meth:`Calibration.check` compares it with what a caller is about to certify and raises
:class:`CalibrationMismatch`, naming the first differing field;
:meth:`Calibration.check_planner` compares a planner with the recorded ones (in the form of
:func:`planner_identity`, so that a built planner and its config section compare equal).
:meth:`Calibration.certify` checks the nominal model itself, and the planner where the method
needs it: the paper's guarantee is for any control sequence that solves the tightened problem,
so a ``sup-over-plans`` calibration certifies the plans of any planner (``solve`` still refuses
another planner, since the sup is approximated by the calibration planner's plans), while a
``deployment-matched`` radius holds only for plans of its own planner
(:mod:`cct_drake.conformal.matched`), which ``certify`` then requires.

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
>>> Calibration.from_json(cal.to_json()).q(0.5)
10.0
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cct_drake.conformal.certificate import Certificate, certify
from cct_drake.conformal.quantile import conformal_quantile, conformal_rank
from cct_drake.dynamics import Dynamics
from cct_drake.problems import PlanningProblem, Tube
from cct_drake.scores import FullStateScore, Score, score_from_dict

FORMAT = "cct_drake.calibrations/2"
"""The file format: ``{"format": FORMAT, "calibrations": [entry, ...]}``."""
METHOD = "sup-over-plans"
_TIE_RTOL = 1e-9


class CalibrationMismatch(ValueError):
    """A calibration used for something it was not made for; one line naming the field."""


def _plain(value):
    """``value`` as JSON would give it back (tuples as lists, numpy scalars as floats)."""
    return json.loads(json.dumps(value))


def same_identity(a, b) -> bool:
    """Whether two identities (or parts of one) are equal as JSON would store them."""
    return _plain(a) == _plain(b)


def identity_mismatch(recorded: dict, expected: dict, prefix: str = "",
                      both_ways: bool = False, recorded_as: str = "in the calibration",
                      expected_as: str = "expected") -> str | None:
    """The first field where two identities differ, as ``"field: X in the calibration, Y
    expected"``, or None when every field ``expected`` names agrees.

    Fields that ``expected`` does not name are not compared (a caller checks what it knows),
    unless ``both_ways``: then a field recorded but not expected differs too. ``recorded_as``
    and ``expected_as`` name the two sides (a stored run's config against the one given:
    ``"in the stored run"``, ``"now"``).
    """
    for key, want in expected.items():
        field_name = f"{prefix}{key}"
        if key not in recorded:
            return f"{field_name}: not recorded {recorded_as}, {want!r} {expected_as}"
        have = recorded[key]
        if isinstance(want, dict) and isinstance(have, dict):
            found = identity_mismatch(have, want, f"{field_name}.", both_ways, recorded_as,
                                      expected_as)
            if found:
                return found
        elif _plain(have) != _plain(want):
            return f"{field_name}: {have!r} {recorded_as}, {want!r} {expected_as}"
    extra = next((key for key in recorded if key not in expected), None) if both_ways else None
    if extra is not None:
        return f"{prefix}{extra}: {recorded[extra]!r} {recorded_as}, not {expected_as}"
    return None


def execution_mismatch(recorded: dict | None, expected: dict | None) -> str | None:
    """How the tracking law a calibration's plans were executed under differs from the one
    expected (None: open loop, the paper's), or None when they agree. Compared both ways: a
    radius measured under one law says nothing of executions under another."""
    if same_identity(recorded, expected):
        return None
    def law(identity):
        return "open-loop" if identity is None else identity
    return (f"execution: {law(recorded)!r} in the calibration, {law(expected)!r} expected; "
            "calibrate under the execution the plans are deployed with")


def planner_identity(planner) -> dict:
    """A planner in the form in which two planners compare equal exactly when they are built
    alike: its config section's mapping (``identity["planner"]`` entries), ``name`` first.

    Parameters
    ----------
    planner : Planner, planner config section, or dict
        A built planner (its :meth:`~cct_drake.planners.Planner.identity`), a config section
        (``RRTOptions``, ``TrajoptConfig``, ``RRTTrajoptConfig``, ...; its
        :func:`~cct_drake.config.planners.section_identity`), or the mapping of either with
        every option given (:func:`~cct_drake.config.planners.mapping_identity`).
    """
    if callable(getattr(planner, "identity", None)):
        return planner.identity()
    if isinstance(planner, dict):
        if not isinstance(planner.get("name"), str):
            raise ValueError(f"planner: a planner's mapping needs its name, got {planner!r}")
        from cct_drake.config.planners import mapping_identity  # config loaded only here

        return mapping_identity(_plain(planner))
    if dataclasses.is_dataclass(planner) and isinstance(getattr(planner, "name", None), str):
        from cct_drake.config.planners import section_identity  # a section: config is loaded

        return section_identity(planner)
    raise TypeError(f"planner: expected a planner, a planner config section or its "
                    f"mapping, got {type(planner).__name__}")


def _compared(planner) -> dict:
    """:func:`planner_identity` with the options left out at their default written out
    (:func:`~cct_drake.config.planners.with_omitted_defaults`): what :meth:`check_planner
    <BoundCalibration.check_planner>` compares, so that a calibration recorded before an
    option existed reads it at its default."""
    from cct_drake.config.planners import with_omitted_defaults

    return with_omitted_defaults(planner_identity(planner))


def pac_entry(delta: float | None) -> dict:
    """A calibration file entry's ``pac_delta`` key: none for the paper's marginal quantile,
    so that files without the option read and write as before."""
    return {} if delta is None else {"pac_delta": delta}


def encode_scores(scores: np.ndarray) -> list:
    """Scores for JSON: ``+inf`` (an unplanned problem's score) as the string ``"inf"``."""
    return ["inf" if math.isinf(v) else float(v) for v in scores]


def decode_scores(values) -> np.ndarray:
    return np.array([math.inf if v == "inf" else v for v in values], dtype=float)


class BoundCalibration:
    """What every calibration method shares: the identity it is bound to, its label, its
    file form, the planner check and the certificate. Subclasses are dataclasses with
    ``system``, ``metadata`` and ``identity`` fields, a ``tube`` and a ``to_dict``."""

    plans_of_its_planner = False
    """Whether the radius holds only for plans of the calibration's own planner, so that
    :meth:`certify` needs the planner (the deployment-matched method)."""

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
        found = None
        if "method" in expected:  # a whole identity: the tracking law is compared both ways
            found = execution_mismatch(self.identity.get("execution"), expected.get("execution"))
        found = found or identity_mismatch(self.identity, expected)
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

    def check_planner(self, planner) -> None:
        """Raise :class:`CalibrationMismatch` unless ``planner`` is one of the planners whose
        plans the calibration was made of (nothing is checked without identity).

        Parameters
        ----------
        planner : Planner, planner config section, or dict
            Compared in the form of :func:`planner_identity`: a built planner and the config
            section it was built from are the same planner.
        """
        if not self.identity:
            return
        deployed = _compared(planner)
        if "planner" not in self.identity:
            found = f"planner: not recorded in the calibration, {deployed['name']!r} expected"
        else:
            known = [_compared(p) for p in self.identity["planner"]]
            same = [p for p in known if p["name"] == deployed["name"]]
            if any(same_identity(p, deployed) for p in same):
                return
            found = (identity_mismatch(same[0], deployed, "planner.", both_ways=True) if same
                     else f"planner: the calibration plans came from "
                          f"{[p['name'] for p in known]}, the plan is made by "
                          f"{deployed['name']!r}")
        raise CalibrationMismatch(f"calibration mismatch: {found}; calibrate with the planner "
                                  "you deploy (cct-drake calibrate --planner)")

    def certify(self, controls, problem: PlanningProblem, nominal: Dynamics, alpha: float,
                planner=None) -> Certificate:
        """Certificate of ``controls`` at level ``alpha`` (re-rolled through ``nominal``).

        Parameters
        ----------
        controls : array_like, shape (T, m)
        problem : PlanningProblem
            Its original sets are checked, whatever margins it carries.
        nominal : Dynamics
        alpha : float
        planner : Planner, planner config section, or dict, optional
            The planner that made the plan. Required by, and checked for, a method whose
            radius holds only for its own planner's plans (:attr:`plans_of_its_planner`: a
            deployment-matched calibration). The paper's ``sup-over-plans`` guarantee is
            stated for any control sequence that solves the tightened problem, so there a
            planner is accepted without comparison; :meth:`check_planner` checks it strictly
            (as ``cct-drake solve --calibration`` does).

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
                    "planner= (the planner that made the plan, or its config section)")
            self.check_planner(planner)
        return certify(controls, problem, nominal, self.tube(alpha, problem.horizon + 1))

    @property
    def score_name(self) -> str:
        """The score's name, as the config names it."""
        return self.score.name

    @property
    def label(self) -> str:
        """The true system's label (``beta=0.05``), as its result rows carry it."""
        return self.metadata.get("label", self.system)

    def to_json(self) -> str:
        return calibrations_to_json([self])

    def save(self, path) -> None:
        """Write a calibration file holding this calibration alone."""
        save_calibrations(path, [self])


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

    method = METHOD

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

    def n_scores(self, alpha: float) -> int:
        """Scores behind ``q_α`` (all of them: the method has one score set for every level)."""
        return self.n

    def q(self, alpha: float) -> float:
        """The conformal quantile ``q_α`` (``inf`` if ``n`` is too small for ``alpha``, or
        when the quantile falls on an unplanned problem's infinite score)."""
        return conformal_quantile(self.scores, alpha, self.pac_delta)

    def tightening_q(self, alpha: float) -> float:
        """The radius the problem is tightened by at level ``alpha``: ``q_α`` itself."""
        return self.q(alpha)

    def rank(self, alpha: float) -> int:
        """Rank of ``q_α`` among the sorted scores (may exceed ``n``)."""
        return conformal_rank(self.n, alpha, self.pac_delta)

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
            When ``q_α`` is infinite: not certifiable at this level.
        """
        q = self.q(alpha)
        if math.isinf(q):
            raise ValueError(self.infinite_reason(alpha))
        return problem.original().tightened(self.tube(alpha, problem.horizon + 1))

    def infinite_reason(self, alpha: float) -> str:
        """Why ``q_α`` is infinite, in one line (for reports and errors)."""
        unplanned = int(np.sum(np.isinf(self.scores)))
        why = (f"{self.n} calibration scores need rank {self.rank(alpha)}"
               if self.rank(alpha) > self.n else
               f"the quantile falls on the infinite score of a problem without a plan "
               f"({unplanned} of {self.n})")
        return (f"q is infinite at alpha={alpha:g}: not certifiable at this level ({why}); "
                "use more calibration problems or a larger alpha")

    def covered(self, nominal_states, true_states, alpha: float) -> bool:
        """Whether a true trajectory stays inside the nominal tube at every step (its score is
        at most ``q_α``)."""
        # Deviations equal in exact arithmetic can differ in the last bits (every Dubins plan's
        # first step deviates by exactly beta * v * dt, whatever its heading); such a tie with
        # the quantile is covered, as it would be without rounding.
        return self.score.score(nominal_states, true_states) <= self.q(alpha) * (1 + _TIE_RTOL)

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

    @classmethod
    def from_json(cls, text: str) -> Calibration:
        return _single(calibrations_from_json(text), "this text")

    @classmethod
    def load(cls, path) -> Calibration:
        """Read a calibration file that holds exactly one calibration."""
        return _single(load_calibrations(path), path)

    def __repr__(self) -> str:
        true_system = self.identity.get("true_system") or self.metadata.get("true_system", {})
        beta = true_system.get("beta")
        beta_txt = f", beta={beta}" if beta is not None else ""
        q90 = self.q(0.1)
        return (
            f"Calibration(system={self.system!r}{beta_txt}, score={self.score.name!r}, "
            f"n={self.n}, q_0.9={q90:.4g})"
        )


def calibration_from_dict(data: dict):
    """One file entry as the calibration class of its method."""
    if not isinstance(data, dict):
        raise ValueError("a calibration entry must be a JSON object")
    method = data.get("method", METHOD)
    if "score_name" in data:  # a score chosen per level, one calibration per level
        from cct_drake.conformal.per_level import LevelwiseCalibration

        return LevelwiseCalibration.from_dict(data)
    if method == METHOD:
        return Calibration.from_dict(data)
    from cct_drake.conformal.matched import MatchedCalibration

    if method == MatchedCalibration.method:
        return MatchedCalibration.from_dict(data)
    raise ValueError(f"unknown calibration method {method!r}")


def calibrations_to_json(calibrations) -> str:
    return json.dumps({"format": FORMAT, "calibrations": [c.to_dict() for c in calibrations]},
                      indent=1)


def calibrations_from_json(text: str) -> list:
    """Every calibration of a file's text; a one-line ``ValueError`` for anything else."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise ValueError(f"not a calibration file (not JSON: {err.msg})") from None
    if not isinstance(data, dict):
        raise ValueError("not a calibration file (expected a JSON object)")
    if "format_version" in data:
        raise ValueError(f"unsupported calibration format {data['format_version']!r}: it "
                         "predates identity checks; recalibrate with cct-drake calibrate")
    if data.get("format") != FORMAT:
        raise ValueError(f"unsupported calibration format {data.get('format')!r} "
                         f"(this version reads {FORMAT!r})")
    entries = data.get("calibrations")
    if not isinstance(entries, list) or not entries:
        raise ValueError("not a calibration file (no calibrations)")
    try:
        return [calibration_from_dict(entry) for entry in entries]
    except (KeyError, TypeError) as err:
        raise ValueError(f"not a calibration file (bad entry: {err})") from None


def save_calibrations(path, calibrations) -> None:
    """Write several calibrations (true systems, scores) into one file."""
    Path(path).write_text(calibrations_to_json(calibrations))


def load_calibrations(path) -> list:
    """Every calibration of the file at ``path`` (a one-line ``ValueError`` if it is not a
    calibration file, ``OSError`` if it cannot be read)."""
    return calibrations_from_json(Path(path).read_text())


def _single(calibrations: list, source):
    if len(calibrations) != 1:
        labels = ", ".join(f"{c.label} ({c.score_name})" for c in calibrations)
        raise ValueError(f"{source} holds {len(calibrations)} calibrations ({labels}); read "
                         "it with load_calibrations and choose one")
    return calibrations[0]
