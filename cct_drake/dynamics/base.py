"""The dynamics interface shared by nominal models, true systems and every planner.

A model is a discrete-time map ``x_{t+1} = f(x_t, u_t)`` (paper eq. ``true-dyn`` /
``proxy-dyn``) with box bounds on controls and states. Every model

* steps and rolls out *batches* in numpy (:meth:`Dynamics.step`, :meth:`Dynamics.rollout`),
  which is what calibration, certificates and evaluation use;
* describes itself to the compiled RRT (:meth:`Dynamics.rrt_model`): a numba step function
  with its parameter vector, and how to sample and compare states;
* may provide values and Jacobians of many steps in one call
  (:meth:`Dynamics.step_with_jacobians`), which gradient-based planners need.

Stochastic true systems draw their disturbance from the ``rng`` passed to ``step``/``rollout``;
deterministic models ignore it.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@lru_cache(maxsize=64)
def _identity_template(batch: int, n: int) -> np.ndarray:
    template = np.broadcast_to(np.eye(n), (batch, n, n)).copy()
    template.flags.writeable = False
    return template


def batched_identity(batch: int, n: int) -> np.ndarray:
    """A fresh ``(batch, n, n)`` stack of identity matrices, the start of a state Jacobian.

    Copied from a cached template: building it anew costs several times more, and
    ``step_with_jacobians`` needs one per call in the trajectory optimizer's inner loop.
    """
    return _identity_template(int(batch), int(n)).copy()


@dataclass(frozen=True, eq=False)
class RRTModel:
    """What the compiled RRT needs to know about a model.

    Attributes
    ----------
    step : numba dispatcher
        ``step(x (n,), u (m,), params (p,), out (n,))`` writes the next state into ``out``.
        It must compute exactly what :meth:`Dynamics.step` computes.
    params : numpy.ndarray, shape (p,)
        Parameter vector passed to ``step``.
    sample_lower, sample_upper : numpy.ndarray, shape (n,)
        Bounds for sampling the non-position coordinates (position bounds are the workspace).
    distance_weights : numpy.ndarray, shape (n,)
        Weights of the squared coordinates in the nearest-neighbour metric.
    wrap_angles : numpy.ndarray of bool, shape (n,)
        Coordinates compared modulo 2π.
    """

    step: object
    params: np.ndarray
    sample_lower: np.ndarray
    sample_upper: np.ndarray
    distance_weights: np.ndarray
    wrap_angles: np.ndarray


class Dynamics(abc.ABC):
    """A discrete-time model with batched numpy evaluation.

    Subclasses set ``name``, ``state_dim``, ``control_dim``, ``dt``, the bound arrays,
    ``position_indices`` (and ``heading_index`` if they have one), and implement :meth:`step`.
    """

    name: str
    state_dim: int
    control_dim: int
    dt: float
    control_lower: np.ndarray
    control_upper: np.ndarray
    state_lower: np.ndarray
    state_upper: np.ndarray
    position_indices: tuple[int, int] = (0, 1)
    heading_index: int | None = None
    """The state coordinate that is the direction of travel, if the model has one."""
    stochastic: bool = False

    @property
    def control_mid(self) -> np.ndarray:
        """The middle of the control bounds, ``(m,)``."""
        return 0.5 * (self.control_lower + self.control_upper)

    @abc.abstractmethod
    def step(self, states: np.ndarray, controls: np.ndarray, rng=None) -> np.ndarray:
        """Next states ``(B, n)`` from states ``(B, n)`` and controls ``(B, m)``."""

    def rollout(self, x0, controls, rng: np.random.Generator | None = None) -> np.ndarray:
        """Roll out control sequences from an initial state.

        Parameters
        ----------
        x0 : array_like, shape (n,) or (B, n)
        controls : array_like, shape (T, m) or (B, T, m)
        rng : numpy.random.Generator, optional
            Source of the disturbance for stochastic systems (required for them).

        Returns
        -------
        numpy.ndarray, shape (T + 1, n) or (B, T + 1, n)
            States ``x_0 .. x_T`` with ``x_0 = x0``.
        """
        controls = np.asarray(controls, dtype=float)
        single = controls.ndim == 2
        if single:
            controls = controls[None]
        if controls.ndim != 3 or controls.shape[2] != self.control_dim:
            raise ValueError(
                f"controls must have shape (T, {self.control_dim}) or (B, T, {self.control_dim}),"
                f" got {controls.shape}"
            )
        if self.stochastic and rng is None:
            raise ValueError(f"{self.name} is stochastic: rollout needs an rng")
        batch, horizon = controls.shape[:2]
        states = np.empty((batch, horizon + 1, self.state_dim))
        states[:, 0] = np.broadcast_to(np.asarray(x0, dtype=float), (batch, self.state_dim))
        for t in range(horizon):
            states[:, t + 1] = self.step(states[:, t], controls[:, t], rng)
        return states[0] if single else states

    def step_with_jacobians(self, states: np.ndarray, controls: np.ndarray):
        """Next states and Jacobians for a batch of steps.

        Returns
        -------
        next_states : numpy.ndarray, shape (B, n)
        dx : numpy.ndarray, shape (B, n, n)
            ``d x_{t+1} / d x_t``.
        du : numpy.ndarray, shape (B, n, m)
            ``d x_{t+1} / d u_t``.
        """
        raise NotImplementedError(f"{self.name} does not provide Jacobians")

    def initial_state(self, position: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A start state at ``position`` as the problem distribution draws it (rest zero)."""
        x = np.zeros(self.state_dim)
        x[list(self.position_indices)] = position
        return x

    def controls_within_bounds(self, controls: np.ndarray, tol: float = 0.0) -> bool:
        c = np.asarray(controls)
        return bool(np.all(c >= self.control_lower - tol) and np.all(c <= self.control_upper + tol))

    def states_within_bounds(self, states: np.ndarray, tol: float = 0.0) -> bool:
        s = np.asarray(states)
        return bool(np.all(s >= self.state_lower - tol) and np.all(s <= self.state_upper + tol))

    @abc.abstractmethod
    def rrt_model(self) -> RRTModel:
        """The description of this model that the compiled RRT consumes."""

    def describe(self) -> dict:
        """Parameters of the model, for result metadata."""
        return {"name": self.name, "dt": self.dt}

    def identity(self) -> dict:
        """What the model computes, for binding a calibration to it: the name and every
        parameter (:meth:`describe` unless that also holds incidental facts such as a path)."""
        return self.describe()

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v}" for k, v in self.describe().items() if k != "name")
        return f"{type(self).__name__}({params})"
