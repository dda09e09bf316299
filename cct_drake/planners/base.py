"""The planner interface: a problem and a seeded generator in, a :class:`PlanResult` out.

A planner solves the problem it is given *on the nominal model*: if the problem is tightened,
the planner sees the tightened sets (through ``problem.free_clearance`` and
``problem.goal_clearance``) and knows nothing of conformal prediction. Every planner checks its
own output by rolling its controls out through the nominal model and testing the rollout
against the problem it was given, so a result marked solved is a real solution of that problem.

A planner that starts from a trajectory (an optimizer) takes an :class:`InitialGuess`; one that
pays a one-off cost on its first call (loading a solver) does it in :meth:`Planner.warm_up`,
which whoever builds the planner calls before timing it.
"""

from __future__ import annotations

import abc
import enum
import json
import time
from dataclasses import asdict, dataclass, field, is_dataclass

import numpy as np

from cct_drake.dynamics import Dynamics
from cct_drake.problems import PlanningProblem


class PlanStatus(enum.StrEnum):
    """Outcome of one planning call."""

    SOLVED = "solved"
    """A control sequence whose nominal rollout solves the given problem."""
    NOT_FOUND = "not-found"
    """The budget ran out without a solution."""
    INFEASIBLE = "infeasible-after-tightening"
    """The (tightened) problem is empty by construction: nothing to plan."""
    FAILED = "failed"
    """The planner or its solver failed (see ``info``)."""


@dataclass(frozen=True)
class InitialGuess:
    """A trajectory to start an optimizer from (need not be feasible).

    Attributes
    ----------
    states : numpy.ndarray, shape (T + 1, n)
    controls : numpy.ndarray, shape (T, m)
    """

    states: np.ndarray
    controls: np.ndarray


@dataclass
class PlanResult:
    """What a planner returns.

    Attributes
    ----------
    status : PlanStatus
    planner : str
    controls : numpy.ndarray, shape (T, m), or None
    nominal_states : numpy.ndarray, shape (T + 1, n), or None
        The rollout of ``controls`` through the nominal model from ``x_init``.
    planning_time_s : float
        Wall-clock time of the call.
    iterations : int
        The planner's unit of work: RRT extensions, OMPL's planner iterations, trajopt's
        function evaluations (also ``info["evaluations"]``; pydrake does not report SNOPT's
        own iterations), the sum of both stages for a seeded planner.
    info : dict
        Planner-specific details (solver name, fallbacks, messages).
    """

    status: PlanStatus
    planner: str
    controls: np.ndarray | None = None
    nominal_states: np.ndarray | None = None
    planning_time_s: float = 0.0
    iterations: int = 0
    info: dict = field(default_factory=dict)

    @property
    def found(self) -> bool:
        return self.status is PlanStatus.SOLVED

    @property
    def n_steps(self) -> int:
        return 0 if self.controls is None else len(self.controls)

    def __repr__(self) -> str:
        extra = f", T={self.n_steps}" if self.found else ""
        return (
            f"PlanResult(status={self.status.value!r}, planner={self.planner!r}{extra}, "
            f"iterations={self.iterations}, planning_time_s={self.planning_time_s:.4f})"
        )


