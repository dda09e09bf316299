"""Robot models: the interface, and the systems of the paper's case studies."""

from cct_drake.dynamics.base import CompiledStep, Dynamics
from cct_drake.dynamics.dubins import Dubins, DubinsParams
from cct_drake.dynamics.learned import LearnedModel
from cct_drake.dynamics.mlp import MLPNetwork
from cct_drake.dynamics.quadrotor import PlanarQuadrotor, QuadrotorParams
from cct_drake.dynamics.true_system import TrueSystem

__all__ = [
    "CompiledStep",
    "Dubins",
    "DubinsParams",
    "Dynamics",
    "LearnedModel",
    "MLPNetwork",
    "PlanarQuadrotor",
    "QuadrotorParams",
    "TrueSystem",
]
