"""Kinodynamic RRT on the nominal model (the planner of the paper's experiments).

The search runs in a compiled kernel (:mod:`cct_drake.planners._rrt_kernel`) that calls the
model's compiled step (:meth:`~cct_drake.dynamics.Dynamics.compiled_step`; a model without
one cannot be planned on here) and the package's one clearance function with the problem's
per-state margins, and samples and compares states by the planner's own
:class:`~cct_drake.planners.rrt_space.StateSampler` and
:class:`~cct_drake.planners.rrt_space.DistanceMetric`. The kernel is specialised per step
function and cached on disk (:mod:`cct_drake.planners._kernel_cache`), so it compiles once
per machine. The returned plan is re-rolled through the model's numpy ``rollout`` and checked
against the problem, so the states a caller sees are those every other component
(certificate, evaluation) computes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import Field

from cct_drake.bounds import (
    STRICT,
    PositiveInt,
    PositiveIntRange,
    UnitInterval,
    check_fields,
    omit_defaults,
)
from cct_drake.dynamics import CompiledStep, Dynamics
from cct_drake.planners._kernel_cache import compile_notice, rrt_kernel_for
from cct_drake.planners.base import SearchPlanner
from cct_drake.planners.rrt_space import DistanceMetric, StateSampler
from cct_drake.problems import PlanningProblem
from cct_drake.registry import PLANNERS, Kind

__all__ = ["DistanceMetric", "RRTOptions", "RRTPlanner", "StateSampler"]

@dataclass(frozen=True)
class RRTOptions:
    """Options of the kinodynamic RRT.

    Attributes
    ----------
    max_iterations : int
        Iteration budget ``N`` (the paper: 2,000 for Dubins, 75,000 for the quadrotor).
    goal_bias : float
        Probability of sampling the goal centre instead of a uniform workspace point.
    hold_steps : tuple of int
        Inclusive range of the number of ``dt`` steps a random control is held.
    goal_check : {"motion-end", "every-step"}
        Where an extension is tested against the goal. ``motion-end`` (default): its end
        state, the last valid one of the held control, as OMPL's ``oc::RRT`` (the kinodynamic
        RRT the paper cites) tests a motion, so a plan may end up to one motion inside the
        goal. ``every-step``: the first state that lies in the goal ends the extension and the
        plan, which then ends on the goal's rim (a slower true system stops short of it).
    time_weight : float
        Weight (per s²) of a node's squared plan time in the nearest-node metric
        (:class:`~cct_drake.planners.rrt_space.DistanceMetric`); 0, the default, is the
        classical RRT. A positive weight shortens the plans. A configuration at the default
        dumps without the key (:data:`OMITTED_AT_DEFAULT`), so the identities of calibrations
        made before the option existed still match.
    metric : {"model", "euclidean"}
        The nearest-node metric's weights
        (:meth:`~cct_drake.planners.rrt_space.DistanceMetric.default`). ``model`` (default):
        the model's ``distance_weights``. ``euclidean``: all 1, the unweighted metric OMPL's
        ``oc::RRT`` uses; on the quadrotor at dt = 0.01 it solves at least as many problems
        (the velocities, sampled over their whole range, then steer the tree too;
        ``tests/test_rrt.py``, docs/decisions.md), while the grid's position bound prunes less
        per iteration. Omitted at its default, like
        ``time_weight``.
    """

    __pydantic_config__: ClassVar = STRICT
    name: ClassVar[str] = "rrt"

    max_iterations: PositiveInt = 2000
    goal_bias: UnitInterval = 0.05
    hold_steps: PositiveIntRange = (1, 20)
    goal_check: Literal["motion-end", "every-step"] = "motion-end"
    time_weight: Annotated[float, Field(ge=0.0, allow_inf_nan=False)] = 0.0
    metric: Literal["model", "euclidean"] = "model"

    OMITTED_AT_DEFAULT: ClassVar[tuple[str, ...]] = ("time_weight", "metric")

    def __post_init__(self):
        check_fields(self)


def _compile_for(compiled: CompiledStep, dynamics: Dynamics) -> None:
    """Load or compile the kernel for ``compiled``'s step function (numba keeps it for the
    process; a repeated call costs microseconds).

    Compilation takes seconds (once per machine: the kernel is cached on disk); doing it
    before planning keeps it out of every reported planning time, and a pool forked after a
    planner was warmed up inherits the compiled code. The warm-up call passes arrays of the
    same types (all writable) as :meth:`RRTPlanner.search`, so no second specialisation is
    compiled later.
    """
    n = dynamics.state_dim
    x0 = np.zeros(n)
    kernel = rrt_kernel_for(compiled.function)
    with compile_notice(kernel, dynamics.name):
        kernel(
            compiled.params, x0, np.array([-1.0, -1.0, 1.0, 1.0]), np.zeros((0, 3)),
            np.zeros((0, 2)), np.zeros(1, np.int64), np.zeros((0, 3)), np.zeros((0, 2)),
            np.array([5.0, 5.0, 1.0]), np.zeros((0, 2)), *([np.zeros(2)] * 4),
            dynamics.control_lower,
            dynamics.control_upper, np.full(n, -np.inf), np.full(n, np.inf), np.zeros(n),
            np.zeros(n), np.ones(n), np.zeros(n, dtype=bool), 0.0, 0, 1, 1, 0.0, 1, 1, False, 0,
        )


def compiled_step_of(dynamics: Dynamics) -> CompiledStep:
    """The compiled step the RRT plans with.

    Raises
    ------
    ValueError
        The model is stochastic or offers no compiled step (one line naming it).
    """
    if dynamics.stochastic:
        raise ValueError(f"the RRT plans on a deterministic model; {dynamics.name} "
                         f"({type(dynamics).__name__}) is stochastic")
    compiled = dynamics.compiled_step()
    if compiled is None:
        raise ValueError(f"the RRT needs a compiled step: {dynamics.name} "
                         f"({type(dynamics).__name__}) has none (Dynamics.compiled_step)")
    return compiled


class RRTPlanner(SearchPlanner):
    """Kinodynamic RRT: random controls held for random durations, grown toward samples.

    Example
    -------
    >>> import numpy as np
    >>> from cct_drake.dynamics import Dubins
    >>> from cct_drake.problems import PlanningProblem, Workspace, Circle
    >>> problem = PlanningProblem(Workspace(0, 0, 25, 25), (), np.array([2.0, 12.5, 0.0]),
    ...                           Circle((20.0, 12.5), 3.0), horizon=400)
    >>> result = RRTPlanner(Dubins()).plan(problem, np.random.default_rng(0))
    >>> result.found, problem.solved_by(result.nominal_states)
    (True, True)
    """

    name = "rrt"

    def __init__(self, dynamics: Dynamics, options: RRTOptions | None = None,
                 sampler: StateSampler | None = None, metric: DistanceMetric | None = None):
        """Plan on ``dynamics`` (deterministic, with a compiled step).

        ``sampler`` and ``metric`` default to :meth:`StateSampler.default` and
        :meth:`DistanceMetric.default` of the model (with ``options.time_weight`` and
        ``options.metric``; a given metric carries its own time weight, which must equal
        ``options.time_weight``, so that what the planner describes, and calibrations record,
        is what it plans with).
        """
        super().__init__(dynamics)
        self.options = options or RRTOptions()
        self._compiled = compiled_step_of(dynamics)
        self.sampler = sampler or StateSampler.default(dynamics)
        self.metric = metric or DistanceMetric.default(
            dynamics, self.options.time_weight, euclidean=self.options.metric == "euclidean")
        if self.options.time_weight != self.metric.time_weight:
            raise ValueError(f"RRT time_weight {self.options.time_weight} differs from the "
                             f"given metric's {self.metric.time_weight}")
        n = dynamics.state_dim
        if self.sampler.lower.shape != (n,) or self.metric.weights.shape != (n,):
            raise ValueError(f"the RRT's sampler and metric must have {n} coordinates, "
                             f"as {dynamics.name} has")

    def _warm_up(self) -> None:
        """Load or compile the search kernel for this model (:func:`_compile_for`)."""
        _compile_for(self._compiled, self.dynamics)

    def search(self, problem: PlanningProblem, rng: np.random.Generator):
        """The compiled search, seeded by one draw of ``rng``: ``(controls or None,
        iterations)``."""
        seed = int(rng.integers(2**31 - 1))
        c, d, o = self._compiled, self.dynamics, self.options
        i, j = problem.position_indices
        solved, iterations, goal_node, parent, control, hold = rrt_kernel_for(c.function)(
            c.params, problem.x_init, *problem.world, *problem.goal_arrays,
            *(part.copy() for part in problem.tube), d.control_lower,
            d.control_upper, d.state_lower, d.state_upper, self.sampler.lower,
            self.sampler.upper, self.metric.weights, self.metric.wrap,
            self.metric.step_time_weight(d.dt), i, j, o.max_iterations,
            o.goal_bias,
            o.hold_steps[0], o.hold_steps[1], o.goal_check == "every-step", seed,
        )
        if not solved:
            return None, int(iterations)
        chain = []
        node = goal_node
        while node > 0:
            chain.append(node)
            node = parent[node]
        chain.reverse()
        return np.repeat(control[chain], hold[chain], axis=0), int(iterations)

    def describe(self) -> dict:
        return {"name": self.name, **omit_defaults(self.options)}


PLANNERS.register(Kind(RRTOptions, RRTPlanner))
