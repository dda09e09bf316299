"""Planners on the nominal model, behind one interface (:class:`Planner`).

The names are imported on first use (:mod:`cct_drake._lazy`): Drake loads only when a
trajectory-optimization planner is used.
"""

from cct_drake._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    "cct_drake.planners.base": ("InitialGuess", "Planner", "PlanResult", "PlanStatus"),
    "cct_drake.planners.rrt": ("RRTOptions", "RRTPlanner"),
    "cct_drake.planners.seeded": ("SeededPlanner",),
    "cct_drake.planners.trajopt": ("TrajoptOptions", "TrajoptPlanner"),
})
