"""Trajectory optimization on the nominal model with Drake's ``MathematicalProgram``.

Direct multiple shooting at the model's ``dt`` with each control held for ``hold_steps`` steps
(see :mod:`cct_drake.planners._transcription`): the decision variables are the knot states
``x_0, x_h, ..., x_T`` and the controls ``u_0 .. u_{K-1}`` (``T = K h``), and the constraints
are

* ``x_0 = x_init``, control bounds and finite state bounds;
* shooting defects ``x_{(k+1)h} = F_h(x_{kh}, u_k)`` (``h`` nominal steps);
* for every ``dt`` state ``t`` and every shape, the shape's clearance term of the state's
  tube (:func:`~cct_drake.geometry.clearance_terms`: the signed distance of the tube's ball or
  capsule to each obstacle and each wall, less its radius) ``>= eps``. Only shapes within
  ``active_distance`` of the initial guess (per group of segments) are constrained; if the
  re-rolled solution violates a left-out shape, the program is rebuilt with the shapes near
  the solution and solved again from it (at most ``max_rounds`` programs);
* terminal: ``||p_T - g||^2 <= (r_g - m_T - eps)^2`` when the tube at ``T`` is one ball of
  radius ``m_T`` (a convex quadratic constraint), else, for each end of the tube's segment,
  its reach from the goal's centre (:func:`~cct_drake.geometry.goal_reach`) ``<= r_g - m_T -
  eps``; for a goal polygon, the tube's least inside distance to it
  (:func:`~cct_drake.geometry.goal_region_term`) ``>= m_T + eps``.

``eps`` (default 1e-3 workspace units) is a small extra margin over the problem's own: solvers
return points that violate constraints by up to their feasibility tolerance (SNOPT ~1e-5), and
the plan's controls, re-rolled through the model, must satisfy the problem exactly.

The optimizer's states are never trusted: after solving, the controls are re-rolled through
the nominal model and checked with :meth:`Planner.verified`; a plan that fails is reported as
``FAILED`` with ``info["verification_failed"] = True``, and ``info["rejected_solutions"]``
counts the solver solutions rejected this way (including those a fallback hid). A result's
``iterations`` are the solver's function evaluations (pydrake does not report SNOPT's
iteration count).

:meth:`TrajoptPlanner.build` makes the program (exposed as :attr:`TrajoptProgram.prog`, with
the knot variables, so that costs and constraints can be added) and :meth:`TrajoptPlanner.solve`
solves it; :meth:`TrajoptPlanner.plan` does both from a straight-line initial guess and
:meth:`TrajoptPlanner.plan_from` from any guess (see :mod:`cct_drake.planners.seeded`).
This module (about 430 lines) is the one job of building and solving a program; the
constraints it adds live in :mod:`~cct_drake.planners._transcription` and its options in
:mod:`~cct_drake.planners.trajopt_options`.

Example
-------
Build the program, look at its knots, solve it (an obstacle lies on the straight line):

>>> import numpy as np
>>> from cct_drake.dynamics import Dubins
>>> from cct_drake.problems import Circle, PlanningProblem, Workspace
>>> problem = PlanningProblem(Workspace(0, 0, 25, 25), (Circle((11.0, 12.0), 2.0),),
...                           np.array([2.0, 12.5, 0.0]), Circle((20.0, 12.5), 3.0), 400)
>>> planner = TrajoptPlanner(Dubins())
>>> program = planner.build(problem, straight_line_guess(problem, planner.dynamics, 1.0))
>>> program.knot_states.shape, program.knot_controls.shape, program.n_steps
((19, 3), (18, 1), 180)
>>> result = planner.solve(program)
>>> result.found, problem.solved_by(result.nominal_states)
(True, True)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from pydrake.solvers import IpoptSolver, MathematicalProgram, SnoptSolver, SolverOptions

from cct_drake.dynamics import Dynamics
from cct_drake.planners._transcription import (
    add_goal_constraint,
    add_segment_groups,
    near_shapes,
)
from cct_drake.planners.base import InitialGuess, Planner, PlanResult, PlanStatus
from cct_drake.planners.trajopt_options import TrajoptOptions
from cct_drake.problems import Circle, PlanningProblem, Workspace

__all__ = ["InitialGuess", "SolveOutcome", "TrajoptOptions", "TrajoptPlanner",
           "TrajoptProgram", "straight_line_guess"]

@dataclass(eq=False)
class TrajoptProgram:
    """A built program and its placeholders.

    Attributes
    ----------
    prog : pydrake.solvers.MathematicalProgram
        Add costs or constraints here before :meth:`TrajoptPlanner.solve`.
    knot_states : numpy.ndarray of Variable, shape (K + 1, n)
        ``x_{k h}`` for ``k = 0 .. K``.
    knot_controls : numpy.ndarray of Variable, shape (K, m)
        Control held over steps ``k h .. (k + 1) h - 1``.
    hold_steps : int
    problem : PlanningProblem
    constraints : list of SegmentGroupConstraint
    active : numpy.ndarray of bool, shape (n_groups, n_shapes)
        Constrained shapes per group (see :func:`near_shapes`).
    build_time_s : float
    """

    prog: MathematicalProgram
    knot_states: np.ndarray
    knot_controls: np.ndarray
    hold_steps: int
    problem: PlanningProblem
    constraints: list = field(default_factory=list)
    active: np.ndarray | None = None
    build_time_s: float = 0.0

    @property
    def n_steps(self) -> int:
        """Number ``T`` of ``dt`` steps of the plan."""
        return len(self.knot_controls) * self.hold_steps


@dataclass(frozen=True, eq=False)
class SolveOutcome:
    """What solving a built program gives (:meth:`TrajoptPlanner.solve_outcome`).

    Attributes
    ----------
    result : PlanResult
        The verified plan, or the failure with its reason.
    last_solution : InitialGuess or None
        The last solver solution's controls (clipped, held) and their nominal re-rollout,
        verified or not; None when the solver raised every time. A next round is built from
        it (:meth:`TrajoptPlanner.plan_from`).
    """

    result: PlanResult
    last_solution: InitialGuess | None


class _Attempt(NamedTuple):
    """One solver call: the re-rolled solution, whether it verified, the solver's point."""

    solution: InitialGuess
    verified: bool
    x: np.ndarray


