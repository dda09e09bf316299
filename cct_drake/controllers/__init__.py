"""Tracking laws: how a plan is executed (open loop, or with feedback fixed beforehand).

:mod:`.base` holds the interface, the open-loop law and :func:`execute`; :mod:`.lqr` the
time-varying LQR. Both are registered here in :data:`cct_drake.registry.CONTROLLERS`.
"""

from cct_drake.controllers.base import (
    OpenLoop,
    OpenLoopOptions,
    TrackingLaw,
    TrackingPlan,
    execute,
    wrap_angle,
)
from cct_drake.controllers.lqr import DEFAULT_WEIGHTS, LQROptions, LQRTracker, riccati_gains
from cct_drake.registry import CONTROLLERS, Kind

__all__ = [
    "DEFAULT_WEIGHTS", "LQROptions", "LQRTracker", "OpenLoop", "OpenLoopOptions",
    "TrackingLaw", "TrackingPlan", "execute", "riccati_gains", "wrap_angle",
]

CONTROLLERS.register(Kind(OpenLoopOptions, OpenLoop.from_options))
CONTROLLERS.register(Kind(LQROptions, LQRTracker.from_options))