class Planner(abc.ABC):
    """Base class of planners: subclasses implement :meth:`plan`."""

    name: str
    deterministic: bool = False
    """Whether every call on the same problem returns the same plan, whatever the ``rng``."""

    def __init__(self, dynamics: Dynamics):
        self.dynamics = dynamics

    _warmed: bool = False

    def warm_up(self) -> None:
        """Pay the planner's one-off start-up cost (:meth:`_warm_up`) now rather than in the
        first reported planning time; once per planner, so a later call costs nothing and a
        :meth:`plan` may start with one. Results do not depend on it."""
        if not self._warmed:
            self._warm_up()
            self._warmed = True

    def _warm_up(self) -> None:  # noqa: B027 (a hook: most planners have nothing to warm)
        """The one-off start-up work, for subclasses that have some (by default none)."""

    @abc.abstractmethod
    def plan(self, problem: PlanningProblem, rng: np.random.Generator) -> PlanResult:
        """Solve ``problem`` on the nominal model; never raises for a planning failure."""

    def describe(self) -> dict:
        """The planner's name and options: shown to users, stored with results, and the
        basis of :meth:`identity`.

        By default ``name`` and the fields of the planner's ``options`` dataclass; a planner
        without one must override this, or it cannot be compared with a calibration's.
        """
        options = getattr(self, "options", None)
        if not is_dataclass(options):
            raise TypeError(f"planner {self.name!r}: it has no options dataclass; define "
                            "describe() (its name and options) so that calibrations can "
                            "compare it")
        return {"name": self.name, **asdict(options)}

    def identity(self) -> dict:
        """The planner as its config section's mapping, ``name`` first, JSON-plain (tuples as
        lists): two planners compare equal exactly when they are built alike, and a planner
        equals the section it was built from, as calibrations record it (their
        ``identity["planner"]`` entries).

        By default its ``describe()`` (the name and options shown to users and stored with
        results); a planner whose description is not its section's mapping overrides this.
        """
        return json.loads(json.dumps(self.describe()))

    def verified(self, problem: PlanningProblem, controls: np.ndarray) -> np.ndarray | None:
        """Nominal rollout of ``controls`` if it solves ``problem`` within all bounds, else None."""
        controls = np.asarray(controls, dtype=float)
        states = self.dynamics.rollout(problem.x_init, controls)
        return states if self.solves(problem, controls, states) else None

    def solves(self, problem: PlanningProblem, controls: np.ndarray, states: np.ndarray) -> bool:
        """Whether ``controls`` and their nominal rollout ``states`` solve ``problem`` within
        all bounds (for a caller that already rolled the controls out)."""
        return (self.dynamics.controls_within_bounds(controls)
                and self.dynamics.states_within_bounds(states) and problem.solved_by(states))

    def searched(self, problem: PlanningProblem, controls: np.ndarray | None, iterations: int,
                 started: float) -> PlanResult:
        """The result of a search that returned ``controls`` (None: nothing found) after
        ``iterations``, begun at ``time.perf_counter()`` ``started``: SOLVED only if the
        controls' nominal rollout passes :meth:`verified` (a search's own states, compiled or
        another library's, can disagree with the numpy rollout at a boundary; only the
        rollout counts)."""
        elapsed = time.perf_counter() - started
        if controls is None:
            return PlanResult(PlanStatus.NOT_FOUND, self.name, None, None, elapsed, iterations)
        states = self.verified(problem, controls)
        if states is None:
            return PlanResult(
                PlanStatus.FAILED, self.name, planning_time_s=elapsed, iterations=iterations,
                info={"reason": "plan failed verification on the numpy rollout"},
            )
        return PlanResult(PlanStatus.SOLVED, self.name, controls, states, elapsed, iterations)

    def infeasible(self, problem: PlanningProblem, started: float) -> PlanResult | None:
        """The INFEASIBLE result when ``problem`` cannot be solved by construction, else None.

        ``started`` is the ``time.perf_counter()`` at which planning began.
        """
        reason = problem.infeasibility_reason()
        if reason is None and self.dynamics.states_within_bounds(problem.x_init):
            return None
        return PlanResult(PlanStatus.INFEASIBLE, self.name,
                          info={"reason": reason or "start violates the state bounds"},
                          planning_time_s=time.perf_counter() - started)


class SearchPlanner(Planner):
    """A planner that searches (the RRT, OMPL's): :meth:`plan` is warm-up, the
    :meth:`~Planner.infeasible` check, then :meth:`search`, whose controls count only once
    their rollout passes :meth:`~Planner.verified` (:meth:`~Planner.searched`)."""

    @abc.abstractmethod
    def search(self, problem: PlanningProblem, rng: np.random.Generator
               ) -> tuple[np.ndarray | None, int]:
        """The search alone, seeded from ``rng``: ``(controls or None, iterations)``."""

    def plan(self, problem: PlanningProblem, rng: np.random.Generator) -> PlanResult:
        self.warm_up()  # if nobody did; free after the first call
        start = time.perf_counter()
        infeasible = self.infeasible(problem, start)
        if infeasible is not None:
            return infeasible
        return self.searched(problem, *self.search(problem, rng), start)
