"""The planar quadrotor of the paper's second case study (Sec. V-A (ii), eq. ``quadrotor-dyn``).

State ``(x, y, θ, v_x, v_y, ω)``, control ``(δT, τ)``: thrust deviation from hover and body
torque. With ``F = g + δT / m``,

    x⁺ = x + Δt v_x,   y⁺ = y + Δt v_y,   θ⁺ = θ + Δt ω,
    v_x⁺ = v_x + Δt (-F sin θ + w_x),   v_y⁺ = v_y + Δt (F cos θ - g + w_y),
    ω⁺ = ω + Δt (τ / I + w_ω),

where the disturbance components ``w`` are drawn independently from ``N(0, noise_std²)`` and
clipped to ``[-noise_clip, noise_clip]`` (the paper: ``N(0, 1)`` clipped to ``[-3, 3]``). The
true system (``stochastic=True``) draws ``w`` from the generator passed to ``step``/``rollout``;
the noiseless model (``stochastic=False``, ``w = 0``) generates the learned model's training
data and serves as an analytic nominal model for comparisons.

Choice of the unspecified numbers (the paper gives none): the defaults ``Δt = 0.01`` s (the
paper-faithful ``experiments/configs/quadrotor.yaml`` uses ``Δt = 0.001`` s with the same
times and bounds; the deviation scales with ``sqrt(Δt)``, see below), ``|δT| <= 20``,
``|τ| <= 4``, ``|v_x|, |v_y| <= 20``, ``|ω| <= 8`` and ``|θ| <= π/2`` (the vehicle never turns
over). The planners plan open loop, so what decides whether the case study is meaningful is how
far the true system drifts from a plan. The disturbance is an acceleration: the angular rate is
a random walk of standard deviation ``sqrt(Δt t)``, the tilt it integrates turns the thrust
into lateral acceleration: the deviation scales with ``sqrt(Δt)``, and by 2-2.5 s the velocity
deviation grows like ``t^2.5`` and the position like ``t^3.4`` (``experiments/noise_scaling.py``;
at ``Δt = 0.01`` along RRT plans the position deviation's median is ~0.05 after 0.5 s, ~0.2
after 1 s, ~0.6 after 1.5 s, ~1.4 after 2 s). A small ``Δt`` and fast dynamics keep the plans
short: the total thrust ``g + δT`` ranges over [-10, 30] (reversible rotors; the bound is
symmetric), so the vehicle accelerates at up to ~3 g, and with controls held 5-50 steps
(0.05-0.5 s) the kinodynamic RRT then reaches the goal of most sampled problems within 2.5 s
and the paper's 75,000 iterations. The first
choice (``Δt = 0.05``, ``|δT| <= 5``, ``|τ| <= 2``, ``|v| <= 5``, ``|ω| <= 5``, 10 s plans)
gave calibrated radii of 200-370, i.e. every tightened problem empty;
``experiments/configs/quadrotor_dt0.01.yaml`` tabulates the measurements that led to this choice.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Annotated

import numba as nb
import numpy as np
from pydantic import Field

from cct_drake.bounds import NonNegativeFloat, PositiveFloat
from cct_drake.dynamics.base import CompiledStep, Dynamics, Params, batched_identity


@dataclass(frozen=True)
class QuadrotorDynamics(Params):
    """The planar quadrotor's dynamics parameters: :class:`QuadrotorParams` but
    ``stochastic``, which the use decides (the true system is, the nominal model is not).
    The ``system`` section and the training config's ``system`` are this class
    (:class:`~cct_drake.dynamics.quadrotor_system.QuadrotorSystemConfig` with the section's own
    keys).

    Attributes
    ----------
    dt : float
        Discretisation period Δt in seconds.
    mass, gravity, inertia : float
        ``m`` (kg), ``g`` (m/s²) and ``I`` (kg m²); the paper's values 1, 9.8 and 0.25.
    max_thrust_delta, max_torque : float
        Control bounds ``|δT| <= max_thrust_delta`` (N), ``|τ| <= max_torque`` (N m).
    max_speed, max_angular_rate, max_tilt : float
        State bounds ``|v_x|, |v_y| <= max_speed``, ``|ω| <= max_angular_rate``,
        ``|θ| <= max_tilt`` (rad).
    noise_std, noise_clip : float
        Standard deviation of each disturbance component and the bound it is clipped to.
    """

    dt: PositiveFloat = 0.01
    mass: PositiveFloat = 1.0
    gravity: PositiveFloat = 9.8
    inertia: PositiveFloat = 0.25
    max_thrust_delta: PositiveFloat = 20.0
    max_torque: PositiveFloat = 4.0
    max_speed: PositiveFloat = 20.0
    max_angular_rate: PositiveFloat = 8.0
    max_tilt: Annotated[float, Field(gt=0.0, le=np.pi / 2)] = np.pi / 2
    noise_std: NonNegativeFloat = 1.0
    noise_clip: NonNegativeFloat = 3.0


@dataclass(frozen=True)
class QuadrotorParams(QuadrotorDynamics):
    """Parameters of the planar quadrotor: its dynamics (:class:`QuadrotorDynamics`) and
    whether the disturbance is drawn.

    Attributes
    ----------
    stochastic : bool
        Whether :meth:`PlanarQuadrotor.step` adds the disturbance (the true system) or not
        (the noiseless dynamics).
    """

    stochastic: bool = True


@nb.njit(cache=True)
def _quadrotor_step(x, u, params, out):
    """The noiseless step of one state, or of a batch through :meth:`CompiledStep.batch`.

    ``params = [dt, g, 1/m, 1/I]``.
    """
    dt, g, inv_m, inv_i = params[0], params[1], params[2], params[3]
    force = g + u[0] * inv_m
    out[0] = x[0] + dt * x[3]
    out[1] = x[1] + dt * x[4]
    out[2] = x[2] + dt * x[5]
    out[3] = x[3] + dt * (-force * np.sin(x[2]))
    out[4] = x[4] + dt * (force * np.cos(x[2]) - g)
    out[5] = x[5] + dt * (u[1] * inv_i)


class PlanarQuadrotor(Dynamics):
    """The planar quadrotor, true (stochastic) or noiseless; see the module docstring.

    Example
    -------
    >>> import numpy as np
    >>> quad = PlanarQuadrotor(QuadrotorParams(stochastic=False))
    >>> quad.rollout(np.zeros(6), np.zeros((10, 2)))[-1].tolist()  # hover stays put
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    """

    name = "quadrotor"
    state_dim = 6
    control_dim = 2
    position_indices = (0, 1)
    angle_indices = (2,)
    state_names = ("x", "y", "theta", "vx", "vy", "omega")
    control_names = ("thrust", "torque")
    distance_weights = (1.0, 1.0, 0.09, 0.01, 0.01, 0.01)
    """A unit of speed counts as 0.1 unit of distance, a radian as 0.3, so that a tree grown
    by this metric spreads through the workspace while still preferring nodes that move the
    right way."""

    def __init__(self, params: QuadrotorParams | None = None):
        self.params = params or QuadrotorParams()
        p = self.params
        self.dt = p.dt
        self.stochastic = p.stochastic
        self.control_lower = np.array([-p.max_thrust_delta, -p.max_torque])
        self.control_upper = -self.control_lower
        self.state_upper = np.array(
            [np.inf, np.inf, p.max_tilt, p.max_speed, p.max_speed, p.max_angular_rate]
        )
        self.state_lower = -self.state_upper
        self._step = CompiledStep(
            _quadrotor_step, np.array([p.dt, p.gravity, 1.0 / p.mass, 1.0 / p.inertia]))

    def disturbance(self, batch: int, rng: np.random.Generator) -> np.ndarray:
        """Clipped disturbance ``(batch, 3)``: ``[w_x, w_y, w_ω]`` per row."""
        p = self.params
        w = p.noise_std * rng.standard_normal((batch, 3))
        return np.clip(w, -p.noise_clip, p.noise_clip)

    def step(self, states, controls, rng=None):
        out = self._step.batch(states, controls)
        if self.stochastic:
            if rng is None:
                raise ValueError("the stochastic quadrotor needs an rng to step")
            out[:, 3:] += self.dt * self.disturbance(out.shape[0], rng)
        return out

    def step_with_jacobians(self, states, controls):
        """Noiseless next states and their Jacobians (the disturbance has mean zero)."""
        x = np.asarray(states, dtype=float)
        u = np.asarray(controls, dtype=float)
        nxt = self._step.batch(x, u)
        dt, g, inv_m, inv_i = self._step.params
        s, c, force = np.sin(x[:, 2]), np.cos(x[:, 2]), g + u[:, 0] * inv_m
        b = x.shape[0]
        dx = batched_identity(b, 6)
        dx[:, 0, 3] = dx[:, 1, 4] = dx[:, 2, 5] = dt
        dx[:, 3, 2] = -dt * force * c
        dx[:, 4, 2] = -dt * force * s
        du = np.zeros((b, 6, 2))
        du[:, 3, 0] = -dt * inv_m * s
        du[:, 4, 0] = dt * inv_m * c
        du[:, 5, 1] = dt * inv_i
        return nxt, dx, du

    def compiled_step(self) -> CompiledStep | None:
        return None if self.stochastic else self._step

    def describe(self) -> dict:
        return {"name": self.name, **asdict(self.params)}

