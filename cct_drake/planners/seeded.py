"""Seeding an optimizer with another planner's plan: composition, not a special case.

``SeededPlanner(RRTPlanner(...), TrajoptPlanner(...))`` is the planner ``rrt+trajopt``: the
seed planner solves the (tightened) problem, the optimizer starts from its plan, and when the
optimizer fails (no convergence, or its re-rolled controls fail verification) the seed plan,
itself verified, is returned with ``info["fell_back"] = True``. The optimizer's own ``info``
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
    """Run ``seed_planner``, then ``optimizer`` from its plan; fall back to the seed plan.

    The reported planning time is the total of both stages; ``info`` carries the seed's time
    and iterations, the optimizer's status, time and ``info`` (its ``reason`` as
    ``optimizer_reason`` when it failed), ``fell_back`` and ``verification_failed``.
    """

    def __init__(self, seed_planner: Planner, optimizer: Optimizer):
        super().__init__(seed_planner.dynamics)
        self.seed_planner = seed_planner
        self.optimizer = optimizer
        self.name = f"{seed_planner.name}+{optimizer.name}"
        self.deterministic = seed_planner.deterministic

    def plan(self, problem: PlanningProblem, rng: np.random.Generator) -> PlanResult:
        start = time.perf_counter()
        seed = self.seed_planner.plan(problem, rng)
        info = {"seed_time_s": seed.planning_time_s, "seed_iterations": seed.iterations}
        if not seed.found:
            return PlanResult(seed.status, self.name, planning_time_s=time.perf_counter() - start,
                              iterations=seed.iterations, info={**seed.info, **info})
        optimized = self.optimizer.plan_from(
            problem, InitialGuess(seed.nominal_states, seed.controls))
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
        best = optimized if optimized.found else seed
        return PlanResult(PlanStatus.SOLVED, self.name, best.controls, best.nominal_states,
                          time.perf_counter() - start, seed.iterations + optimized.iterations,
                          info)

    def warm_up(self) -> None:
        """Warm both stages (:meth:`Planner.warm_up`)."""
        self.seed_planner.warm_up()
        self.optimizer.warm_up()

    def describe(self) -> dict:
        return {"name": self.name, "seed": self.seed_planner.describe(),
                "optimizer": self.optimizer.describe()}
