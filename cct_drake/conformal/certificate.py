"""The α-certificate of a plan (paper eq. ``alpha-certified``).

A control sequence is certified at radii ``r_t`` when the balls ``B(x̂_t, r_t)`` around its
*nominal rollout* lie in the original free set for every ``t`` and the terminal ball lies in the
original goal set. The rollout is recomputed here from the controls through the nominal model;
a planner's own state variables (an optimizer's knots, say) are never trusted.

The free and goal sets are cylinders over planar sets, so a ball in the full state space lies
in them exactly when the disc of the same radius around the position does, i.e. when the
position's clearance (:mod:`cct_drake.geometry`) is at least the radius.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cct_drake.dynamics import Dynamics
from cct_drake.problems import PlanningProblem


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
    """

    certified: bool
    reason: str | None
    failed_step: int | None
    free_margin: float
    goal_margin: float
    nominal_states: np.ndarray
    radii: np.ndarray

    def __bool__(self) -> bool:
        return self.certified

    def __repr__(self) -> str:
        verdict = "certified" if self.certified else f"not certified: {self.reason}"
        return (
            f"Certificate({verdict}, free_margin={self.free_margin:.4g}, "
            f"goal_margin={self.goal_margin:.4g})"
        )


def certify(
    controls, problem: PlanningProblem, nominal: Dynamics, radii
) -> Certificate:
    """Check eq. ``alpha-certified`` for a control sequence.

    Parameters
    ----------
    controls : array_like, shape (T, m)
    problem : PlanningProblem
        The problem; its original (untightened) sets are used whatever margins it carries.
    nominal : Dynamics
        The nominal model through which the controls are re-rolled.
    radii : float or array_like, shape (H + 1,) or (T + 1,)
        Ball radius per step (a scalar is the paper's constant radius ``q``).
    """
    original = problem.original()
    controls = np.asarray(controls, dtype=float).reshape(-1, nominal.control_dim)
    n = len(controls)
    states = nominal.rollout(problem.x_init, controls)
    radii = np.asarray(radii, dtype=float)
    if radii.ndim == 0:
        radii = np.full(n + 1, float(radii))
    elif len(radii) < n + 1:
        raise ValueError(f"need a radius for each of the {n + 1} states, got {len(radii)}")
    radii = radii[: n + 1]

    def verdict(reason, step=None, free=np.nan, goal=np.nan):
        return Certificate(reason is None, reason, step, float(free), float(goal), states, radii)

    if not np.all(np.isfinite(radii)):
        return verdict("the tube radius is infinite (too few calibration scores for this alpha)")
    if n == 0 or n > problem.horizon:
        return verdict(f"plan has {n} steps; it needs between 1 and the horizon {problem.horizon}")
    if not nominal.controls_within_bounds(controls):
        return verdict("controls violate the control bounds")
    if not nominal.states_within_bounds(states):
        return verdict("nominal states violate the state bounds")
    positions = original.positions(states)
    free = original.free_clearance(positions) - radii
    goal = float(original.goal_clearance(positions[-1:], steps=n)[0] - radii[-1])
    free_min = float(free.min())
    if free_min < 0:
        t = int(np.argmax(free < 0))
        return verdict(f"ball at step {t} leaves the free space", t, free_min, goal)
    if goal < 0:
        return verdict(f"terminal ball at step {n} is not inside the goal", n, free_min, goal)
    return verdict(None, None, free_min, goal)
