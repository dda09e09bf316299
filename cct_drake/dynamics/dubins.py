"""The Dubins vehicle of the paper's first case study (Sec. V-A (i)).

State ``(x, y, θ)``, control: the turn rate ``u``. The nominal model drives at ``speed``; the
paper's true system is slowed by a translational factor ``1 - β_v``:

    x_{t+1} = x_t + Δt (1 - β_v) v cos θ_t + Δt w_x,
    y_{t+1} = y_t + Δt (1 - β_v) v sin θ_t + Δt w_y,
    θ_{t+1} = θ_t + Δt (g u_t + d) + Δt w_θ.

Besides the paper's slowdown ``β_v``, a true system may carry mismatches of other kinds, so
that a score or a calibration method is never shown only on the mismatch it was tuned on: a
turn-rate gain ``g`` (``turn_gain``, 1 for the nominal model), a heading drift ``d`` (rad/s)
and clipped Gaussian process noise ``w`` (each component ``N(0, noise_std²)`` clipped to
``±noise_clip``, entering as a velocity; with ``noise_std > 0`` the system is stochastic and
draws ``w`` from the generator passed to ``step``/``rollout``). The clip defaults to three
standard deviations (:func:`default_noise_clip`).

``Dubins(DubinsParams(beta=0))`` is the nominal model; ``beta > 0`` gives the true systems.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numba as nb
import numpy as np

from cct_drake.bounds import Fraction, NonNegativeFloat, PositiveFloat
from cct_drake.dynamics.base import CompiledStep, Dynamics, Params, batched_identity


@dataclass(frozen=True)
class DubinsCar(Params):
    """The car's own parameters, shared by the nominal model and its true cars: the ``system``
    section's (:class:`~cct_drake.dynamics.dubins_system.DubinsSystemConfig` is this class
    with the section's own keys).

    Attributes
    ----------
    dt : float
        Discretisation period in seconds.
    speed : float
        Nominal forward speed (workspace units per second).
    max_turn_rate : float
        Bound on ``|u|`` in rad/s.
    """

    dt: PositiveFloat = 0.1
    speed: PositiveFloat = 1.0
    max_turn_rate: PositiveFloat = 1.0


@dataclass(frozen=True)
class DubinsMismatch(Params):
    """How a true car differs from the nominal one, nominal by default: a ``true_systems``
    entry's parameters (:class:`~cct_drake.dynamics.dubins_system.DubinsMismatchConfig` is
    this class with a label).

    Attributes
    ----------
    beta : float
        Translational slowdown ``β_v`` of the true system; 0 for the nominal model.
    turn_gain : float
        Factor on the commanded turn rate (a gain error); 1 for the nominal model.
    heading_drift : float
        Turn rate added to every command (rad/s); 0 for the nominal model.
    noise_std, noise_clip : float
        Process noise: each of ``w_x, w_y, w_θ`` is ``N(0, noise_std²)`` clipped to
        ``±noise_clip`` (units per second); ``noise_std = 0`` is deterministic. ``noise_clip``
        None (the default) is :func:`default_noise_clip` of ``noise_std``.
    """

    beta: Fraction = 0.0
    turn_gain: PositiveFloat = 1.0
    heading_drift: float = 0.0
    noise_std: NonNegativeFloat = 0.0
    noise_clip: NonNegativeFloat | None = None

    def __post_init__(self):
        super().__post_init__()
        if self.noise_clip is None:
            object.__setattr__(self, "noise_clip", default_noise_clip(self.noise_std))


@dataclass(frozen=True)
class DubinsParams(DubinsMismatch, DubinsCar):
    """Parameters of the (nominal or true) Dubins car: the car's (:class:`DubinsCar`, first)
    and its mismatch (:class:`DubinsMismatch`)."""


DETERMINISTIC_CLIP = 3.0
"""The clip of a car without noise, where it is never used: the value the identities of
existing calibrations record for every deterministic car."""


def default_noise_clip(noise_std: float) -> float:
    """The clip of the process noise when none is given: three standard deviations.

    ``3 * noise_std`` for a noisy car (the disturbance is ``N(0, noise_std²)`` clipped at
    ``±3σ``, as for the paper's quadrotor); :data:`DETERMINISTIC_CLIP` when ``noise_std`` is
    not positive, where no noise is drawn and the value does not matter. Rounded to 12
    decimals, so that a config dump says 0.3 for ``noise_std: 0.1``.
    """
    return round(3.0 * noise_std, 12) if noise_std > 0 else DETERMINISTIC_CLIP


@nb.njit(cache=True)
def _dubins_step(x, u, params, out):
    """The noiseless step of one state, or of a batch through :meth:`CompiledStep.batch`.

    ``params = [dt, effective speed, turn gain, heading drift]``; with gain 1 and drift 0 the
    turn is exactly ``dt * u``.
    """
    dt, v = params[0], params[1]
    out[0] = x[0] + dt * (v * np.cos(x[2]))
    out[1] = x[1] + dt * (v * np.sin(x[2]))
    out[2] = x[2] + dt * (params[2] * u[0] + params[3])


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
    heading_index = 2
    angle_indices = (2,)
    state_dim = 3
    control_dim = 1
    state_names = ("x", "y", "theta")
    control_names = ("turn_rate",)

    def __init__(self, params: DubinsParams | None = None):
        self.params = params or DubinsParams()
        p = self.params
        self.dt = p.dt
        self.control_lower = np.array([-p.max_turn_rate])
        self.control_upper = np.array([p.max_turn_rate])
        self.state_lower = np.full(3, -np.inf)
        self.state_upper = np.full(3, np.inf)
        self.stochastic = p.noise_std > 0
        speed = p.speed * (1.0 - p.beta)
        self._step = CompiledStep(_dubins_step, np.array([p.dt, speed, p.turn_gain,
                                                          p.heading_drift]))

    def step(self, states, controls, rng=None):
        out = self._step.batch(states, controls)
        if self.stochastic:
            if rng is None:
                raise ValueError("the noisy Dubins car needs an rng to step")
            p = self.params
            w = np.clip(p.noise_std * rng.standard_normal((out.shape[0], 3)), -p.noise_clip,
                        p.noise_clip)
            out += self.dt * w
        return out

    def _rollout_in_time(self, states, controls):
        """The noiseless car's rollout by numpy calls over whole trajectories
        (:meth:`Dynamics.rollout`).

        The step's heading update and, given the headings, its position updates are running
        sums: ``np.add.accumulate`` adds the same increments (computed by the same
        expressions as :func:`_dubins_step`) in the same order as the step loop, so the
        states are identical to the loop's, bit for bit, while a 250-step rollout (every
        plan's verification does one) takes about 0.05 ms instead of 3 ms. A subclass with its own
        :meth:`step` keeps the loop.
        """
        if type(self).step is not Dubins.step:
            return False
        dt, v, gain, drift = self._step.params
        turn = dt * (gain * controls[:, :, 0] + drift)
        heading = np.add.accumulate(np.concatenate([states[:, :1, 2], turn], axis=1), axis=1)
        moves = (np.cos(heading[:, :-1]), np.sin(heading[:, :-1]))
        for d, trig in enumerate(moves):
            steps = np.concatenate([states[:, :1, d], dt * (v * trig)], axis=1)
            states[:, :, d] = np.add.accumulate(steps, axis=1)
        states[:, :, 2] = heading
        return True

    def step_with_jacobians(self, states, controls):
        x = np.asarray(states, dtype=float)
        nxt = self._step.batch(x, controls)
        b = x.shape[0]
        dx = batched_identity(b, 3)
        speed = self._step.params[1]
        dx[:, 0, 2] = -self.dt * speed * np.sin(x[:, 2])
        dx[:, 1, 2] = self.dt * speed * np.cos(x[:, 2])
        du = np.zeros((b, 3, 1))
        du[:, 2, 0] = self.dt * self.params.turn_gain
        return nxt, dx, du

    def initial_state(self, position, rng):
        """Start at ``position`` with a heading uniform in ``[-π, π)``."""
        return np.array([position[0], position[1], rng.uniform(-np.pi, np.pi)])

    def compiled_step(self) -> CompiledStep | None:
        return None if self.stochastic else self._step

    def describe(self) -> dict:
        return {"name": self.name, **asdict(self.params)}
