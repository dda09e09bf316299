"""OMPL's control-based planners as backends behind the package's :class:`Planner` interface.

``make_ompl_planner(name, dynamics, options)`` returns a planner that solves the (tightened)
problem it is given with one of OMPL's ``ompl.control`` planners and returns controls; like
every planner here it rolls them out through the nominal model's numpy ``rollout`` and checks
the rollout against the problem (:meth:`Planner.verified`), so OMPL's own states are never
trusted. Needs the optional ``ompl`` package (``pip install -e ".[ompl]"``, OMPL 2.0.1).

Which planners work (measured with the OMPL 2.0.1 wheel's Python bindings)
-------------------------------------------------------------------------
``ompl-rrt`` (``oc.RRT``), ``ompl-kpiece`` (``oc.KPIECE1``) and ``ompl-est`` (``oc.EST``)
construct and solve. ``oc.PDST`` and ``oc.SST`` do not construct: their bindings define no
constructor ("no constructor defined!"); ``oc.LTLPlanner`` is not bound at all.
``oc.SyclopRRT`` and ``oc.SyclopEST`` construct (with a Python subclass of
``oc.GridDecomposition`` over the workspace) but solved none of two obstacle-free Dubins
problems in 50,000 iterations (5 s each; they spend their checks estimating free volumes from
100,000 samples), so they are left out. The bindings cannot return a planner's ``params()``,
so ``goal_bias`` reaches only ``oc.RRT`` (``setGoalBias``); the others keep OMPL's own 0.05
and any other value is refused.

Tightening inside OMPL, and why time is in the state
----------------------------------------------------
A per-step tube (time-normalized and displacement scores) needs each state's step index.
OMPL's control planners propagate a held control one step at a time
(``SpaceInformation::propagateWhileValid``) and ask the validity checker about every step's
state, so the step index is carried in the state: a compound space of the model's state
(``R^n``, weight 1) and the step (``R^1`` on ``[0, H]``, weight 0, so it takes no part in
OMPL's metric or its nearest-neighbour searches). The propagator advances it by one per step,
and the validity checker and the goal read it to apply the tube of that step — the package's
one clearance function (:func:`~cct_drake.geometry.point_tube_free_clearance`,
:func:`~cct_drake.geometry.point_tube_goal_clearance`, as the RRT kernel calls them). Checking
whole motions instead would need a motion validator that re-propagates every motion, doing
each step twice. The validity checker also enforces what OMPL does not: the model's state
bounds and the horizon (a state past step ``H`` is invalid). The goal tests a motion's end
state, as ``oc::RRT`` does and as our RRT's default ``goal_check: motion-end``.

The model's state lies in OMPL's state as it is, except that the angles the RRT's default
metric wraps are wrapped into ``[-π, π)`` after each step, which changes
no clearance and lets OMPL's Euclidean metric (unweighted, on the box of the workspace and the
model's sampling bounds) see headings as ours does. KPIECE1 explores a projection: the
planar position.

Budget, seeding, speed
----------------------
:class:`OMPLOptions` mirrors :class:`~cct_drake.planners.rrt.RRTOptions`: the iteration budget
(a termination condition that counts OMPL's checks, one per planner iteration), the goal bias
and the range of steps a control is held (``setMinMaxControlDuration``). OMPL seeds every
random generator it creates from one process-wide seed generator, so each call reseeds it
(``ompl.util.RNG.setSeed``) from the passed ``numpy`` generator before it builds anything:
the same generator state gives the same plan. The propagator and the validity checker call
the model's compiled step (``dynamics.compiled_step()``) and a compiled check on small
preallocated arrays; what remains is OMPL's cost of calling Python once per step. Measured
on Dubins at our RRT's budget by ``python experiments/bench.py --systems dubins
--no-throughput --ompl-problems 50`` (docs/speed.md § dubins_rrt_ompl holds the latest
record): our RRT is an order of magnitude faster than ``ompl-rrt`` and ``ompl-kpiece``, and
more than that against ``ompl-est``, at about the same success.

Why one module of about 410 lines: it is the proof that a planner is one file plus its
registration (its last lines); its parts (options, compiled
checks, OMPL's spaces, propagator and goal, the planner) serve only each other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import ClassVar

import numba as nb
import numpy as np

from cct_drake.bounds import STRICT, PositiveInt, PositiveIntRange, UnitInterval, check_fields
from cct_drake.dynamics import Dynamics
from cct_drake.geometry import point_tube_free_clearance, point_tube_goal_clearance
from cct_drake.planners.base import SearchPlanner
from cct_drake.planners.rrt import compiled_step_of
from cct_drake.planners.rrt_space import DistanceMetric, StateSampler
from cct_drake.polygon_distance import PolygonSet
from cct_drake.problems import PlanningProblem
from cct_drake.registry import PLANNERS as REGISTERED_PLANNERS
from cct_drake.registry import Kind

TWO_PI = 2 * math.pi

OMPL_DEFAULT_GOAL_BIAS = 0.05
"""The goal bias OMPL's planners use when it cannot be set from Python."""


