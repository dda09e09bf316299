"""Robot models: the interface, the systems of the paper's case studies, and the quadrotor
simulated by Drake (a true system; Drake loads when it first simulates).

Each case study is a system registered beside its model (:mod:`.dubins_system`,
:mod:`.quadrotor_system`: its config section, nominal model and true systems); the registry
finds such a module by walking this package (:mod:`cct_drake.registry`), so a new system is
one new file here.
"""

from cct_drake.dynamics.base import CompiledStep, Dynamics
from cct_drake.dynamics.drake_quadrotor import DrakeQuadrotor, DrakeQuadrotorParams
from cct_drake.dynamics.dubins import Dubins, DubinsParams
from cct_drake.dynamics.learned import LearnedModel
from cct_drake.dynamics.mlp import MLPNetwork
from cct_drake.dynamics.quadrotor import PlanarQuadrotor, QuadrotorParams
from cct_drake.dynamics.true_system import Simulator, TrueSystem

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
    "Simulator",
    "TrueSystem",
]
