"""cct_drake: conformal constraint tightening for motion planning with unknown dynamics.

The pipeline, as in the paper: sample a problem, calibrate, tighten, plan, certify, execute,
evaluate. The objects a user touches are re-exported here.
"""

__version__ = "0.1.0"

from cct_drake.config import ConfigError, ExperimentConfig, load_config, parse_config
from cct_drake.conformal import Calibration, Certificate, certify, conformal_quantile
from cct_drake.dynamics import (
    Dubins,
    DubinsParams,
    Dynamics,
    LearnedModel,
    MLPNetwork,
    PlanarQuadrotor,
    QuadrotorParams,
)
from cct_drake.planners import (
    Planner,
    PlanResult,
    PlanStatus,
    RRTOptions,
    RRTPlanner,
    SeededPlanner,
    TrajoptOptions,
    TrajoptPlanner,
)
from cct_drake.problems import Circle, PlanningProblem, ProblemDistribution, Workspace

__all__ = [
    "Calibration",
    "Certificate",
    "Circle",
    "ConfigError",
    "Dubins",
    "DubinsParams",
    "Dynamics",
    "ExperimentConfig",
    "LearnedModel",
    "MLPNetwork",
    "PlanResult",
    "PlanStatus",
    "PlanarQuadrotor",
    "Planner",
    "PlanningProblem",
    "ProblemDistribution",
    "QuadrotorParams",
    "RRTOptions",
    "RRTPlanner",
    "SeededPlanner",
    "TrajoptOptions",
    "TrajoptPlanner",
    "Workspace",
    "__version__",
    "certify",
    "conformal_quantile",
    "load_config",
    "parse_config",
]
