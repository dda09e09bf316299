"""Seeding an optimizer with another planner's plan: composition, not a special case.

``SeededPlanner(RRTPlanner(...), TrajoptPlanner(...))`` is the planner ``rrt+trajopt``: the
*guess planner* solves the (tightened) problem, the optimizer starts from its plan (its
initial guess), and when the optimizer fails (no convergence, or its re-rolled controls fail
verification) the guess planner's plan, itself verified, is returned with
``info["fell_back"] = True``. The optimizer's own ``info``
is carried along as it is, whatever its keys.
"""

from __future__ import annotations

import time
from typing import Protocol

import numpy as np

from cct_drake.planners.base import InitialGuess, Planner, PlanResult, PlanStatus
from cct_drake.problems import PlanningProblem


class Optimizer(Protocol):
    """What a seeded planner needs of its optimizer (:class:`TrajoptPlanner` is one)."""

    name: str

    def plan_from(self, problem: PlanningProblem, initial_guess: InitialGuess) -> PlanResult:
        ...

    def describe(self) -> dict:
        ...

    def warm_up(self) -> None:
        ...


class SeededPlanner(Planner):
    """Run ``guess_planner``, then ``optimizer`` from its plan; fall back to that plan.

    The reported planning time is the total of both stages; ``info`` carries the guess
    planner's time and iterations (``guess_time_s``, ``guess_iterations``), the optimizer's
    status, time and ``info`` (its ``reason`` as ``optimizer_reason`` when it failed),
    ``fell_back`` and ``verification_failed``.
    """

    def __init__(self, guess_planner: Planner, optimizer: Optimizer):
        super().__init__(guess_planner.dynamics)
        self.guess_planner = guess_planner
        self.optimizer = optimizer
        self.name = f"{guess_planner.name}+{optimizer.name}"
        self.deterministic = guess_planner.deterministic

    def plan(self, problem: PlanningProblem, rng: np.random.Generator) -> PlanResult:
        start = time.perf_counter()
        guess = self.guess_planner.plan(problem, rng)
        info = {"guess_time_s": guess.planning_time_s, "guess_iterations": guess.iterations}
        if not guess.found:
            return PlanResult(guess.status, self.name,
                              planning_time_s=time.perf_counter() - start,
                              iterations=guess.iterations, info={**guess.info, **info})
        optimized = self.optimizer.plan_from(
            problem, InitialGuess(guess.nominal_states, guess.controls))
        info.update({
            "optimizer_status": optimized.status.value,
            "optimizer_time_s": optimized.planning_time_s,
            "verification_failed": bool(optimized.info.get("verification_failed", False)),
            "fell_back": not optimized.found,
        })
        # the optimizer's details, except what this planner reports in its own words
        info.update({key: value for key, value in optimized.info.items()
                     if key not in ("reason", "verification_failed")})
        if not optimized.found:
            info["optimizer_reason"] = optimized.info.get("reason")
        best = optimized if optimized.found else guess
        return PlanResult(PlanStatus.SOLVED, self.name, best.controls, best.nominal_states,
                          time.perf_counter() - start, guess.iterations + optimized.iterations,
                          info)

    def _warm_up(self) -> None:
        """Warm both stages (:meth:`Planner.warm_up`)."""
        self.guess_planner.warm_up()
        self.optimizer.warm_up()

    def describe(self) -> dict:
        return {"name": self.name, "guess": self.guess_planner.describe(),
                "optimizer": self.optimizer.describe()}

    def identity(self) -> dict:
        """:meth:`Planner.identity`, its stages named as a section names them
        (:func:`seeded_identity`)."""
        return seeded_identity(self.name, self.guess_planner.identity(),
                               super().identity()["optimizer"])


def seeded_identity(name: str, guess: dict, optimizer: dict) -> dict:
    """The identity (:meth:`Planner.identity`) of the seeded planner ``name`` from its guess
    planner's identity and its optimizer's JSON-plain ``describe()``: the stages named as the
    ``rrt+trajopt`` section names them, ``rrt`` and ``trajopt`` (the optimizer's options,
    without its name; its guess always comes from the guess planner)."""
    return {"name": name, "rrt": guess,
            "trajopt": {k: v for k, v in optimizer.items() if k != "name"}}
