"""Time-varying LQR tracking: gains from a finite-horizon Riccati recursion along the plan.

Along a plan ``(ū, x̂)`` the nominal model is linearised once, in one batched call of
:meth:`~cct_drake.dynamics.Dynamics.step_with_jacobians`:
``δx_{t+1} ≈ A_t δx_t + B_t δu_t`` with ``A_t = ∂f̂/∂x``, ``B_t = ∂f̂/∂u`` at ``(x̂_t, ū_t)``.
The finite-horizon discrete-time LQR minimising
``Σ_t (δx_t' Q δx_t + δu_t' R δu_t) + δx_T' Q_T δx_T`` gives ``δu_t = K_t δx_t`` by the
backward recursion (:func:`riccati_gains`)

    P_T = Q_T,   S_t = R + B_t' P_{t+1} B_t,   K_t = -S_t⁻¹ B_t' P_{t+1} A_t,
    P_t = Q + A_t' P_{t+1} (A_t + B_t K_t).

``Q``, ``R`` and ``Q_T`` are diagonal: ``state_weights``, ``control_weights`` and
``terminal_weights`` (default: ``state_weights``).

Default weights (:data:`DEFAULT_WEIGHTS`), by Bryson's rule: each weight is one over the
square of the largest deviation of that coordinate (or feedback control) one is willing to
accept, so every term of the cost is about one at that deviation.

* Dubins car ``(x, y, θ)`` and turn rate: 0.1 units of position, 0.1 rad of heading, and a
  feedback turn rate of 0.5 rad/s (half the bound, so that a plan's own turns keep room).
* Planar quadrotor ``(x, y, θ, v_x, v_y, ω)`` and ``(δT, τ)``: 0.05 units of position (about
  the tube one hopes for), 0.1 rad of tilt, 0.2 units/s of velocity, 0.5 rad/s of angular
  rate; feedback thrust 5 and torque 1, a quarter of the bounds ``|δT| <= 20``, ``|τ| <= 4``.

The cost is a sum over steps, so a finer step scales ``Q`` and ``R`` alike and leaves the
(continuous-time) feedback about the same: the weights do not depend on ``Δt``. They were not
tuned on the measured tables; ``experiments/bench_closed_loop.py`` prints the tracking error
and how often the saturation is active under them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numba as nb
import numpy as np

from cct_drake.bounds import STRICT, PositiveFloat, check_fields
from cct_drake.controllers.base import TrackingLaw
from cct_drake.dynamics import Dynamics

DEFAULT_WEIGHTS: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = {
    "dubins": ((100.0, 100.0, 100.0), (4.0,)),  # 1/0.1², 1/0.1², 1/0.1²; 1/0.5²
    # 1/0.05², 1/0.05², 1/0.1², 1/0.2², 1/0.2², 1/0.5²; 1/5², 1/1²
    "quadrotor": ((400.0, 400.0, 100.0, 25.0, 25.0, 4.0), (0.04, 1.0)),
}
"""``(state weights, control weights)`` per model name when the config gives none (Bryson's
rule; see the module docstring)."""


@dataclass(frozen=True)
class LQROptions:
    """Options of the LQR tracking law (the ``execution`` section with ``controller: lqr``).

    Attributes
    ----------
    state_weights : tuple of float, optional
        Diagonal of ``Q`` (one per state coordinate); default :data:`DEFAULT_WEIGHTS`.
    control_weights : tuple of float, optional
        Diagonal of ``R`` (one per control); default :data:`DEFAULT_WEIGHTS`.
    terminal_weights : tuple of float, optional
        Diagonal of ``Q_T``; default ``state_weights``.
    """

    __pydantic_config__: ClassVar = STRICT
    name: ClassVar[str] = "lqr"

    state_weights: tuple[PositiveFloat, ...] | None = None
    control_weights: tuple[PositiveFloat, ...] | None = None
    terminal_weights: tuple[PositiveFloat, ...] | None = None

    def __post_init__(self):
        check_fields(self)


def riccati_gains(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray,
                  q_final: np.ndarray) -> np.ndarray:
    """Finite-horizon discrete-time LQR gains of a time-varying linear system.

    Parameters
    ----------
    a : numpy.ndarray, shape (T, n, n)
    b : numpy.ndarray, shape (T, n, m)
    q, r, q_final : numpy.ndarray, shapes (n, n), (m, m), (n, n)
        Stage state, stage control and terminal state weights.

    Returns
    -------
    numpy.ndarray, shape (T, m, n)
        ``K_t`` with ``δu_t = K_t δx_t`` optimal for the cost of the module docstring.

    The recursion is sequential in time and each step is a handful of products of 6 x 6
    matrices, so numpy's per-call overhead dominated it (about 200 ms for 2,500 steps): it
    runs compiled (:func:`_riccati_kernel`, a few ms).
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    horizon, n, m = b.shape
    gains = np.empty((horizon, m, n))
    _riccati_kernel(np.ascontiguousarray(a), np.ascontiguousarray(b),
                    np.ascontiguousarray(a.transpose(0, 2, 1)),
                    np.ascontiguousarray(b.transpose(0, 2, 1)), np.asarray(q, dtype=float),
                    np.asarray(r, dtype=float), np.array(q_final, dtype=float), gains)
    return gains