PLANNERS = {
    "ompl-rrt": "RRT",
    "ompl-kpiece": "KPIECE1",
    "ompl-est": "EST",
}
"""Planner name -> OMPL control planner (its class in ``ompl.control``)."""

ob = oc = ou = None
"""OMPL's ``base``, ``control`` and ``util`` modules, bound by :func:`_load_ompl`: OMPL is an
optional dependency, so this module (and a config naming its planners) loads without it."""


def _load_ompl() -> None:
    """Import OMPL on first use; without it, one line saying how to install it."""
    global ob, oc, ou
    if oc is not None:
        return
    try:
        from ompl import base, control, util
    except ImportError:
        raise ImportError("the OMPL planners need the optional 'ompl' package: "
                          "pip install -e \".[ompl]\"") from None
    ob, oc, ou = base, control, util


@dataclass(frozen=True)
class OMPLOptions:
    """Options of an OMPL planner (those of :class:`~cct_drake.planners.rrt.RRTOptions`).

    Attributes
    ----------
    max_iterations : int
        Iteration budget: OMPL's termination condition is true after this many checks.
    goal_bias : float
        Probability of steering toward a goal sample (``oc.RRT`` only, see the module).
    hold_steps : tuple of int
        Inclusive range of the number of ``dt`` steps a control is held.
    """

    __pydantic_config__: ClassVar = STRICT
    name: ClassVar[str] = "ompl-rrt"

    max_iterations: PositiveInt = 2000
    goal_bias: UnitInterval = OMPL_DEFAULT_GOAL_BIAS
    hold_steps: PositiveIntRange = (1, 20)

    def __post_init__(self):
        check_fields(self)


@dataclass(frozen=True)
class OMPLKPIECEOptions(OMPLOptions):
    """The ``ompl-kpiece`` planner section (the options of :class:`OMPLOptions`)."""

    name: ClassVar[str] = "ompl-kpiece"


@dataclass(frozen=True)
class OMPLESTOptions(OMPLOptions):
    """The ``ompl-est`` planner section (the options of :class:`OMPLOptions`)."""

    name: ClassVar[str] = "ompl-est"


CONFIGS = (OMPLOptions, OMPLKPIECEOptions, OMPLESTOptions)
"""The planner sections, one per :data:`PLANNERS` entry (``OMPLOptions`` is ``ompl-rrt``'s);
each is registered below, built by :func:`ompl_planner`."""


