"""Typed, strict experiment configs (YAML), validated with pydantic.

A section is the object's own options where the package has them (a planner section is
:class:`~cct_drake.planners.RRTOptions` or :class:`~cct_drake.planners.TrajoptOptions` with its
seed; the quadrotor's parameters are :class:`~cct_drake.dynamics.QuadrotorParams`'s), and the
sections chosen by ``name`` (system, planner, score) are looked up in
:mod:`cct_drake.registry`. Unknown keys, wrong types and out-of-range values are errors that
name the offending key; :func:`load_config` turns them into a one-line :class:`ConfigError`.

Modules: :mod:`.base` (strictness, registered sections, errors, loading), :mod:`.systems`,
:mod:`.planners`, :mod:`.scores`, :mod:`.experiment` (the whole config, the training config).
"""

from cct_drake.config.base import ConfigError, Section, load_config, parse_config
from cct_drake.config.experiment import (
    CALIBRATION_METHODS,
    PILOT_OPTIONS,
    CalibrationConfig,
    ComparisonConfig,
    EvaluationConfig,
    ExperimentConfig,
    PlannerName,
    ProblemsConfig,
    TrainConfig,
    TrainDataConfig,
    TrainNetworkConfig,
    TrainOptimizerConfig,
)
from cct_drake.config.planners import (
    PlannerConfig,
    RRTConfig,
    RRTTrajoptConfig,
    TrajoptConfig,
)
from cct_drake.config.scores import (
    AutoScoreConfig,
    DisplacementCapsuleScoreConfig,
    DisplacementNormalizedScoreConfig,
    FullStateScoreConfig,
    PositionScoreConfig,
    ScoreConfig,
    ScoreSection,
    TimeNormalizedScoreConfig,
    auto_candidates,
    candidate_key,
    measured_scores,
    owner_of,
)
from cct_drake.config.systems import (
    DubinsMismatchConfig,
    DubinsSystemConfig,
    QuadrotorDynamicsConfig,
    QuadrotorSystemConfig,
    SystemConfig,
)
from cct_drake.config.true_systems import PythonTrueSystemConfig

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
