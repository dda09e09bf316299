"""The dynamics-and-clearance constraint of the trajectory optimizer, in analytic numpy.

The optimizer holds each control for ``h`` steps of ``dt`` ("segments"); its decision
variables are the knot states at segment boundaries and one control per segment. The states in
between are rolled out from the knot through the model's batched
:meth:`~cct_drake.dynamics.Dynamics.step_with_jacobians`, chaining the per-step Jacobians, so
every ``dt`` state is still constrained to the free set while the solver sees ``h`` times fewer
variables.

One :class:`SegmentGroupConstraint` covers ``G`` consecutive segments: its variables are
``[x_k0, u_k0, x_k0+1, u_k0+1, ..., x_k1]`` and its rows are

* the ``G * n`` shooting defects ``F_h(x_k, u_k) - x_{k+1}`` (equal to zero),
* the clearance terms of :func:`cct_drake.geometry.clearance_terms` of every rolled-out
  state's tube (four walls and one term per obstacle: the tube's segment and slope already
  applied), each bounded below by the tube's offset at that step plus ``eps``; for the
  group's *active* shapes only: shapes far from the group's states are left out, which
  is what keeps the solver fast (see :func:`near_shapes`; the planner re-solves with more
  shapes when the re-rolled plan violates a left-out one),
* finite state bounds of every rolled-out state.

Values and Jacobians come from one vectorised pass over the group's segments (``h`` batched
model calls of batch ``G``); the Jacobian is wrapped into Drake ``AutoDiffXd`` outputs with
``InitializeAutoDiff``. pydrake hands a Python constraint dense derivatives over all of its
variables, so the group size trades Python-call overhead against dense-Jacobian size.
"""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

from cct_drake import geometry
from cct_drake.dynamics import Dynamics
from cct_drake.dynamics.base import batched_identity
from cct_drake.problems import PlanningProblem


def drake_call(evaluate, z):
    """Call ``evaluate(z) -> (values, jacobian)`` the way Drake calls a constraint: floats in,
    values out; ``AutoDiffXd`` in, the values with their chained derivatives out."""
    if z.dtype != object:
        return evaluate(np.asarray(z, dtype=float))[0]
    values, jac = evaluate(ExtractValue(z).ravel())
    return InitializeAutoDiff(values, jac @ ExtractGradient(z))