@nb.njit(cache=True)
def _free(x, t, x_bounds, tube, start, box, circles, vertices, starts, bounds, region, pos_i,
          pos_j):
    """Whether state ``x (n,)`` at step ``t`` is within the bounds, the horizon and the
    tightened free set; ``tube`` is ``(4, H + 1)`` (offsets, slopes, back, front), the world
    as :attr:`PlanningProblem.world <cct_drake.problems.PlanningProblem.world>` gives it."""
    if t >= tube.shape[1]:
        return False
    for d in range(x.shape[0]):
        if x[d] < x_bounds[0, d] or x[d] > x_bounds[1, d]:
            return False
    return point_tube_free_clearance(x[pos_i], x[pos_j], start[0], start[1], tube[0, t],
                                     tube[1, t], tube[2, t], tube[3, t], box, circles,
                                     vertices, starts, bounds, region, 0.0) >= 0.0


@nb.njit(cache=True)
def _goal_gap(px, py, t, tube, start, goal, goal_region):
    """How far the tube at position ``(px, py)`` and step ``t`` is from the tightened goal
    (0 inside it): OMPL's distance to the goal."""
    c = point_tube_goal_clearance(px, py, start[0], start[1], tube[0, t], tube[1, t],
                                  tube[2, t], tube[3, t], goal, goal_region)
    return 0.0 if c >= 0.0 else -c


class _Search:
    """OMPL's objects for one problem: state and control spaces, propagator, validity
    checker, goal and planner, built after the seed is set (they draw from it)."""

    def __init__(self, planner: OMPLPlanner, problem: PlanningProblem):
        dynamics = planner.dynamics
        self.n, self.m, self.dt = dynamics.state_dim, dynamics.control_dim, dynamics.dt
        self.step = planner.step
        i, j = problem.position_indices
        self.i, self.j = i, j
        self.tube = np.ascontiguousarray(np.stack(problem.tube))
        self.start = np.ascontiguousarray(problem.start)
        self.world = problem.world
        self.goal, self.goal_region = problem.goal_arrays
        self.x_bounds = np.stack([dynamics.state_lower, dynamics.state_upper])
        self.wrap = frozenset(int(d) for d in np.flatnonzero(planner.metric.wrap))
        self.x, self.u, self.nxt = np.empty(self.n), np.empty(self.m), np.empty(self.n)
        self.space = self._state_space(problem, planner.sampler)
        self.si = oc.SpaceInformation(self.space, self._control_space(dynamics))
        self.si.setStateValidityChecker(self.valid)
        self.si.setStatePropagator(self.propagate)
        self.si.setPropagationStepSize(self.dt)
        self.si.setMinMaxControlDuration(*planner.options.hold_steps)
        self.si.setup()
        self.setup = oc.SimpleSetup(self.si)
        start = self.space.allocState()
        for d in range(self.n):
            start[0][d] = float(problem.x_init[d])
        start[1][0] = 0.0
        self.setup.setStartState(start)
        self.setup.setGoal(_goal_class()(self))
        self.setup.setPlanner(self._planner(planner.name, planner.options))

    def _state_space(self, problem: PlanningProblem, sampler: StateSampler):
        lo = sampler.lower.copy()
        hi = sampler.upper.copy()
        lo[[self.i, self.j]] = problem.box[:2]
        hi[[self.i, self.j]] = problem.box[2:]
        state = ob.RealVectorStateSpace(self.n)
        state.setBounds(_bounds(lo, hi))
        step = ob.RealVectorStateSpace(1)
        step.setBounds(_bounds([0.0], [float(problem.horizon)]))
        space = ob.CompoundStateSpace()
        space.addSubspace(state, 1.0)
        space.addSubspace(step, 0.0)
        space.registerDefaultProjection(ob.SubspaceProjectionEvaluator(
            space, 0, ob.RealVectorOrthogonalProjectionEvaluator(state, [self.i, self.j])))
        return space

    def _control_space(self, dynamics: Dynamics):
        controls = oc.RealVectorControlSpace(self.space, self.m)
        controls.setBounds(_bounds(dynamics.control_lower, dynamics.control_upper))
        return controls

    def _planner(self, name: str, options: OMPLOptions):
        planner = getattr(oc, PLANNERS[name])(self.si)
        if name == "ompl-rrt":
            planner.setGoalBias(options.goal_bias)
        return planner

    # OMPL's callbacks, called once per propagation step: keep them lean.
    def valid(self, state) -> bool:
        values, x = state[0], self.x
        for d in range(self.n):
            x[d] = values[d]
        return _free(x, int(state[1][0]), self.x_bounds, self.tube, self.start, *self.world,
                     self.i, self.j)

    def propagate(self, start, control, duration, result) -> None:
        # OMPL calls this once per propagation step (setPropagationStepSize(dt)), so
        # ``duration`` is always one dt: one compiled step, angles wrapped on Python floats.
        values, x, u, nxt = start[0], self.x, self.u, self.nxt
        for d in range(self.n):
            x[d] = values[d]
        for d in range(self.m):
            u[d] = control[d]
        self.step.function(x, u, self.step.params, nxt)
        out, wrap = result[0], self.wrap
        for d, value in enumerate(nxt.tolist()):
            out[d] = (value + math.pi) % TWO_PI - math.pi if d in wrap else value
        result[1][0] = start[1][0] + 1

    def goal_gap(self, state) -> float:
        values = state[0]
        return _goal_gap(values[self.i], values[self.j], int(state[1][0]), self.tube,
                         self.start, self.goal, self.goal_region)

    def release(self) -> None:
        """Drop the OMPL objects. They hold this search's callbacks (and the goal holds the
        search) from C++, a cycle Python's collector cannot see; without this every search
        would stay alive, and nanobind would list them as leaks at exit."""
        self.setup = self.si = self.space = None

    def solve(self, max_iterations: int) -> tuple[np.ndarray | None, int]:
        """Controls ``(T, m)`` of an exact solution (or None) and the iterations used."""
        count = 0

        def budget_spent() -> bool:
            nonlocal count
            count += 1
            return count > max_iterations

        self.setup.solve(ob.PlannerTerminationCondition(budget_spent))
        iterations = min(count, max_iterations)
        if not self.setup.haveExactSolutionPath():
            return None, iterations
        path = self.setup.getSolutionPath()
        held = [round(d / self.dt) for d in path.getControlDurations()]
        controls = [np.repeat([[c[d] for d in range(self.m)]], k, axis=0)
                    for c, k in zip(path.getControls(), held, strict=True)]
        if not controls:
            return None, iterations
        return np.concatenate(controls), iterations