@nb.njit(cache=True)
def _product(x, y, out, add=None):
    """``out = x @ y`` (plus ``add``) by loops: numba's ``@`` needs scipy's BLAS."""
    for i in range(x.shape[0]):
        for j in range(y.shape[1]):
            acc = 0.0 if add is None else add[i, j]
            for k in range(x.shape[1]):
                acc += x[i, k] * y[k, j]
            out[i, j] = acc


@nb.njit(cache=True)
def _solve_spd(s, g, out):
    """``out = s⁻¹ g`` for a symmetric positive definite ``s`` (Cholesky, by loops)."""
    m = s.shape[0]
    low = np.zeros((m, m))
    for i in range(m):
        for j in range(i + 1):
            acc = s[i, j]
            for k in range(j):
                acc -= low[i, k] * low[j, k]
            low[i, j] = np.sqrt(acc) if i == j else acc / low[j, j]
    for c in range(g.shape[1]):
        for i in range(m):  # forward: low y = g
            acc = g[i, c]
            for k in range(i):
                acc -= low[i, k] * out[k, c]
            out[i, c] = acc / low[i, i]
        for i in range(m - 1, -1, -1):  # backward: low' x = y
            acc = out[i, c]
            for k in range(i + 1, m):
                acc -= low[k, i] * out[k, c]
            out[i, c] = acc / low[i, i]


@nb.njit(cache=True)
def _riccati_kernel(a, b, a_t, b_t, q, r, q_final, gains):
    """The backward recursion of :func:`riccati_gains`, writing ``K_t`` into ``gains``;
    ``a_t``, ``b_t`` are the transposes of ``a``, ``b`` (contiguous)."""
    horizon, n, m = b.shape
    p = q_final.copy()
    pa, pb, w = np.empty((n, n)), np.empty((n, m)), np.empty((n, n))
    s, g, k = np.empty((m, m)), np.empty((m, n)), np.empty((m, n))
    for t in range(horizon - 1, -1, -1):
        _product(p, a[t], pa)
        _product(p, b[t], pb)
        _product(b_t[t], pb, s, r)  # S = R + B' P B
        _product(b_t[t], pa, g)  # B' P A
        _solve_spd(s, g, k)
        k *= -1.0
        gains[t] = k
        _product(pb, k, w, pa)  # P A + P B K
        _product(a_t[t], w, p, q)  # P = Q + A' (P A + P B K)
        for i in range(n):  # keep it symmetric against rounding
            for j in range(i):
                p[i, j] = p[j, i] = 0.5 * (p[i, j] + p[j, i])


class LQRTracker(TrackingLaw):
    """Time-varying LQR along each plan, on the nominal model's Jacobians.

    Parameters
    ----------
    nominal : Dynamics
        The planners' model; it must provide
        :meth:`~cct_drake.dynamics.Dynamics.step_with_jacobians`.
    options : LQROptions
    """

    name = "lqr"

    def __init__(self, nominal: Dynamics, options: LQROptions | None = None):
        super().__init__(nominal)
        options = options or LQROptions()
        defaults = DEFAULT_WEIGHTS.get(nominal.name)
        if defaults is None and (options.state_weights is None
                                 or options.control_weights is None):
            raise ValueError(f"execution.state_weights: the lqr controller has no default "
                             f"weights for the {nominal.name} system; give state_weights and "
                             "control_weights")
        state = options.state_weights or defaults[0]
        control = options.control_weights or defaults[1]
        terminal = options.terminal_weights or state
        for key, weights, size in (("state_weights", state, nominal.state_dim),
                                   ("control_weights", control, nominal.control_dim),
                                   ("terminal_weights", terminal, nominal.state_dim)):
            if len(weights) != size:
                raise ValueError(f"execution.{key}: {len(weights)} weights for the "
                                 f"{nominal.name} system's {size} coordinates")
        self.state_weights = tuple(float(w) for w in state)
        self.control_weights = tuple(float(w) for w in control)
        self.terminal_weights = tuple(float(w) for w in terminal)

    @classmethod
    def from_options(cls, options: LQROptions, nominal: Dynamics) -> LQRTracker:
        return cls(nominal, options)

    def gains(self, controls, nominal_states):
        _, a, b = self.nominal.step_with_jacobians(nominal_states[:-1], controls)
        return riccati_gains(a, b, np.diag(self.state_weights), np.diag(self.control_weights),
                             np.diag(self.terminal_weights))

    def identity(self) -> dict:
        """The controller and its resolved weights (defaults written out)."""
        return {"controller": self.name, "state_weights": list(self.state_weights),
                "control_weights": list(self.control_weights),
                "terminal_weights": list(self.terminal_weights)}
