"""The tests' toy dynamics models, each defined once: models a user might write in one file.

- :class:`DoubleIntegrator`: a planar double integrator with only numpy steps and Jacobians
  (no compiled step), the model that serves trajopt and that the RRT refuses;
- :class:`Point`: a point moving at the commanded velocity, with a numba step
  (:func:`point_step`) the RRT compiles and caches like a shipped model's.

The example plug-in's single integrator (``tests/plugin_pkg``) is the third: it lives in its
package, as a model kept outside cct_drake does.
"""

import numba as nb
import numpy as np

from cct_drake.dynamics import CompiledStep, Dynamics


class DoubleIntegrator(Dynamics):
    """``p⁺ = p + Δt v``, ``v⁺ = v + Δt u`` in the plane, with the velocity bounded by 1.2 per
    axis (finite state bounds that trajopt enforces) and the controls by 1."""

    name = "double-integrator"
    state_dim, control_dim, dt = 4, 2, 0.1
    control_lower, control_upper = np.full(2, -1.0), np.full(2, 1.0)
    state_lower = np.array([-np.inf, -np.inf, -1.2, -1.2])
    state_upper = np.array([np.inf, np.inf, 1.2, 1.2])
    _a = np.block([[np.eye(2), 0.1 * np.eye(2)], [np.zeros((2, 2)), np.eye(2)]])
    _b = np.vstack([np.zeros((2, 2)), 0.1 * np.eye(2)])

    def step(self, states, controls, rng=None):
        return np.asarray(states, dtype=float) @ self._a.T + (
            np.asarray(controls, dtype=float) @ self._b.T)

    def step_with_jacobians(self, states, controls):
        batch = len(states)
        return (self.step(states, controls), np.broadcast_to(self._a, (batch, 4, 4)),
                np.broadcast_to(self._b, (batch, 4, 2)))


@nb.njit(cache=True)
def point_step(x, u, params, out):
    # params = [dt]
    out[0] = x[0] + params[0] * u[0]
    out[1] = x[1] + params[0] * u[1]


class Point(Dynamics):
    """``x⁺ = x + Δt u`` in the plane, controls bounded by 1 per axis."""

    name = "point"
    state_dim = 2
    control_dim = 2
    dt = 0.1
    control_lower = np.full(2, -1.0)
    control_upper = np.full(2, 1.0)
    state_lower = np.full(2, -np.inf)
    state_upper = np.full(2, np.inf)

    def step(self, states, controls, rng=None):
        return np.asarray(states, dtype=float) + self.dt * np.asarray(controls, dtype=float)

    def compiled_step(self) -> CompiledStep:
        return CompiledStep(point_step, np.array([self.dt]))