@cache
def _goal_class() -> type:
    """The goal region class (defined once OMPL is loaded: it subclasses OMPL's)."""

    class Goal(ob.GoalSampleableRegion):
        """The tightened goal disc at each state's step; samples put the position at its
        centre and the rest uniform in the sampling bounds (the RRT's goal bias)."""

        def __init__(self, search: _Search):
            super().__init__(search.si)
            # OMPL tests distance < threshold (strict); inside the goal the distance is 0.
            self.setThreshold(1e-300)
            self.search = search
            self.sampler = search.space.allocDefaultStateSampler()

        def distanceGoal(self, state) -> float:  # OMPL's virtual methods keep their names
            return self.search.goal_gap(state)

        def sampleGoal(self, state) -> None:
            self.sampler.sampleUniform(state)
            state[0][self.search.i] = float(self.search.goal[0])
            state[0][self.search.j] = float(self.search.goal[1])

        def maxSampleCount(self) -> int:
            return 1 << 30

    return Goal


def _bounds(lower, upper):
    bounds = ob.RealVectorBounds(len(lower))
    for d, (lo, hi) in enumerate(zip(lower, upper, strict=True)):
        bounds.setLow(d, float(lo))
        bounds.setHigh(d, float(hi))
    return bounds


def _seed_ompl(seed: int) -> None:
    """Reseed OMPL's process-wide seed generator; its complaint that generators already
    exist is silenced (each call builds its own, after this)."""
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(seed)
    ou.setLogLevel(level)


