"""Conformal calibration, one module for every planner: quantile, calibration, certificate.

The nonconformity scores are :mod:`cct_drake.scores` (re-exported here), a package below this
one, so that reading a config (which reads the score sections) loads no calibration code.

See :mod:`cct_drake.conformal.calibration` for the guarantee. The calibration interface is
:class:`BoundCalibration` (:mod:`~cct_drake.conformal.base`), what a calibration is bound to
:mod:`~cct_drake.conformal.identity`, and calibration files
:mod:`~cct_drake.conformal.file_format`.
"""

from cct_drake.conformal.base import BoundCalibration
from cct_drake.conformal.calibration import Calibration
from cct_drake.conformal.certificate import Certificate, certify
from cct_drake.conformal.diagnostics import (
    CalibrationDiagnostics,
    diagnose,
    max_certified_level,
    unplanned_warning,
)
from cct_drake.conformal.file_format import (
    calibration_from_json,
    calibrations_from_json,
    calibrations_to_json,
    load_calibration,
    load_calibrations,
    save_calibrations,
)
from cct_drake.conformal.identity import CalibrationMismatch, PlannerForm
from cct_drake.conformal.matched import MatchedCalibration, MatchedLevel
from cct_drake.conformal.per_level import LevelwiseCalibration
from cct_drake.conformal.quantile import conformal_quantile, conformal_rank, min_calibration_size
from cct_drake.scores import (
    CapsuleComponents,
    DisplacementCapsuleScore,
    DisplacementNormalizedScore,
    FittedProfile,
    FullStateScore,
    PositionScore,
    PowerProfile,
    Score,
    TimeNormalizedScore,
    fit_capsule,
    fit_profile,
    score_class,
    score_from_dict,
)

__all__ = [
    "BoundCalibration",
    "Calibration",
    "CalibrationDiagnostics",
    "CalibrationMismatch",
    "CapsuleComponents",
    "Certificate",
    "DisplacementCapsuleScore",
    "DisplacementNormalizedScore",
    "FittedProfile",
    "FullStateScore",
    "LevelwiseCalibration",
    "MatchedCalibration",
    "MatchedLevel",
    "PlannerForm",
    "PositionScore",
    "PowerProfile",
    "Score",
    "TimeNormalizedScore",
    "calibration_from_json",
    "calibrations_from_json",
    "calibrations_to_json",
    "certify",
    "conformal_quantile",
    "conformal_rank",
    "diagnose",
    "fit_capsule",
    "fit_profile",
    "load_calibration",
    "load_calibrations",
    "max_certified_level",
    "min_calibration_size",
    "save_calibrations",
    "score_class",
    "score_from_dict",
    "unplanned_warning",
]