class SegmentGroupConstraint:
    """Defects, clearances and state bounds of segments ``k0 .. k1 - 1``.

    Parameters
    ----------
    dynamics : Dynamics
        Model providing ``step_with_jacobians``.
    problem : PlanningProblem
        Supplies the geometry and the tube (its offsets bound the rows, see :meth:`bounds`).
    k0, k1 : int
        First and one-past-last segment of the group.
    hold_steps : int
        Steps ``h`` of ``dt`` per segment.
    eps : float
        Extra margin added to every clearance and state-bound row (see :meth:`bounds`).
    shapes : numpy.ndarray of int
        Indices of the constrained clearance terms (columns of
        :meth:`PlanningProblem.clearance_terms
        <cct_drake.problems.PlanningProblem.clearance_terms>`: walls, circles, polygons, the
        workspace polygon), ascending; only these shapes are evaluated.
    """

    def __init__(self, dynamics: Dynamics, problem: PlanningProblem, k0: int, k1: int,
                 hold_steps: int, eps: float, shapes: np.ndarray):
        self.dynamics = dynamics
        self.k0, self.k1, self.h, self.eps = k0, k1, hold_steps, eps
        self.problem = problem
        self.shapes = problem.select(shapes)
        self.pos = list(problem.position_indices)
        self.start = problem.start
        self.tube = problem.tube.at(self.steps().ravel())
        self.finite = np.flatnonzero(np.isfinite(dynamics.state_lower)
                                     | np.isfinite(dynamics.state_upper))
        n, m = dynamics.state_dim, dynamics.control_dim
        self.n, self.m, self.g = n, m, k1 - k0
        self.n_terms = len(shapes)
        self.n_vars = self.g * (n + m) + n
        self.evaluations = 0

    @property
    def n_rows(self) -> int:
        return self.g * (self.n + self.h * (self.n_terms + len(self.finite)))

    def steps(self) -> np.ndarray:
        """Time step of every rolled-out state, shape ``(G, h)``."""
        k = np.arange(self.k0, self.k1)[:, None]
        return k * self.h + np.arange(1, self.h + 1)[None, :]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Row bounds: defects ``= 0``; clearance ``>= m_t + eps``; state bounds shrunk by eps.

        ``eps`` absorbs the solver's constraint tolerance (SNOPT returns points that violate
        constraints by up to ~1e-5), so that the re-rolled controls, not only the solver's
        knots, satisfy the tightened problem.
        """
        g, n, h = self.g, self.n, self.h
        offsets = self.tube.offsets.reshape(g, h)
        clear_lb = np.repeat((offsets + self.eps)[..., None], self.n_terms, axis=2)
        lo = self.dynamics.state_lower[self.finite] + self.eps
        hi = self.dynamics.state_upper[self.finite] - self.eps
        lower = np.concatenate([np.zeros(g * n), clear_lb.ravel(),
                                np.broadcast_to(lo, (g, h, len(lo))).ravel()])
        upper = np.concatenate([np.zeros(g * n), np.full(clear_lb.size, np.inf),
                                np.broadcast_to(hi, (g, h, len(hi))).ravel()])
        return lower, upper

    def evaluate(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Row values ``(n_rows,)`` and their Jacobian ``(n_rows, n_vars)`` at ``z``."""
        self.evaluations += 1
        g, n, m, h = self.g, self.n, self.m, self.h
        seg = z[:-n].reshape(g, n + m)
        x, u = seg[:, :n], seg[:, n:]
        x_next = np.concatenate([seg[1:, :n], z[None, -n:]])
        dx = batched_identity(g, n)
        du = np.zeros((g, n, m))
        states = np.empty((g, h, n))
        d_states = np.empty((g, h, n, n + m))
        for j in range(h):
            x, a, b = self.dynamics.step_with_jacobians(x, u)
            dx = a @ dx
            du = a @ du + b
            states[:, j] = x
            d_states[:, j, :, :n] = dx
            d_states[:, j, :, n:] = du
        points = states[..., self.pos].reshape(-1, 2)
        terms, grads = self.problem.clearance_terms(points, self.tube, self.shapes)
        # d term / d (x_k, u_k) = d term / d p  @  d p / d (x_k, u_k)
        d_pos = d_states[:, :, self.pos, :].reshape(g * h, 2, n + m)
        d_terms = (grads @ d_pos).reshape(g, h * self.n_terms, n + m)
        d_bounds = d_states[:, :, self.finite, :].reshape(g, h * len(self.finite), n + m)

        values = np.concatenate([(x - x_next).ravel(), terms.ravel(),
                                 states[..., self.finite].ravel()])
        jac = np.zeros((self.n_rows, self.n_vars))
        n_clear = h * self.n_terms
        n_bound = h * len(self.finite)
        off_clear, off_bound = g * n, g * n + g * n_clear
        for s in range(g):
            cols = slice(s * (n + m), (s + 1) * (n + m))
            jac[s * n:(s + 1) * n, cols] = d_states[s, -1]
            nxt = (s + 1) * (n + m)
            jac[s * n:(s + 1) * n, nxt:nxt + n] -= np.eye(n)
            jac[off_clear + s * n_clear:off_clear + (s + 1) * n_clear, cols] = d_terms[s]
            jac[off_bound + s * n_bound:off_bound + (s + 1) * n_bound, cols] = d_bounds[s]
        return values, jac

    def __call__(self, z):
        """Drake's entry point: float or ``AutoDiffXd`` arrays in, the same kind out."""
        return drake_call(self.evaluate, z)


