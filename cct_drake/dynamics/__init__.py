"""Robot models: the interface, the systems of the paper's case studies, and the quadrotor
simulated by Drake (a true system; Drake loads when it first simulates)."""

from cct_drake.dynamics.base import CompiledStep, Dynamics
from cct_drake.dynamics.drake_quadrotor import DrakeQuadrotor, DrakeQuadrotorParams
from cct_drake.dynamics.dubins import Dubins, DubinsParams
from cct_drake.dynamics.learned import LearnedModel
from cct_drake.dynamics.mlp import MLPNetwork
from cct_drake.dynamics.quadrotor import PlanarQuadrotor, QuadrotorParams
from cct_drake.dynamics.true_system import TrueSystem

__all__ = [
    "CompiledStep",
    "DrakeQuadrotor",
    "DrakeQuadrotorParams",
    "Dubins",
    "DubinsParams",
    "Dynamics",
    "LearnedModel",
    "MLPNetwork",
    "PlanarQuadrotor",
    "QuadrotorParams",
    "TrueSystem",
]
