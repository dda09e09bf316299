"""The parameters the Drake-simulated quadrotor adds to the package's model.

Apart from :mod:`cct_drake.dynamics.drake_quadrotor` and its diagram so that both can import
them (and a config can read them) without importing each other or Drake.
"""

from __future__ import annotations

from dataclasses import dataclass

from cct_drake.bounds import NonNegativeFloat, PositiveFloat, PositiveInt
from cct_drake.dynamics.base import Params


@dataclass(frozen=True)
class DrakeQuadrotorParams(Params):
    """What the simulated vehicle adds to :class:`QuadrotorParams` (its ``base``).

    Attributes
    ----------
    rotor_time_constant : float
        First-order lag of each rotor's thrust (s); 0 for none.
    linear_drag, angular_drag : float
        Viscous damping of the translation (N s/m) and of the rotation (N m s).
    arm_length : float
        Distance of each propeller from the centre of mass (m).
    substeps : int
        Integration steps per plan step.
    """

    rotor_time_constant: NonNegativeFloat = 0.02
    linear_drag: NonNegativeFloat = 0.1
    angular_drag: NonNegativeFloat = 0.01
    arm_length: PositiveFloat = 0.25
    substeps: PositiveInt = 10