def straight_line_guess(problem: PlanningProblem, dynamics: Dynamics, speed: float
                        ) -> InitialGuess:
    """Positions on the segment from the start to the goal centre, at ``speed``.

    ``T`` is the travel time at ``speed`` (at least one step, at most the horizon). The other
    state coordinates keep their initial values, except that a model with a heading
    (``Dynamics.heading_index``, the Dubins car's third coordinate) faces along the segment;
    controls are the middle of their bounds.
    """
    start = problem.positions(problem.x_init)
    goal = np.asarray(problem.goal.center)
    distance = float(np.linalg.norm(goal - start))
    n_steps = int(np.clip(math.ceil(distance / (speed * dynamics.dt)), 1, problem.horizon))
    s = np.linspace(0.0, 1.0, n_steps + 1)[:, None]
    states = np.repeat(problem.x_init[None], n_steps + 1, axis=0)
    states[:, list(problem.position_indices)] = start + s * (goal - start)
    h = dynamics.heading_index
    if h is not None and distance > 0:
        heading = math.atan2(*(goal - start)[::-1])
        # the representative of the line's direction nearest the initial heading
        theta0 = problem.x_init[h]
        states[1:, h] = theta0 + (heading - theta0 + math.pi) % (2 * math.pi) - math.pi
    return InitialGuess(states, np.repeat(dynamics.control_mid[None], n_steps, axis=0))


