"""Typed, strict experiment configs (YAML), validated with pydantic.

A section is the object's own options where the package has them (a planner section is
:class:`~cct_drake.planners.RRTOptions` or :class:`~cct_drake.planners.TrajoptOptions` with its
seed; the quadrotor's parameters are :class:`~cct_drake.dynamics.QuadrotorParams`'s), and the
sections chosen by ``name`` (system, planner, score) are defined in the module of their kind
(``cct_drake/dynamics/*_system.py``, ``cct_drake/planners``, ``cct_drake/scores``) and looked
up in :mod:`cct_drake.registry`. Unknown keys, wrong types and out-of-range values are errors
that name the offending key; :func:`load_config` turns them into a one-line
:class:`ConfigError`.

Modules: :mod:`.base` (errors, validation), :mod:`.loading` (reading a config),
:mod:`.planners` (the trajopt sections and planner identities), :mod:`.execution`,
:mod:`.experiment` (the whole config, the training config);
:mod:`cct_drake.sections` holds what every section shares. The built-in kinds' sections are
exported here too.
"""

from cct_drake.config.base import ConfigError
from cct_drake.config.experiment import (
    CALIBRATION_METHODS,
    PILOT_OPTIONS,
    CalibrationConfig,
    ComparisonConfig,
    EvaluationConfig,
    ExperimentConfig,
    PlannerName,
    ProblemsConfig,
    ScoreSection,
    SystemConfig,
    TrainConfig,
    TrainDataConfig,
    TrainNetworkConfig,
    TrainOptimizerConfig,
)
from cct_drake.config.loading import load_config, parse_config
from cct_drake.config.planners import PlannerConfig, RRTConfig
from cct_drake.dynamics.dubins_system import DubinsMismatchConfig, DubinsSystemConfig
from cct_drake.dynamics.quadrotor_system import QuadrotorDynamicsConfig, QuadrotorSystemConfig
from cct_drake.dynamics.true_system import PythonTrueSystemConfig
from cct_drake.planners.trajopt_options import RRTTrajoptConfig, TrajoptConfig
from cct_drake.scores import (
    AutoScoreConfig,
    DisplacementCapsuleScoreConfig,
    DisplacementNormalizedScoreConfig,
    FullStateScoreConfig,
    PositionScoreConfig,
    ScoreConfig,
    TimeNormalizedScoreConfig,
    auto_candidates,
    candidate_key,
    measured_scores,
    owner_of,
)
from cct_drake.sections import Section

__all__ = [
    "CALIBRATION_METHODS", "PILOT_OPTIONS", "AutoScoreConfig", "CalibrationConfig",
    "ComparisonConfig", "ConfigError", "DisplacementCapsuleScoreConfig",
    "DisplacementNormalizedScoreConfig", "DubinsMismatchConfig", "DubinsSystemConfig",
    "EvaluationConfig", "ExperimentConfig", "FullStateScoreConfig", "PlannerConfig",
    "PlannerName", "PositionScoreConfig", "ProblemsConfig", "PythonTrueSystemConfig",
    "QuadrotorDynamicsConfig",
    "QuadrotorSystemConfig", "RRTConfig", "RRTTrajoptConfig", "ScoreConfig", "ScoreSection",
    "Section", "SystemConfig", "TimeNormalizedScoreConfig", "TrainConfig", "TrainDataConfig",
    "TrainNetworkConfig", "TrainOptimizerConfig", "TrajoptConfig",
    "auto_candidates", "candidate_key", "load_config", "measured_scores", "owner_of",
    "parse_config",
]
