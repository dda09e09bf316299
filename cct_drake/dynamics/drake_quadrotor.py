"""A planar quadrotor simulated by Drake: a true system that no formula of the package is.

The vehicle is a Drake ``MultibodyPlant``: one rigid body (mass ``m``, inertia ``I`` about the
plane's normal) on a ``PlanarJoint`` (``x``, ``y``, ``θ``; gravity along ``-y``), with two
propellers (Drake's ``Propeller``) at ``±arm_length`` along the body's x-axis, each pushing
along the body's y-axis. What the package's model (:mod:`cct_drake.dynamics.quadrotor`)
lacks:

* **rotor lag** — each propeller's thrust follows its command through a first-order lag of
  time constant ``rotor_time_constant`` (a Drake ``LinearSystem``; none at 0);
* **linear drag** — the joint's viscous damping: ``-linear_drag · v`` on the translation,
  ``-angular_drag · ω`` on the rotation;
* **continuous time** — Drake's ``Simulator`` integrates it (second-order Runge-Kutta, fixed
  steps of ``dt / substeps``) where the package's model takes one explicit Euler step of
  ``dt``.

A plan's control ``(δT, τ)`` is held zero-order over each step of ``dt`` and mixed into the
propellers' commands ``T_total / 2 ∓ τ / (2 · arm_length)``, ``T_total = m g + δT``; the
rotors start at hover. The disturbance is the paper's (``N(0, noise_std²)`` clipped to
``±noise_clip``, an acceleration on ``v_x``, ``v_y``, ``ω``), drawn once per step from the
generator as :meth:`PlanarQuadrotor.disturbance` draws it and applied as a generalized force
held over the step, so with no lag and no drag the simulated vehicle and the package's model
see the same noise and differ only by the integration (a first-order difference in ``dt``).

The rotor states are the simulation's own: an execution is simulated whole
(:meth:`DrakeQuadrotor.rollout`, :meth:`DrakeQuadrotor.run_policy`), and :meth:`step` (one
step from a state without its rotor history) starts the rotors at the step's command.
Drake is imported when the model is built.
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from cct_drake.dynamics.base import Dynamics
from cct_drake.dynamics.drake_quadrotor_params import DrakeQuadrotorParams
from cct_drake.dynamics.quadrotor import PlanarQuadrotor, QuadrotorParams


class DrakeQuadrotor(Dynamics):
    """The planar quadrotor simulated by Drake; see the module docstring.

    Parameters
    ----------
    base : QuadrotorParams
        Time step, mass, gravity, inertia, bounds and disturbance (``stochastic`` says whether
        the disturbance is drawn).
    params : DrakeQuadrotorParams
    """

    name = "quadrotor"
    state_dim = 6
    control_dim = 2
    position_indices = (0, 1)
    angle_indices = (2,)

    def __init__(self, base: QuadrotorParams, params: DrakeQuadrotorParams | None = None):
        self.base = base
        self.params = params or DrakeQuadrotorParams()
        self._analytic = PlanarQuadrotor(base)  # bounds and the disturbance's draws
        a = self._analytic
        self.dt, self.stochastic = base.dt, base.stochastic
        self.distance_weights = a.distance_weights
        self.control_lower, self.control_upper = a.control_lower, a.control_upper
        self.state_lower, self.state_upper = a.state_lower, a.state_upper

    def _simulator(self):
        """The diagram, its simulator and input ports, built once per process and parameters
        (every calibration task builds its true systems anew; an execution resets it)."""
        from cct_drake.dynamics._drake_quadrotor_diagram import build_simulation

        return build_simulation(self.base, self.params)

    def run_policy(self, x0, policy, horizon, rng=None):
        if self.stochastic and rng is None:
            raise ValueError("the simulated quadrotor is stochastic: it needs an rng")
        sim = self._simulator()
        base = self.base
        states = np.empty((horizon + 1, 6))
        states[0] = x0
        sim.reset(states[0])
        for t in range(horizon):
            u = np.asarray(policy(t, states[t : t + 1]), dtype=float).reshape(2)
            thrust = base.mass * base.gravity + u[0]
            spread = u[1] / (2 * self.params.arm_length)
            force = np.zeros(3)
            if self.stochastic:
                w = self._analytic.disturbance(1, rng)[0]
                force = np.array([base.mass * w[0], base.mass * w[1], base.inertia * w[2]])
            states[t + 1] = sim.advance(np.array([thrust / 2 - spread, thrust / 2 + spread]),
                                        force, (t + 1) * base.dt)
        return states

    def rollout(self, x0, controls, rng=None):
        controls = np.asarray(controls, dtype=float)
        if controls.ndim == 2:
            return self.run_policy(x0, lambda t, x: controls[t], controls.shape[0], rng)
        x0 = np.broadcast_to(np.asarray(x0, dtype=float), (controls.shape[0], 6))
        return np.stack([self.run_policy(x, lambda t, _, c=c: c[t], c.shape[0], rng)
                         for x, c in zip(x0, controls, strict=True)])

    def step(self, states, controls, rng=None):
        """One step of each state, its rotors starting at the step's command."""
        return np.stack([self.run_policy(x, lambda t, _, u=u: u, 1, rng)[1]
                         for x, u in zip(np.atleast_2d(states), np.atleast_2d(controls),
                                         strict=True)])

    def describe(self) -> dict:
        return {"name": self.name, "simulator": "drake", **asdict(self.base),
                **asdict(self.params)}