class TrajoptPlanner(Planner):
    """Direct multiple shooting with held controls, solved by SNOPT or IPOPT."""

    name = "trajopt"
    deterministic = True

    def __init__(self, dynamics: Dynamics, options: TrajoptOptions | None = None):
        super().__init__(dynamics)
        self.options = options or TrajoptOptions()
        self._solver, self._solver_options = self._make_solver()

    # ------------------------------------------------------------------ building
    def build(self, problem: PlanningProblem, initial_guess: InitialGuess,
              active: np.ndarray | None = None) -> TrajoptProgram:
        """The program for ``problem`` with ``T`` from the guess's length (rounded up to ``h``).

        ``active`` (bool, ``(n_groups, n_shapes)``) chooses the constrained shapes per group;
        by default those within ``active_distance`` of the guess.

        Raises
        ------
        ValueError
            If the guess has the wrong shape, or the goal is empty at the chosen ``T``.
        """
        start = time.perf_counter()
        d, o = self.dynamics, self.options
        guess_x, guess_u, n_knots = self._checked_guess(problem, initial_guess)
        prog = MathematicalProgram()
        x = prog.NewContinuousVariables(n_knots + 1, d.state_dim, "x")
        u = prog.NewContinuousVariables(n_knots, d.control_dim, "u")
        self._add_bounds(prog, problem, x, u)
        if active is None:
            active = near_shapes(problem, guess_x, n_knots, o.hold_steps,
                                 o.segments_per_constraint, o.active_distance)
        constraints = add_segment_groups(prog, d, problem, x, u, o.hold_steps, o.eps,
                                         o.segments_per_constraint, active)
        add_goal_constraint(prog, problem, n_knots * o.hold_steps,
                            x[n_knots, list(problem.position_indices)], o.eps)
        self._add_cost(prog, problem, x, u)
        self._set_guess(prog, x, u, guess_x, guess_u)
        return TrajoptProgram(prog, x, u, o.hold_steps, problem, constraints, active,
                              time.perf_counter() - start)

    def _checked_guess(self, problem: PlanningProblem, initial_guess: InitialGuess):
        """The guess's states ``(T+1, n)`` and controls ``(T, m)`` as floats, and the number of
        knots ``K`` (``T`` rounded up to ``h``, within the horizon); see :meth:`build`."""
        d, o = self.dynamics, self.options
        n, m, h = d.state_dim, d.control_dim, o.hold_steps
        guess_x = np.asarray(initial_guess.states, dtype=float)
        guess_u = np.asarray(initial_guess.controls, dtype=float)
        if guess_x.ndim != 2 or guess_x.shape[1] != n or guess_u.shape != (len(guess_x) - 1, m):
            raise ValueError(f"initial guess needs states (T+1, {n}) and controls (T, {m})")
        n_knots = min(max(1, math.ceil(len(guess_u) / h)), problem.horizon // h)
        if n_knots < 1:
            raise ValueError(f"horizon {problem.horizon} is shorter than hold_steps {h}")
        if problem.goal_room()[n_knots * h] - o.eps <= 0:
            raise ValueError(f"the tightened goal is empty at T = {n_knots * h}")
        return guess_x, guess_u, n_knots

    def _add_bounds(self, prog: MathematicalProgram, problem: PlanningProblem, x, u) -> None:
        """``x_0 = x_init``, the control bounds and the finite state bounds (``eps`` inside)."""
        d, eps, n_knots = self.dynamics, self.options.eps, len(u)
        prog.AddBoundingBoxConstraint(problem.x_init, problem.x_init, x[0])
        prog.AddBoundingBoxConstraint(np.tile(d.control_lower, n_knots),
                                      np.tile(d.control_upper, n_knots), u.ravel())
        lo, hi = d.state_lower + eps, d.state_upper - eps
        if np.any(np.isfinite(lo) | np.isfinite(hi)):
            prog.AddBoundingBoxConstraint(np.tile(lo, n_knots), np.tile(hi, n_knots),
                                          x[1:].ravel())

    def _add_cost(self, prog: MathematicalProgram, problem: PlanningProblem, x, u) -> None:
        """The ``cost`` option's: the control effort ``sum h dt ||u_k||^2`` or the length of
        the polyline through the knot positions."""
        d, h, size = self.dynamics, self.options.hold_steps, u.size
        if self.options.cost == "control-effort":
            prog.AddQuadraticCost(2 * h * d.dt * np.eye(size), np.zeros(size), u.ravel(),
                                  is_convex=True)
        else:
            positions = x[:, list(problem.position_indices)]
            prog.AddCost(_polyline_length, positions.ravel())

    def _set_guess(self, prog: MathematicalProgram, x, u, guess_x: np.ndarray,
                   guess_u: np.ndarray) -> None:
        """The solver's start: knot states read off the guess, controls averaged over each
        segment (the guess's last control held to fill a short guess)."""
        d, h = self.dynamics, self.options.hold_steps
        n_knots, m = u.shape
        n_steps = n_knots * h
        idx = np.minimum(np.arange(n_knots + 1) * h, len(guess_u))
        pad = n_steps - len(guess_u)
        filler = guess_u[-1:] if len(guess_u) else d.control_mid[None]
        held = np.concatenate([guess_u, np.repeat(filler, max(pad, 0), axis=0)])[:n_steps]
        u0 = np.clip(held.reshape(n_knots, h, m).mean(axis=1), d.control_lower, d.control_upper)
        prog.SetInitialGuess(x, guess_x[idx])
        prog.SetInitialGuess(u, u0)

    # ------------------------------------------------------------------ solving
    def _make_solver(self):
        """The solver and its options (they depend only on :attr:`options`)."""
        o = self.options
        solver = SnoptSolver() if o.solver == "snopt" else IpoptSolver()
        options = SolverOptions()
        sid = solver.solver_id()
        if o.solver == "snopt":
            options.SetOption(sid, "Major feasibility tolerance", o.feasibility_tolerance)
            options.SetOption(sid, "Major optimality tolerance", o.optimality_tolerance)
            options.SetOption(sid, "Major iterations limit", o.max_iterations)
            # The analytic Jacobians are tested against finite differences in the test suite;
            # SNOPT's own check at every solve costs evaluations.
            options.SetOption(sid, "Verify level", -1)
            if o.time_limit_s is not None:
                # SNOPT ignores "Time limit" unless timing is switched on.
                options.SetOption(sid, "Timing level", 3)
                options.SetOption(sid, "Time limit", o.time_limit_s)
        else:
            options.SetOption(sid, "tol", o.optimality_tolerance)
            options.SetOption(sid, "constr_viol_tol", o.feasibility_tolerance)
            options.SetOption(sid, "max_iter", o.max_iterations)
            options.SetOption(sid, "print_level", 0)
            if o.time_limit_s is not None:
                options.SetOption(sid, "max_cpu_time", o.time_limit_s)
        return solver, options

    def solve(self, program: TrajoptProgram) -> PlanResult:
        """Solve a built program; re-roll and verify its controls. Never raises.

        With ``feasibility_first``, a copy of the program without its costs is solved first;
        the program itself is then solved from that feasible point, and if that second solve
        does not give verified controls the feasible plan is returned
        (``info["phase"]`` says which).
        """
        return self.solve_outcome(program).result

    def solve_outcome(self, program: TrajoptProgram) -> SolveOutcome:
        """:meth:`solve`, with the last solver solution kept for a next round."""
        start = time.perf_counter()
        info = {"solver": self.options.solver, "hold_steps": program.hold_steps,
                "n_knots": len(program.knot_controls), "verification_failed": False}
        guess = best = last = None
        if self.options.feasibility_first:
            feasibility = program.prog.Clone()
            for cost in feasibility.GetAllCosts():
                feasibility.RemoveCost(cost)
            attempt = self._attempt(feasibility, program, None, info)
            last = None if attempt is None else attempt.solution
            if attempt is None or not attempt.verified:
                return SolveOutcome(self._result(PlanStatus.FAILED, program, start, info), last)
            info["phase"] = "feasibility"
            best, guess = attempt, attempt.x
        attempt = self._attempt(program.prog, program, guess, info)
        if attempt is not None:
            last = attempt.solution
            if attempt.verified:
                best = attempt
                info["phase"] = "optimality"
        if best is None:
            return SolveOutcome(self._result(PlanStatus.FAILED, program, start, info), last)
        info.pop("reason", None)
        info["verification_failed"] = False
        result = self._result(PlanStatus.SOLVED, program, start, info, best.solution.controls,
                              best.solution.states)
        return SolveOutcome(result, last)

    def _attempt(self, prog, program: TrajoptProgram, guess, info: dict) -> _Attempt | None:
        """One solve of ``prog`` from ``guess``, re-rolled and verified; None if it raised.

        When the solution does not verify, ``info`` gets the reason (and
        ``verification_failed`` when the solver claimed convergence).
        """
        try:
            result = self._solver.Solve(prog, guess, self._solver_options)
        except RuntimeError as err:  # a solver error is a reported status
            info["reason"] = f"solver raised: {err}"
            return None
        info["solution_result"] = result.get_solution_result().name
        info["converged"] = result.is_success()
        knots = np.atleast_2d(result.GetSolution(program.knot_controls))
        knots = np.clip(knots.reshape(len(program.knot_controls), -1),
                        self.dynamics.control_lower, self.dynamics.control_upper)
        controls = np.repeat(knots, program.hold_steps, axis=0)
        states = self.dynamics.rollout(program.problem.x_init, controls)
        verified = self.solves(program.problem, controls, states)
        if not verified and not info["converged"]:
            info["reason"] = f"solver stopped ({info['solution_result']}) at an infeasible point"
        elif not verified:
            info["verification_failed"] = True
            info["rejected_solutions"] = info.get("rejected_solutions", 0) + 1
            info["reason"] = "re-rolled controls violate the problem (solver tolerance)"
        return _Attempt(InitialGuess(states, controls), verified, result.get_x_val())

    def _result(self, status, program, start, info, controls=None, states=None) -> PlanResult:
        # every group is evaluated once per solver evaluation
        evaluations = max((c.evaluations for c in program.constraints), default=0)
        info["evaluations"] = evaluations
        elapsed = program.build_time_s + time.perf_counter() - start
        return PlanResult(status, self.name, controls, states, elapsed, evaluations, info)

    # ------------------------------------------------------------------ planning
    def plan_from(self, problem: PlanningProblem, initial_guess: InitialGuess) -> PlanResult:
        """Build and solve from ``initial_guess``; never raises for a planning failure."""
        start = time.perf_counter()
        infeasible = self.infeasible(problem, start)
        if infeasible is not None:
            return infeasible
        try:
            program = self.build(problem, initial_guess)
        except ValueError as err:
            return PlanResult(PlanStatus.FAILED, self.name, info={"reason": str(err)},
                              planning_time_s=time.perf_counter() - start)
        o = self.options
        rejected = evaluations = 0
        for rounds in range(1, o.max_rounds + 1):
            outcome = self.solve_outcome(program)
            result = outcome.result
            rejected += result.info.get("rejected_solutions", 0)
            evaluations += result.iterations
            if not result.info["verification_failed"] or rounds == o.max_rounds:
                break
            last = outcome.last_solution
            n_knots = len(program.knot_controls)
            more = program.active | near_shapes(problem, last.states, n_knots,
                                                program.hold_steps, o.segments_per_constraint,
                                                o.active_distance)
            if not np.any(more & ~program.active):
                break  # nothing left out: a genuine tolerance failure
            program = self.build(problem, last, more)
        result.info["rounds"] = rounds
        # solver solutions whose re-rolled controls failed verification, and constraint
        # evaluations, over all rounds
        result.info["rejected_solutions"] = rejected
        result.info["evaluations"] = result.iterations = evaluations
        result.planning_time_s = time.perf_counter() - start
        return result

    def plan(self, problem: PlanningProblem, rng: np.random.Generator) -> PlanResult:
        """Optimise from :func:`straight_line_guess` (``rng`` is unused: deterministic)."""
        guess = straight_line_guess(problem, self.dynamics, self.options.line_speed)
        return self.plan_from(problem, guess)

    def identity(self) -> dict:
        """:meth:`Planner.identity`: the ``trajopt`` section's mapping, whose
        ``initial_guess`` says where a guess comes from (on its own, the straight line of
        :meth:`plan`)."""
        return {**super().identity(), "initial_guess": "straight-line"}

    def _warm_up(self) -> None:
        """Solve a tiny program: loading the solver and its compiled helpers (~1 s in a fresh
        process, milliseconds after) is then kept out of every reported planning time, and
        processes forked afterwards inherit it."""
        d = self.dynamics
        x_init = np.zeros(d.state_dim)
        finite = np.isfinite(d.state_lower) & np.isfinite(d.state_upper)
        x_init[finite] = 0.5 * (d.state_lower[finite] + d.state_upper[finite])
        x_init[list(d.position_indices)] = 1.0
        horizon = self.options.hold_steps
        problem = PlanningProblem(Workspace(-50, -50, 50, 50), (Circle((40.0, 40.0), 1.0),),
                                  x_init, Circle((1.0, 1.0), 10.0), horizon)
        guess = InitialGuess(np.repeat(x_init[None], horizon + 1, axis=0),
                             np.repeat(d.control_mid[None], horizon, axis=0))
        self.plan_from(problem, guess)


def _polyline_length(z):
    """Length of the polyline through knot positions ``z = [p_0, p_1, ...]`` (flattened).

    Works on floats and AutoDiffXd alike; a tiny floor inside the square root keeps it smooth
    where two knots coincide.
    """
    p = z.reshape(-1, 2)
    diff = p[1:] - p[:-1]
    return np.sum([(a * a + b * b + 1e-9) ** 0.5 for a, b in diff])
