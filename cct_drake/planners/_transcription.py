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
* the clearance terms of :func:`cct_drake.geometry.free_clearance_terms` of every rolled-out
  state (four walls and one term per obstacle), less the margin's slope times the state's
  distance from the start, each bounded below by the step's margin offset; for
  the group's *active* shapes only: shapes far from the group's states are left out, which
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
        Indices of the constrained clearance terms (0-3 walls, ``4 + i`` obstacle ``i``),
        ascending; only these shapes are evaluated.
    """

    def __init__(self, dynamics: Dynamics, problem: PlanningProblem, k0: int, k1: int,
                 hold_steps: int, eps: float, shapes: np.ndarray):
        self.dynamics = dynamics
        self.k0, self.k1, self.h, self.eps = k0, k1, hold_steps, eps
        self.box = problem.box
        shapes = np.asarray(shapes, dtype=int)
        walls, obstacles = shapes[shapes < 4], shapes[shapes >= 4] - 4
        self.circles = problem.circles[obstacles]
        # columns of the active shapes among the terms of the walls and the active obstacles
        self.columns = np.concatenate([walls, 4 + np.arange(len(obstacles))])
        self.pos = list(problem.position_indices)
        self.start = problem.start
        self.offsets = problem.tube.offsets[self.steps()]
        steps = self.steps().ravel()
        self.slopes = problem.tube.slopes[steps][:, None]
        self.sloped = bool(np.any(self.slopes > 0))
        self.back = problem.tube.back[steps][:, None]
        self.front = problem.tube.front[steps][:, None]
        self.capsule = bool(np.any(self.back > 0) or np.any(self.front > 0))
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
        clear_lb = np.repeat((self.offsets + self.eps)[..., None], self.n_terms, axis=2)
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
        terms, grads = clearance_terms(points, self.start, self.back, self.front, self.box,
                                       self.circles, self.capsule)
        terms, grads = terms[:, self.columns], grads[:, self.columns]
        if self.sloped:
            offset = points - self.start
            dist = np.maximum(np.linalg.norm(offset, axis=1, keepdims=True), 1e-12)
            terms = terms - self.slopes * dist
            grads = grads - (self.slopes * offset / dist)[:, None, :]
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
    ``states`` is below ``distance`` plus the step's margin.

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
    numpy.ndarray of bool, shape (n_groups, 4 + k)
    """
    n_steps = n_knots * hold_steps
    t = np.arange(1, n_steps + 1)
    points = problem.positions(states[np.minimum(t, len(states) - 1)])
    terms, _ = clearance_terms(points, problem.start, problem.tube.back[t][:, None],
                               problem.tube.front[t][:, None], problem.box, problem.circles,
                               problem.tube.is_capsule)
    near = terms < distance + problem.margin_at(points, t)[:, None]
    steps_per_group = group * hold_steps
    n_groups = -(-n_knots // group)
    return np.array([near[g * steps_per_group:(g + 1) * steps_per_group].any(axis=0)
                     for g in range(n_groups)])


def clearance_terms(points, start, back, front, box, circles, capsule: bool):
    """Per-shape clearance terms of the tube at positions ``(N, 2)`` and their gradients.

    For a capsule the terms are those of the segment from ``a = p - back·δ`` to ``b = p +
    front·δ`` (``δ = p - start``; ``back`` and ``front`` broadcast as ``(N, 1)``); both ends
    are affine in ``p`` with scalar factors, so the gradient is ``(1 - back)·∂/∂a + (1 +
    front)·∂/∂b``. Otherwise they are the point terms.
    """
    if not capsule:
        return geometry.free_clearance_terms(points, box, circles)
    delta = points - start
    values, grad_a, grad_b = geometry.segment_clearance_terms(points - back * delta,
                                                              points + front * delta, box,
                                                              circles)
    return values, (1.0 - back)[..., None] * grad_a + (1.0 + front)[..., None] * grad_b


class GoalConstraint:
    """``||s + λ(p - s) - g|| + k·||p - s||`` of the terminal position ``p`` (``s`` the start).

    A point ``s + λ(p - s)`` of the tube's segment (``λ = 1 - back`` or ``1 + front``, ``λ = 1``
    for a ball) must lie ``r - m_T`` inside the goal disc, less the margin's slope ``k`` times
    the distance from the start: bounded above by ``r - m_T``.
    """

    def __init__(self, problem: PlanningProblem, factor: float, slope: float):
        self.goal = np.asarray(problem.goal.center, dtype=float)
        self.start = problem.start
        self.factor, self.slope = float(factor), float(slope)

    def evaluate(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The value ``(1,)`` and its gradient ``(1, 2)`` at position ``p``."""
        from_start = p - self.start
        to_goal = self.start + self.factor * from_start - self.goal
        n_goal = max(float(np.linalg.norm(to_goal)), 1e-12)
        n_start = max(float(np.linalg.norm(from_start)), 1e-12)
        value = n_goal + self.slope * n_start
        grad = self.factor * to_goal / n_goal + self.slope * from_start / n_start
        return np.array([value]), grad[None, :]

    def __call__(self, z):
        """Drake's entry point: float or ``AutoDiffXd`` arrays in, the same kind out."""
        return drake_call(self.evaluate, z)
