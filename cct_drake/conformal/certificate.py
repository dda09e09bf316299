"""The α-certificate of a plan (paper eq. ``alpha-certified``).

A control sequence is certified by a tube of radii ``r_t`` when the balls ``B(x̂_t, r_t)``
around its *nominal rollout* lie in the original free set for every ``t`` and the terminal ball
lies in the original goal set (for a capsule tube, the balls around every point of the
segment of :class:`~cct_drake.problems.Tube` at each ``x̂_t``). The rollout is recomputed
here from the controls through the nominal model; a planner's own state variables (an
optimizer's knots, say) are never trusted.

The free and goal sets are cylinders over planar sets, so a ball in the full state space lies
in them exactly when the disc of the same radius around the position does, i.e. when the
position's clearance (:mod:`cct_drake.geometry`) is at least the radius.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cct_drake.dynamics import Dynamics
from cct_drake.problems import PlanningProblem, Tube


@dataclass(frozen=True, eq=False)
class Certificate:
    """Verdict of :func:`certify`.

    Attributes
    ----------
    certified : bool
    reason : str or None
        Which condition failed, in words; None when certified.
    failed_step : int or None
        First time step whose ball leaves the free set (or ``T`` for the goal condition).
    free_margin : float
        ``min_t (clearance(x̂_t) - r_t)``: how much room the tube has (negative if it fails).
    goal_margin : float
        ``goal_clearance(x̂_T) - r_T``.
    nominal_states : numpy.ndarray, shape (T + 1, n)
        The re-rolled nominal trajectory that was checked.
    radii : numpy.ndarray, shape (T + 1,)
        The ball radius ``r_t`` checked at each state.
    segments : numpy.ndarray, shape (T + 1, 2, 2)
        The two ends of the tube's segment at each state (both the nominal position for a
        tube of balls).
    failed_set : str or None
        Which condition failed first: ``"tube"`` (an infinite radius), ``"length"``,
        ``"controls"``, ``"states"`` (their bounds), ``"free"`` (the free space) or
        ``"goal"``; None when certified.
    failed_clearance : float
        For ``"free"`` and ``"goal"``: the position's clearance less the radius at the failed
        step (negative); NaN otherwise.
    """

    certified: bool
    reason: str | None
    failed_step: int | None
    free_margin: float
    goal_margin: float
    nominal_states: np.ndarray
    radii: np.ndarray
    segments: np.ndarray
    failed_set: str | None = None
    failed_clearance: float = float("nan")

    def __bool__(self) -> bool:
        return self.certified

    def __repr__(self) -> str:
        verdict = "certified" if self.certified else f"not certified: {self.reason}"
        return (
            f"Certificate({verdict}, free_margin={self.free_margin:.4g}, "
            f"goal_margin={self.goal_margin:.4g})"
        )


def certify(
    controls, problem: PlanningProblem, nominal: Dynamics, tube
) -> Certificate:
    """Check eq. ``alpha-certified`` for a control sequence.

    Parameters
    ----------
    controls : array_like, shape (T, m)
    problem : PlanningProblem
        The problem; its original (untightened) sets are used whatever margins it carries.
    nominal : Dynamics
        The nominal model through which the controls are re-rolled.
    tube : Tube, float or array_like of shape (H + 1,)
        The tube (:meth:`~cct_drake.scores.Score.tube`); a scalar or one
        radius per step is a tube of balls (a scalar: the paper's constant radius ``q``).
    """
    original = problem.original()
    tube = tube if isinstance(tube, Tube) else Tube(tube)
    controls = np.asarray(controls, dtype=float).reshape(-1, nominal.control_dim)
    n = len(controls)
    states = nominal.rollout(problem.x_init, controls)
    positions = original.positions(states)
    steps = np.minimum(np.arange(n + 1), problem.horizon)
    finite = all(np.all(np.isfinite(part)) for part in tube)
    inside = original.tightened(tube) if finite else original
    radii = inside.margin_at(positions, steps) if finite else np.full(n + 1, np.inf)

    def verdict(reason, which=None, step=None, free=np.nan, goal=np.nan, clearance=np.nan):
        return Certificate(reason is None, reason, step, float(free), float(goal), states, radii,
                           np.stack(inside.tube_ends(positions, steps), axis=1), which,
                           float(clearance))

    if not finite:
        return verdict("the tube radius is infinite (too few calibration scores for this alpha)",
                       "tube")
    if n == 0 or n > problem.horizon:
        return verdict(f"plan has {n} steps; it needs between 1 and the horizon {problem.horizon}",
                       "length")
    if not nominal.controls_within_bounds(controls):
        return verdict("controls violate the control bounds", "controls")
    if not nominal.states_within_bounds(states):
        return verdict("nominal states violate the state bounds", "states")
    free = inside.free_clearance(positions)
    goal = float(inside.goal_clearance(positions[-1:], steps=n)[0])
    free_min = float(free.min())
    if free_min < 0:
        t = int(np.argmax(free < 0))
        return verdict(f"ball at step {t} leaves the free space", "free", t, free_min, goal,
                       free[t])
    if goal < 0:
        return verdict(f"terminal ball at step {n} is not inside the goal", "goal", n, free_min,
                       goal, goal)
    return verdict(None, None, None, free_min, goal)
