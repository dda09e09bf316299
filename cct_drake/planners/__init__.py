"""Planners on the nominal model, behind one interface (:class:`Planner`)."""

from cct_drake.planners.base import Planner, PlanResult, PlanStatus
from cct_drake.planners.rrt import RRTOptions, RRTPlanner
from cct_drake.planners.seeded import SeededPlanner
from cct_drake.planners.trajopt import InitialGuess, TrajoptOptions, TrajoptPlanner

__all__ = [
    "InitialGuess",
    "PlanResult",
    "PlanStatus",
    "Planner",
    "RRTOptions",
    "RRTPlanner",
    "SeededPlanner",
    "TrajoptOptions",
    "TrajoptPlanner",
]