def near_shapes(problem: PlanningProblem, states: np.ndarray, n_knots: int, hold_steps: int,
                group: int, distance: float) -> np.ndarray:
    """Which shapes each constraint group must constrain, judged on a trajectory.

    A shape is active for a group when, at some step of the group, its clearance term at
    ``states`` is below ``distance`` plus the step's offset.

    Parameters
    ----------
    states : numpy.ndarray, shape (T' + 1, n)
        A trajectory (the initial guess, or a re-rolled solution); steps past its end use its
        last state.
    n_knots, hold_steps, group : int
        Segments, steps per segment and segments per group of the program.
    distance : float
        Activation distance in workspace units.

    Returns
    -------
    numpy.ndarray of bool, shape (n_groups, n_shapes)
        Columns as :meth:`PlanningProblem.clearance_terms
        <cct_drake.problems.PlanningProblem.clearance_terms>`.
    """
    n_steps = n_knots * hold_steps
    t = np.arange(1, n_steps + 1)
    points = problem.positions(states[np.minimum(t, len(states) - 1)])
    terms, _ = problem.clearance_terms(points, problem.tube.at(t))
    near = terms < distance + problem.tube.offsets[t][:, None]
    steps_per_group = group * hold_steps
    n_groups = -(-n_knots // group)
    return np.array([near[g * steps_per_group:(g + 1) * steps_per_group].any(axis=0)
                     for g in range(n_groups)])


def add_segment_groups(prog, dynamics: Dynamics, problem: PlanningProblem, x, u,
                       hold_steps: int, eps: float, group: int,
                       active: np.ndarray) -> list[SegmentGroupConstraint]:
    """Add to ``prog`` one :class:`SegmentGroupConstraint` per ``group`` segments of the knot
    variables ``x`` ``(K + 1, n)`` and ``u`` ``(K, m)``, each on its ``active`` shapes (one
    row of ``active`` per group); returns them in order."""
    n_knots = len(u)
    constraints = []
    for k0 in range(0, n_knots, group):
        k1 = min(k0 + group, n_knots)
        shapes = np.flatnonzero(active[k0 // group])
        con = SegmentGroupConstraint(dynamics, problem, k0, k1, hold_steps, eps, shapes)
        lower, upper = con.bounds()
        variables = np.concatenate([np.hstack([x[k0:k1], u[k0:k1]]).ravel(), x[k1]])
        prog.AddConstraint(con, lower, upper, variables, description=f"segments {k0}-{k1 - 1}")
        constraints.append(con)
    return constraints


def add_goal_constraint(prog, problem: PlanningProblem, n_steps: int, p_end,
                        eps: float) -> None:
    """Add to ``prog`` the terminal constraint on the end position variables ``p_end``: the
    tube at ``T = n_steps`` inside the goal, ``eps`` to spare."""
    goal_radius = problem.tube.goal_radius(problem.goal.radius, n_steps) - eps
    ends = problem.tube.segment_ends(n_steps)
    if problem.goal_region is not None:
        prog.AddConstraint(GoalRegionConstraint(problem, n_steps),
                           [problem.tube.offsets[n_steps] + eps], [np.inf], p_end,
                           description="goal")
    elif ends:
        for end in ends:
            prog.AddConstraint(GoalConstraint(problem, n_steps, end), [-np.inf],
                               [goal_radius], p_end, description="goal")
    else:
        # ||p_T - g||^2 <= r^2, as 0.5 p' (2I) p - 2 g'p <= r^2 - g'g
        g = np.asarray(problem.goal.center)
        prog.AddQuadraticConstraint(2 * np.eye(2), -2 * g, -np.inf,
                                    goal_radius**2 - g @ g, p_end)


class GoalRegionConstraint:
    """The terminal tube's least inside distance to a polygon goal
    (:func:`geometry.goal_region_term`), bounded below by the offset ``m_T`` plus ``eps``."""

    def __init__(self, problem: PlanningProblem, step: int):
        self.region = problem.goal_region
        self.start = problem.start
        self.tube = problem.tube.at(step)

    def evaluate(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The value ``(1,)`` and its gradient ``(1, 2)`` at position ``p``."""
        value, grad = geometry.goal_region_term(p, self.start, self.tube, self.region)
        return np.array([value]), grad[None, :]

    def __call__(self, z):
        """Drake's entry point: float or ``AutoDiffXd`` arrays in, the same kind out."""
        return drake_call(self.evaluate, z)


class GoalConstraint:
    """How far one end of the terminal tube's segment reaches from the goal's centre.

    :func:`geometry.goal_reach` of the terminal position ``p``, bounded above by the tightened
    goal's radius ``r - m_T``: the ball at that end of the tube lies in the goal.
    """

    def __init__(self, problem: PlanningProblem, step: int, end: int):
        self.goal = problem.goal_array
        self.start = problem.start
        self.tube = problem.tube.at(step)
        self.end = end

    def evaluate(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The value ``(1,)`` and its gradient ``(1, 2)`` at position ``p``."""
        value, grad = geometry.goal_reach(p, self.start, self.tube, self.goal, self.end)
        return np.array([value]), grad[None, :]

    def __call__(self, z):
        """Drake's entry point: float or ``AutoDiffXd`` arrays in, the same kind out."""
        return drake_call(self.evaluate, z)
