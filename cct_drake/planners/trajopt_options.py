"""The options of the trajectory optimizer: what each means, why its default, and its checks;
and the planner sections built on them, ``trajopt`` and ``rrt+trajopt``, registered here.

The optimizer itself is :mod:`cct_drake.planners.trajopt`, which re-exports these names.
Read from a config without loading Drake (the optimizer module loads it at import, so the
planners are registered here and the builders import it when a planner is built).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Annotated, ClassVar, Literal

from pydantic import AliasChoices, Field

from cct_drake.bounds import STRICT, NonNegativeFloat, PositiveFloat, PositiveInt, check_fields
from cct_drake.dynamics import Dynamics
from cct_drake.planners.rrt import RRTOptions, RRTPlanner
from cct_drake.registry import PLANNERS, Kind
from cct_drake.sections import registered


@dataclass(frozen=True)
class TrajoptOptions:
    """Options of the trajectory optimizer.

    Attributes
    ----------
    solver : {"snopt", "ipopt"}
    hold_steps : int
        Steps of ``dt`` each control is held (knot spacing); every ``dt`` state is constrained.
        On Dubins from RRT seeds 10 (1 s) was fastest; 5 and 20 were ~1.3x slower, and 20
        fell back to the RRT plan more often.
    segments_per_constraint : int
        Segments grouped into one Python constraint (one vectorised model call per step).
        Measured on Dubins with ``hold_steps=10``: 4-8 is fastest; 2 pays Python overhead, a
        single constraint pays for its dense Jacobian (about 8x slower).
    cost : {"control-effort", "path-length"}
        ``sum_t dt |u_t|^2``, or the length of the polyline through the knot positions.
    eps : float
        Extra clearance margin in workspace units (see the module docstring).
    feasibility_tolerance, optimality_tolerance : float
        Solver tolerances (SNOPT major feasibility/optimality; IPOPT constr_viol_tol/tol).
    max_iterations : int
        SNOPT major iterations limit, or IPOPT max_iter: the solver's own iterations, not
        its function evaluations (which a result's ``iterations`` count). The solver is used
        as an anytime method: a point returned at the limit (or the time limit, or any other
        stop) is kept when its re-rolled controls pass verification (``info["converged"]``
        is then False). The default 15 was chosen by measurement on Dubins from RRT seeds: the
        feasibility phase needs ~5 iterations, and a longer optimality phase more often ends
        away from the feasible set (then the feasible plan is returned) while costing time.
    time_limit_s : float or None
        Time limit per solver call (SNOPT "Time limit" with "Timing level" 3, IPOPT
        max_cpu_time); a point returned at the limit is kept if it verifies.
    line_speed : float
        Speed (workspace units per second) used to choose ``T`` for the straight-line seed.
    active_distance : float
        Shapes farther than this (workspace units, beyond the margin) from every state of a
        group are not constrained in that group; ``inf`` constrains all.
    max_rounds : int
        Programs solved per call when left-out shapes turn out violated.
    feasibility_first : bool
        Find a feasible point without the cost first, then optimise from it (see
        :meth:`TrajoptPlanner.solve`): on tight problems the cost otherwise keeps SNOPT from
        reaching feasibility within ``max_iterations``.
    """

    __pydantic_config__: ClassVar = STRICT

    solver: Literal["snopt", "ipopt"] = "snopt"
    hold_steps: PositiveInt = 10
    segments_per_constraint: PositiveInt = 4
    cost: Literal["control-effort", "path-length"] = "control-effort"
    eps: NonNegativeFloat = 1e-3
    feasibility_tolerance: PositiveFloat = 1e-6
    optimality_tolerance: PositiveFloat = 1e-4
    max_iterations: PositiveInt = 15
    time_limit_s: PositiveFloat | None = None
    line_speed: PositiveFloat = 1.0
    active_distance: PositiveFloat = 3.0
    max_rounds: PositiveInt = 3
    feasibility_first: bool = True

    def __post_init__(self):
        check_fields(self)


@dataclass(frozen=True)
class TrajoptConfig(TrajoptOptions):
    """Trajectory optimization from a straight-line initial guess, or from an RRT plan
    (``initial_guess: rrt``, which is ``rrt+trajopt`` with the default RRT). ``seed`` is the
    key's former spelling, still read (a config's ``seed`` is its random seed)."""

    __pydantic_config__: ClassVar = STRICT
    name: ClassVar[str] = "trajopt"

    initial_guess: Annotated[
        Literal["straight-line", "rrt"],
        Field(validation_alias=AliasChoices("initial_guess", "seed")),
    ] = "straight-line"

    def options(self) -> TrajoptOptions:
        """The optimizer's options (everything but ``initial_guess``)."""
        return TrajoptOptions(**{f.name: getattr(self, f.name) for f in fields(TrajoptOptions)})

    def seeded(self) -> RRTTrajoptConfig | None:
        """The ``rrt+trajopt`` section this one is when its guess comes from an RRT (the
        default RRT, then these options), else None: what is built for it and what it is
        compared as (:func:`~cct_drake.config.planners.section_identity`)."""
        if self.initial_guess != "rrt":
            return None
        return RRTTrajoptConfig(trajopt=self.options())


RRTSection = registered(PLANNERS, default="rrt", only="rrt")
"""The ``rrt`` of ``rrt+trajopt``: an ``rrt`` planner section (``name`` may be omitted)."""


@dataclass(frozen=True)
class RRTTrajoptConfig:
    """The RRT's plan on the (tightened) problem, optimised by trajopt; RRT plan on failure."""

    __pydantic_config__: ClassVar = STRICT
    name: ClassVar[str] = "rrt+trajopt"

    rrt: RRTSection = field(default_factory=RRTOptions)
    trajopt: TrajoptOptions = field(default_factory=TrajoptOptions)


def trajopt_planner(dynamics: Dynamics, config: TrajoptConfig):
    """The optimizer from the straight line, or the ``rrt+trajopt`` the section is when its
    guess comes from an RRT (:meth:`TrajoptConfig.seeded`); Drake loads here."""
    from cct_drake.planners import TrajoptPlanner

    seeded = config.seeded()
    if seeded is not None:
        return rrt_trajopt_planner(dynamics, seeded)
    return TrajoptPlanner(dynamics, config.options())


def rrt_trajopt_planner(dynamics: Dynamics, config: RRTTrajoptConfig):
    """The RRT's plan optimised by trajopt (:class:`~cct_drake.planners.SeededPlanner`)."""
    from cct_drake.planners import SeededPlanner, TrajoptPlanner

    return SeededPlanner(RRTPlanner(dynamics, config.rrt), TrajoptPlanner(dynamics,
                                                                          config.trajopt))


PLANNERS.register(Kind(TrajoptConfig, trajopt_planner))
PLANNERS.register(Kind(RRTTrajoptConfig, rrt_trajopt_planner))
