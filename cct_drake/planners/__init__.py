"""Planners on the nominal model, behind one interface (:class:`Planner`)."""

from cct_drake.planners.base import Planner, PlanResult, PlanStatus
from cct_drake.planners.rrt import RRTOptions, RRTPlanner

__all__ = ["PlanResult", "PlanStatus", "Planner", "RRTOptions", "RRTPlanner"]
