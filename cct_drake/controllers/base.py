"""Executing a plan on a system: open loop, or tracked by a feedback law fixed beforehand.

A plan is a control sequence ``ū`` (T, m) and the nominal trajectory ``x̂`` (T + 1, n) that the
nominal model makes of it (the certificate's re-rollout, around which the tube lies). A
*tracking law* turns it, once per plan, into a :class:`TrackingPlan`: ``ū``, ``x̂`` and
time-varying gains ``K_t`` (T, m, n). Executing a tracking plan on a system (any
:class:`~cct_drake.dynamics.Dynamics`: a true system, or the nominal model itself) applies

    u_t = sat(ū_t + K_t (x_t - x̂_t)),

with the angle coordinates' errors wrapped to ``[-π, π)`` and ``sat`` the clip to the
nominal model's control bounds (:func:`execute`). Without gains (the open-loop law, the
paper's and the default) the execution is the system's own ``rollout`` of ``ū``, bit for bit.

A law is registered by name in :data:`cct_drake.registry.CONTROLLERS` with its options class
(the ``execution`` config section, ``controller: <name>``) and ``build(options, nominal)``;
the built-in ones are ``open-loop`` (here) and ``lqr`` (:mod:`cct_drake.controllers.lqr`).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from cct_drake.bounds import STRICT
from cct_drake.dynamics import Dynamics


@dataclass(frozen=True, eq=False)
class TrackingPlan:
    """A plan as it is executed: controls, nominal states and the feedback gains.

    Attributes
    ----------
    controls : numpy.ndarray, shape (T, m)
        The planned controls ``ū``.
    nominal_states : numpy.ndarray, shape (T + 1, n)
        The nominal model's rollout ``x̂`` of ``ū`` from the start state.
    gains : numpy.ndarray, shape (T, m, n), or None
        ``K_t``; None executes the plan open loop.
    control_lower, control_upper : numpy.ndarray, shape (m,)
        The saturation bounds (the nominal model's control bounds).
    angle_indices : tuple of int
        State coordinates whose tracking error is wrapped to ``[-π, π)``.
    """

    controls: np.ndarray
    nominal_states: np.ndarray
    gains: np.ndarray | None
    control_lower: np.ndarray
    control_upper: np.ndarray
    angle_indices: tuple[int, ...] = ()

    def unsaturated(self, t: int, states: np.ndarray) -> np.ndarray:
        """``ū_t + K_t (x_t - x̂_t)`` ``(B, m)`` for states ``(B, n)``, before the clip."""
        error = states - self.nominal_states[t]
        if self.angle_indices:
            idx = list(self.angle_indices)
            error[:, idx] = wrap_angle(error[:, idx])
        return self.controls[t] + error @ self.gains[t].T

    def saturate(self, controls: np.ndarray) -> np.ndarray:
        """``controls`` clipped to the control bounds."""
        return np.clip(controls, self.control_lower, self.control_upper)


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles (radians) wrapped to ``[-π, π)``."""
    return (angle + np.pi) % (2 * np.pi) - np.pi


def execute(dynamics: Dynamics, plan: TrackingPlan, x_init: np.ndarray,
            rng: np.random.Generator | None = None, saturated: list | None = None
            ) -> np.ndarray:
    """Execute ``plan`` on ``dynamics`` from ``x_init``; the states ``(T + 1, n)``.

    Open loop (``plan.gains`` None) this is ``dynamics.rollout(x_init, plan.controls, rng)``;
    closed loop each step feeds back the tracking error (:meth:`TrackingPlan.unsaturated`,
    clipped) and draws the disturbance from ``rng`` as ``rollout`` does
    (:meth:`~cct_drake.dynamics.Dynamics.run_policy`). ``saturated``, if
    given, receives per step whether the clip changed a control (for the benchmark's saturation
    count).
    """
    if plan.gains is None:
        return dynamics.rollout(x_init, plan.controls, rng)

    def policy(t, states):
        raw = plan.unsaturated(t, states)
        u = plan.saturate(raw)
        if saturated is not None:
            saturated.append(bool(np.any(u != raw)))
        return u

    return dynamics.run_policy(x_init, policy, plan.controls.shape[0], rng)


class TrackingLaw(abc.ABC):
    """How plans are executed: builds each plan's :class:`TrackingPlan` from the nominal
    model, before any execution (so the law is fixed before calibration sees a system)."""

    name: str

    def __init__(self, nominal: Dynamics):
        self.nominal = nominal

    @abc.abstractmethod
    def gains(self, controls: np.ndarray, nominal_states: np.ndarray) -> np.ndarray | None:
        """``K_t`` ``(T, m, n)`` along the plan, or None for open loop."""

    def track(self, controls: np.ndarray, nominal_states: np.ndarray | None = None,
              x_init: np.ndarray | None = None) -> TrackingPlan:
        """The plan ``controls`` as executed under this law.

        ``nominal_states`` is the nominal rollout of ``controls``; without it, it is rolled
        out from ``x_init``.
        """
        controls = np.asarray(controls, dtype=float)
        if nominal_states is None:
            nominal_states = self.nominal.rollout(x_init, controls)
        model = self.nominal
        return TrackingPlan(controls, np.asarray(nominal_states, dtype=float),
                            self.gains(controls, nominal_states), model.control_lower,
                            model.control_upper, tuple(model.angle_indices))

    @property
    def closed_loop(self) -> bool:
        """Whether the law feeds back anything (False for open loop)."""
        return True

    def identity(self) -> dict:
        """What the law computes (its name and resolved options), for binding a calibration
        to it."""
        return {"controller": self.name}


@dataclass(frozen=True)
class OpenLoopOptions:
    """The paper's execution: the planned controls as they are (no options)."""

    __pydantic_config__: ClassVar = STRICT
    name: ClassVar[str] = "open-loop"


class OpenLoop(TrackingLaw):
    """The open-loop law: no gains, the execution is the system's rollout of ``ū``."""

    name = "open-loop"

    def gains(self, controls, nominal_states):
        return None

    @property
    def closed_loop(self) -> bool:
        return False

    @classmethod
    def from_options(cls, options: OpenLoopOptions, nominal: Dynamics) -> OpenLoop:
        return cls(nominal)
