"""Robot models: the interface, and the systems of the paper's case studies."""

from cct_drake.dynamics.base import Dynamics, RRTModel
from cct_drake.dynamics.dubins import Dubins, DubinsParams

__all__ = ["Dubins", "DubinsParams", "Dynamics", "RRTModel"]
