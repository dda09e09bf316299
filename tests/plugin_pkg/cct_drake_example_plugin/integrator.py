"""A dynamics model from outside the package: a single integrator, its ``system`` section and
its true systems, registered as the system ``single-integrator``.

``x⁺ = x + Δt g u``: a point moving at the commanded velocity scaled by a gain ``g`` (1 for the
nominal model; a true system of gain ``g < 1`` is slower). The numba step is what the RRT
plans through; the planners take the model with no change to their code.
"""

from __future__ import annotations

from typing import ClassVar

import numba as nb
import numpy as np
from pydantic import Field

from cct_drake.bounds import PositiveFloat
from cct_drake.dynamics import CompiledStep, Dynamics
from cct_drake.dynamics.true_system import TrueSystem
from cct_drake.registry import SYSTEMS, SystemKind
from cct_drake.sections import Section


@nb.njit(cache=True)
def integrator_step(x, u, params, out):
    # params = [dt * gain]; written once: SingleIntegrator.step runs it on batches too
    out[0] = x[0] + params[0] * u[0]
    out[1] = x[1] + params[0] * u[1]


class SingleIntegrator(Dynamics):
    """``x⁺ = x + Δt g u`` in the plane, controls bounded by ``max_speed`` per axis."""

    name = "single-integrator"
    state_dim = 2
    control_dim = 2

    def __init__(self, dt: float, max_speed: float, gain: float = 1.0):
        self.dt, self.max_speed, self.gain = dt, max_speed, gain
        self.control_lower = np.full(2, -max_speed)
        self.control_upper = np.full(2, max_speed)
        self.state_lower = np.full(2, -np.inf)
        self.state_upper = np.full(2, np.inf)

    def compiled_step(self) -> CompiledStep:
        return CompiledStep(integrator_step, np.array([self.dt * self.gain]))

    def step(self, states, controls, rng=None):
        return self.compiled_step().batch(states, controls)

    def describe(self) -> dict:
        return {"name": self.name, "dt": self.dt, "max_speed": self.max_speed,
                "gain": self.gain}


class IntegratorSystemConfig(Section):
    """The ``system`` section: the nominal integrator, one true system per ``gains`` entry."""

    name: ClassVar[str] = "single-integrator"
    dt: PositiveFloat = 0.1
    max_speed: PositiveFloat = 1.0
    gains: list[PositiveFloat] = Field(default_factory=lambda: [0.9])


def nominal_integrator(system: IntegratorSystemConfig) -> SingleIntegrator:
    """The nominal model: gain 1."""
    return SingleIntegrator(system.dt, system.max_speed)


def true_integrators(system: IntegratorSystemConfig) -> list[TrueSystem]:
    """One true system per gain, labelled ``gain=0.9``."""
    return [TrueSystem(f"gain={g:g}", SingleIntegrator(system.dt, system.max_speed, g))
            for g in system.gains]


def integrator_from_identity(params: dict) -> SingleIntegrator:
    """The true system a calibration file describes (``solve --calibration``)."""
    return SingleIntegrator(params["dt"], params["max_speed"], params["gain"])


SYSTEMS.register(SystemKind(IntegratorSystemConfig, nominal_integrator, true_integrators,
                            integrator_from_identity))
