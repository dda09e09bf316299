"""The options of the trajectory optimizer: what each means, why its default, and its checks.

The optimizer itself is :mod:`cct_drake.planners.trajopt`, which re-exports these names.
Read from a config without loading Drake (the optimizer module loads it at import).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from cct_drake.bounds import STRICT, NonNegativeFloat, PositiveFloat, PositiveInt, check_fields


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