class OMPLPlanner(SearchPlanner):
    """An OMPL control planner on the nominal model; build it with :func:`make_ompl_planner`.

    Example
    -------
    The same generator state gives the same plan (OMPL is reseeded from it):

    >>> import numpy as np
    >>> from cct_drake.dynamics import Dubins
    >>> from cct_drake.problems import Circle, PlanningProblem, Workspace
    >>> open_field = PlanningProblem(Workspace(0, 0, 25, 25), (), np.array([2.0, 12.5, 0.0]),
    ...                              Circle((20.0, 12.5), 3.0), horizon=400)
    >>> kpiece = make_ompl_planner("ompl-kpiece", Dubins())
    >>> first, again = (kpiece.plan(open_field, np.random.default_rng(7)) for _ in range(2))
    >>> first.found, open_field.solved_by(first.nominal_states)
    (True, True)
    >>> np.array_equal(first.controls, again.controls)
    True
    """

    def __init__(self, name: str, dynamics: Dynamics, options: OMPLOptions | None = None):
        if name not in PLANNERS:
            raise ValueError(f"unknown OMPL planner {name!r}; choose one of {list(PLANNERS)}")
        options = options or OMPLOptions()
        if name != "ompl-rrt" and options.goal_bias != OMPL_DEFAULT_GOAL_BIAS:
            raise ValueError(f"{name}: goal_bias cannot be set through OMPL 2.0.1's Python "
                             f"bindings (it is {OMPL_DEFAULT_GOAL_BIAS}); omit it")
        _load_ompl()
        super().__init__(dynamics)
        self.name = name
        self.options = options
        self.step = compiled_step_of(dynamics)
        self.sampler = StateSampler.default(dynamics)
        self.metric = DistanceMetric.default(dynamics)

    def _warm_up(self) -> None:
        """Compile (or load) the compiled checks and step."""
        x = np.zeros(self.dynamics.state_dim)
        tube, box = np.zeros((4, 1)), np.array([-1.0, -1.0, 1.0, 1.0])
        _free(x, 0, np.stack([x - 1.0, x + 1.0]), tube, np.zeros(2), box, np.zeros((0, 3)),
              *PolygonSet.of([]), np.zeros((0, 2)), 0, 1)
        _goal_gap(0.0, 0.0, 0, tube, np.zeros(2), np.array([0.0, 0.0, 1.0]), np.zeros((0, 2)))
        self.step.function(x, np.zeros(self.dynamics.control_dim), self.step.params, x.copy())

    def search(self, problem: PlanningProblem, rng: np.random.Generator):
        """OMPL's search, seeded from ``rng``: ``(controls or None, iterations)``; OMPL's
        states wrap angles, so only the numpy rollout of its controls counts (:meth:`plan`)."""
        # OMPL refuses a seed of 0 and takes 32-bit seeds.
        _seed_ompl(int(rng.integers(1, 2**31 - 1)))
        level = ou.getLogLevel()
        ou.setLogLevel(ou.LogLevel.LOG_WARN)  # not OMPL's per-solve progress lines
        search = _Search(self, problem)
        try:
            return search.solve(self.options.max_iterations)
        finally:
            ou.setLogLevel(level)
            search.release()


def make_ompl_planner(name: str, dynamics: Dynamics,
                      options: OMPLOptions | None = None) -> OMPLPlanner:
    """The OMPL planner ``name`` (a key of :data:`PLANNERS`) on ``dynamics``."""
    return OMPLPlanner(name, dynamics, options)


for _options in CONFIGS:  # a section's name chooses the OMPL planner
    REGISTERED_PLANNERS.register(
        Kind(_options, lambda dynamics, options: make_ompl_planner(options.name, dynamics,
                                                                   options)))
