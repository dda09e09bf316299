"""cct_drake: conformal constraint tightening for motion planning with unknown dynamics.

The pipeline, as in the paper: sample a problem, calibrate, tighten, plan, certify, execute,
evaluate. The objects a user touches are re-exported here; each is imported on first use
(:mod:`cct_drake._lazy`), so ``import cct_drake`` loads neither Drake nor torch nor compiled
code.
"""

from cct_drake._lazy import lazy_exports

__version__ = "0.1.0"

__getattr__, __dir__, _names = lazy_exports(__name__, {
    "cct_drake.config": ("ConfigError", "ExperimentConfig", "load_config", "parse_config"),
    "cct_drake.conformal": ("Calibration", "Certificate", "certify", "conformal_quantile"),
    "cct_drake.dynamics": ("Dubins", "DubinsParams", "Dynamics", "LearnedModel", "MLPNetwork",
                           "PlanarQuadrotor", "QuadrotorParams"),
    "cct_drake.planners": ("Planner", "PlanResult", "PlanStatus", "RRTOptions", "RRTPlanner",
                           "SeededPlanner", "TrajoptOptions", "TrajoptPlanner"),
    "cct_drake.problems": ("Circle", "PlanningProblem", "ProblemDistribution", "Workspace"),
})
__all__ = sorted([*_names, "__version__"])
