"""Conformal calibration, one module for every planner: quantile, scores, certificate.

See :mod:`cct_drake.conformal.calibration` for the guarantee.
"""

from cct_drake.conformal.calibration import Calibration
from cct_drake.conformal.certificate import Certificate, certify
from cct_drake.conformal.quantile import conformal_quantile, conformal_rank, min_calibration_size
from cct_drake.conformal.scores import FullStateScore, TrajectoryScore

__all__ = [
    "Calibration",
    "Certificate",
    "FullStateScore",
    "TrajectoryScore",
    "certify",
    "conformal_quantile",
    "conformal_rank",
    "min_calibration_size",
]
