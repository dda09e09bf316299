"""The dynamics interface shared by nominal models, true systems and every planner.

A model is a discrete-time map ``x_{t+1} = f(x_t, u_t)`` (paper eq. ``true-dyn`` /
``proxy-dyn``) with box bounds on controls and states. Every model

* steps and rolls out *batches* in numpy (:meth:`Dynamics.step`, :meth:`Dynamics.rollout`),
  which is what calibration, certificates and evaluation use;
* may offer its step compiled (:meth:`Dynamics.compiled_step`): a numba function of one state
  with its parameter vector, which the compiled RRT calls; a model without one serves every
  component but the RRT;
* may provide values and Jacobians of many steps in one call
  (:meth:`Dynamics.step_with_jacobians`), which gradient-based planners need.

A model whose step is a compiled function writes it once: :meth:`CompiledStep.batch` runs the
same function's Python source on a whole batch with numpy, so the numpy and the compiled step
are one text (they may still differ in the last bit where numpy's and the C library's ``sin``
or ``exp`` do).

Besides bounds, a model states two facts about its state space that planners comparing states
use: which coordinates are angles (``angle_indices``) and how the squared coordinate
differences weigh against each other (``distance_weights``, as OMPL's compound state spaces
weigh their parts); how a planner samples and compares states is its own affair.

Stochastic true systems draw their disturbance from the ``rng`` passed to ``step``/``rollout``;
deterministic models ignore it.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from functools import lru_cache
from typing import ClassVar

import numpy as np

from cct_drake.bounds import STRICT, check_fields


class Params:
    """Base of a model's parameter dataclass (``@dataclass(frozen=True)`` subclasses).

    Its fields, typed with :mod:`cct_drake.bounds`, are checked when it is built
    (:func:`~cct_drake.bounds.check_fields`), and read strictly where a config section takes
    them (:data:`~cct_drake.bounds.STRICT`): each bound is written once, on its field.
    """

    __pydantic_config__: ClassVar = STRICT

    def __post_init__(self):
        check_fields(self)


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
class CompiledStep:
    """A model's step as a numba function of one state, with its parameter vector.

    Attributes
    ----------
    function : numba dispatcher
        ``function(x (n,), u (m,), params (p,), out (n,))`` writes the next state into ``out``.
        Defined at the top of a module, the RRT's kernel cache can import it by name (else it
        compiles the RRT in every process); for :meth:`batch` it indexes arrays only by their
        first axis.
    params : numpy.ndarray, shape (p,)
        Parameter vector passed to ``function``.
    """

    function: object
    params: np.ndarray

    def batch(self, states: np.ndarray, controls: np.ndarray) -> np.ndarray:
        """The same step on a batch, by running ``function``'s Python source with numpy.

        Parameters
        ----------
        states : numpy.ndarray, shape (B, n)
        controls : numpy.ndarray, shape (B, m)

        Returns
        -------
        numpy.ndarray, shape (B, n)
            Next states. The function sees the transposed views, so its ``x[d]`` is the
            column of coordinate ``d`` and each line of it is one vectorised numpy operation.
        """
        x = np.asarray(states, dtype=float)
        out = np.empty_like(x)
        self.function.py_func(x.T, np.asarray(controls, dtype=float).T, self.params, out.T)
        return out


class Dynamics(abc.ABC):
    """A discrete-time model with batched numpy evaluation.

    Subclasses set ``name``, ``state_dim``, ``control_dim``, ``dt``, the bound arrays,
    ``position_indices`` (and ``heading_index``, ``angle_indices``, ``distance_weights`` where
    they apply), and implement :meth:`step`; :meth:`compiled_step` (for the RRT) and
    :meth:`step_with_jacobians` (for trajopt) are optional.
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
    angle_indices: tuple[int, ...] = ()
    """State coordinates that are angles (radians)."""
    distance_weights: tuple[float, ...] | None = None
    """Weights of the squared coordinate differences when states are compared (None: all 1)."""
    stochastic: bool = False
    state_names: tuple[str, ...] = ()
    """Names of the state coordinates, in order (the columns of a recorded execution)."""
    control_names: tuple[str, ...] = ()
    """Names of the control coordinates, in order."""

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
        if self.stochastic or not self._rollout_in_time(states, controls):
            for t in range(horizon):
                states[:, t + 1] = self.step(states[:, t], controls[:, t], rng)
        return states[0] if single else states

    def _rollout_in_time(self, states: np.ndarray, controls: np.ndarray) -> bool:
        """Fill ``states[:, 1:]`` ``(B, T, n)`` from ``states[:, 0]`` and ``controls``
        ``(B, T, m)`` with whole-trajectory numpy operations, bit for bit what the per-step
        loop of :meth:`rollout` gives, and return True; or return False (the default) and
        leave it to the loop. Called for deterministic models only. A model overrides it
        where a step loop of one-row numpy calls is the cost (a plan's verification)."""
        return False

    def execute(self, controls, x_init, rng: np.random.Generator | None = None) -> np.ndarray:
        """The :class:`~cct_drake.dynamics.true_system.Simulator` interface: a model executes
        a plan by its rollout."""
        return self.rollout(x_init, controls, rng)

    def run_policy(self, x0, policy, horizon: int, rng: np.random.Generator | None = None
                   ) -> np.ndarray:
        """One execution whose control at step ``t`` is ``policy(t, x_t)``, a feedback law.

        Parameters
        ----------
        x0 : array_like, shape (n,)
        policy : callable
            ``policy(t, states (1, n)) -> controls (1, m)``.
        horizon : int
            Steps ``T``.
        rng : numpy.random.Generator, optional
            As for :meth:`rollout`.

        Returns
        -------
        numpy.ndarray, shape (T + 1, n)

        A model whose state is more than the package's (a simulated system with rotor states)
        overrides it, as it overrides :meth:`rollout`.
        """
        if self.stochastic and rng is None:
            raise ValueError(f"{self.name} is stochastic: executing a plan needs an rng")
        states = np.empty((horizon + 1, self.state_dim))
        states[0] = x0
        for t in range(horizon):
            states[t + 1] = self.step(states[t : t + 1], policy(t, states[t : t + 1]), rng)[0]
        return states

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

    def compiled_step(self) -> CompiledStep | None:
        """The step as a compiled function of one state, or None if the model has none.

        It must compute exactly what :meth:`step` computes, so a stochastic model returns None.
        Only the compiled RRT needs it.
        """
        return None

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
