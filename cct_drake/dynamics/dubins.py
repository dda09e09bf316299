"""The Dubins vehicle of the paper's first case study (Sec. V-A (i)).

State ``(x, y, θ)``, control: the turn rate ``u``. The nominal model drives at ``speed``; the
true system is slowed by a translational factor ``1 - β_v``:

    x_{t+1} = x_t + Δt (1 - β_v) v cos θ_t,   y_{t+1} = y_t + Δt (1 - β_v) v sin θ_t,
    θ_{t+1} = θ_t + Δt u_t.

``Dubins(DubinsParams(beta=0))`` is the nominal model; ``beta > 0`` gives the true systems.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numba as nb
import numpy as np

from cct_drake.dynamics.base import Dynamics, RRTModel, batched_identity


@dataclass(frozen=True)
class DubinsParams:
    """Parameters of the (nominal or true) Dubins car.

    Attributes
    ----------
    dt : float
        Discretisation period in seconds.
    speed : float
        Nominal forward speed (workspace units per second).
    max_turn_rate : float
        Bound on ``|u|`` in rad/s.
    beta : float
        Translational slowdown ``β_v`` of the true system; 0 for the nominal model.
    """

    dt: float = 0.1
    speed: float = 1.0
    max_turn_rate: float = 1.0
    beta: float = 0.0

    def __post_init__(self):
        if not (self.dt > 0 and self.speed > 0 and self.max_turn_rate > 0):
            raise ValueError("dt, speed and max_turn_rate must be positive")
        if not 0 <= self.beta < 1:
            raise ValueError(f"beta must lie in [0, 1), got {self.beta}")


@nb.njit(cache=True)
def _dubins_step(x, u, params, out):
    # params = [dt, effective speed]; same operation order as Dubins.step.
    dt, v = params[0], params[1]
    out[0] = x[0] + dt * (v * np.cos(x[2]))
    out[1] = x[1] + dt * (v * np.sin(x[2]))
    out[2] = x[2] + dt * u[0]


class Dubins(Dynamics):
    """Dubins car with optional translational slowdown; see the module docstring.

    Example
    -------
    >>> import numpy as np
    >>> car = Dubins(DubinsParams(dt=0.1, beta=0.2))
    >>> car.rollout(np.zeros(3), np.zeros((10, 1)))[-1].round(6).tolist()
    [0.8, 0.0, 0.0]
    """

    name = "dubins"
    state_dim = 3
    control_dim = 1

    def __init__(self, params: DubinsParams | None = None):
        self.params = params or DubinsParams()
        p = self.params
        self.dt = p.dt
        self.control_lower = np.array([-p.max_turn_rate])
        self.control_upper = np.array([p.max_turn_rate])
        self.state_lower = np.full(3, -np.inf)
        self.state_upper = np.full(3, np.inf)
        self._v = p.speed * (1.0 - p.beta)
        self.heading_index = 2

    def step(self, states, controls, rng=None):
        x = np.asarray(states, dtype=float)
        return self._advance(x, np.asarray(controls, dtype=float), np.sin(x[:, 2]),
                             np.cos(x[:, 2]))

    def _advance(self, x, u, sin, cos):
        """The step from states, controls and the sine and cosine of the headings."""
        out = np.empty_like(x)
        out[:, 0] = x[:, 0] + self.dt * (self._v * cos)
        out[:, 1] = x[:, 1] + self.dt * (self._v * sin)
        out[:, 2] = x[:, 2] + self.dt * u[:, 0]
        return out

    def step_with_jacobians(self, states, controls):
        x = np.asarray(states, dtype=float)
        sin, cos = np.sin(x[:, 2]), np.cos(x[:, 2])
        nxt = self._advance(x, np.asarray(controls, dtype=float), sin, cos)
        b = x.shape[0]
        dx = batched_identity(b, 3)
        dx[:, 0, 2] = -self.dt * self._v * sin
        dx[:, 1, 2] = self.dt * self._v * cos
        du = np.zeros((b, 3, 1))
        du[:, 2, 0] = self.dt
        return nxt, dx, du

    def initial_state(self, position, rng):
        """Start at ``position`` with a heading uniform in ``[-π, π)``."""
        return np.array([position[0], position[1], rng.uniform(-np.pi, np.pi)])

    def rrt_model(self) -> RRTModel:
        return RRTModel(
            step=_dubins_step,
            params=np.array([self.dt, self._v]),
            sample_lower=np.array([0.0, 0.0, -np.pi]),
            sample_upper=np.array([0.0, 0.0, np.pi]),
            distance_weights=np.array([1.0, 1.0, 1.0]),
            wrap_angles=np.array([False, False, True]),
        )

    def describe(self) -> dict:
        return {"name": self.name, **asdict(self.params)}
