"""A planner from outside the package: drive straight to the goal's centre at constant speed,
registered as the planner ``straight-line`` with its options dataclass as its config section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, ClassVar

import numpy as np
from pydantic import Field

from cct_drake.bounds import STRICT
from cct_drake.dynamics import Dynamics
from cct_drake.planners import Planner, PlanResult, PlanStatus
from cct_drake.registry import PLANNERS, Kind


@dataclass(frozen=True)
class StraightLineOptions:
    """The ``planner`` section: the fraction of the top speed to drive at."""

    __pydantic_config__: ClassVar = STRICT
    name: ClassVar[str] = "straight-line"
    speed_fraction: Annotated[float, Field(gt=0.0, le=1.0)] = 0.5


class StraightLinePlanner(Planner):
    """Drive straight to the goal's centre at constant speed; a plan only if it verifies
    (:meth:`Planner.verified`: the rolled-out nominal path solves the problem it was given)."""

    name = "straight-line"
    deterministic = True

    def __init__(self, dynamics: Dynamics, options: StraightLineOptions):
        super().__init__(dynamics)
        self.options = options

    def plan(self, problem, rng) -> PlanResult:
        offset = np.asarray(problem.goal.center) - problem.x_init
        speed = self.options.speed_fraction * self.dynamics.max_speed
        steps = max(1, math.ceil(np.linalg.norm(offset) / (speed * self.dynamics.dt)))
        controls = np.repeat((offset / (steps * self.dynamics.dt))[None], steps, axis=0)
        states = self.verified(problem, controls) if steps <= problem.horizon else None
        status = PlanStatus.FAILED if states is None else PlanStatus.SOLVED
        return PlanResult(status, self.name, None if states is None else controls, states,
                          iterations=1)


PLANNERS.register(Kind(StraightLineOptions, StraightLinePlanner))  # build(dynamics, options)
