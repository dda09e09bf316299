"""How the kinodynamic RRT samples and compares states: its own concern, not the model's.

:class:`StateSampler` gives the box the RRT draws the non-position coordinates of a sample
from (the position is drawn from the workspace, or is the goal's centre); :class:`DistanceMetric`
the weighted squared distance by which it picks the node nearest a sample. Both can be given
to :class:`~cct_drake.planners.rrt.RRTPlanner`; their defaults (:meth:`StateSampler.default`,
:meth:`DistanceMetric.default`) follow from what the model states about its state space —
bounds, angle coordinates, distance weights — and reproduce, for the shipped models, the
numbers the RRT has always used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cct_drake.dynamics import Dynamics


def _vector(values, n: int, what: str, dtype=np.float64) -> np.ndarray:
    array = np.ascontiguousarray(values, dtype=dtype)
    if array.shape != (n,):
        raise ValueError(f"{what} must have shape ({n},), got {array.shape}")
    return array


@dataclass(frozen=True, eq=False)
class StateSampler:
    """The box of the RRT's random samples outside the position coordinates.

    Attributes
    ----------
    lower, upper : numpy.ndarray, shape (n,)
        Each coordinate is drawn uniformly from ``[lower, upper)``; the position coordinates'
        draws are made (so the random stream does not depend on the model's layout) and then
        replaced by a workspace point.
    """

    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self):
        lower = np.ascontiguousarray(self.lower, dtype=np.float64)
        upper = _vector(self.upper, lower.size, "sampler upper bound")
        if lower.ndim != 1 or not np.all(np.isfinite(lower) & np.isfinite(upper)):
            raise ValueError("sampler bounds must be finite vectors")
        if np.any(lower > upper):
            bad = np.flatnonzero(lower > upper).tolist()
            raise ValueError(f"sampler lower bound exceeds the upper one at coordinates {bad}")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    @classmethod
    def default(cls, dynamics: Dynamics) -> StateSampler:
        """The model's state bounds; an unbounded angle within ``[-π, π]``; positions 0.

        Raises
        ------
        ValueError
            A coordinate other than a position or an angle is unbounded: give the sampler.
        """
        lower = np.array(dynamics.state_lower, dtype=float)
        upper = np.array(dynamics.state_upper, dtype=float)
        for d in dynamics.angle_indices:
            if not np.isfinite(lower[d]) or not np.isfinite(upper[d]):
                lower[d], upper[d] = -np.pi, np.pi
        positions = list(dynamics.position_indices)
        lower[positions] = upper[positions] = 0.0
        unbounded = np.flatnonzero(~(np.isfinite(lower) & np.isfinite(upper)))
        if unbounded.size:
            raise ValueError(f"{dynamics.name}: state coordinates {unbounded.tolist()} are "
                             "unbounded; give the RRT a StateSampler")
        return cls(lower, upper)


@dataclass(frozen=True, eq=False)
class DistanceMetric:
    """The RRT's nearest-neighbour metric ``Σ_d weights[d] · diff_d² + time_weight · t²``.

    ``t`` is the node's plan time (its depth in the tree times ``dt``). With a positive
    ``time_weight`` a sample is reached from an earlier node rather than a late one close
    to it, which shortens the plans: where deviations grow along a plan (the quadrotor's
    disturbance, a slowdown) shorter plans get smaller radii.

    Attributes
    ----------
    weights : numpy.ndarray, shape (n,)
        Non-negative weights of the squared coordinate differences.
    wrap : numpy.ndarray of bool, shape (n,)
        Coordinates whose difference is taken modulo 2π (the shorter way round).
    time_weight : float
        Weight of the squared plan time, in the metric's units per s² (0: the state alone).
    """

    weights: np.ndarray
    wrap: np.ndarray
    time_weight: float = 0.0

    def __post_init__(self):
        weights = np.ascontiguousarray(self.weights, dtype=np.float64)
        if weights.ndim != 1 or not np.all(np.isfinite(weights) & (weights >= 0)):
            raise ValueError("metric weights must be a vector of finite non-negative numbers")
        object.__setattr__(self, "weights", weights)
        object.__setattr__(self, "wrap", _vector(self.wrap, weights.size, "metric wrap", bool))
        if isinstance(self.time_weight, bool) or not isinstance(self.time_weight, int | float) \
                or not (np.isfinite(self.time_weight) and self.time_weight >= 0):
            raise ValueError(f"metric time_weight must be a finite number >= 0, "
                             f"got {self.time_weight!r}")
        object.__setattr__(self, "time_weight", float(self.time_weight))

    @classmethod
    def default(cls, dynamics: Dynamics, time_weight: float = 0.0,
                euclidean: bool = False) -> DistanceMetric:
        """The model's distance weights (all 1 if it states none, or with ``euclidean``: the
        unweighted metric of OMPL's real-vector spaces); its angles wrapped where their bounds
        let two values differ by more than π (elsewhere wrapping changes nothing).
        """
        n = dynamics.state_dim
        weights = np.ones(n) if euclidean or dynamics.distance_weights is None \
            else dynamics.distance_weights
        wrap = np.zeros(n, dtype=bool)
        for d in dynamics.angle_indices:
            wrap[d] = not dynamics.state_upper[d] - dynamics.state_lower[d] <= np.pi
        return cls(_vector(weights, n, f"{dynamics.name}'s distance_weights"), wrap,
                   float(time_weight))

    def step_time_weight(self, dt: float) -> float:
        """``time_weight`` per step² of a model with period ``dt`` (what the kernel adds to a
        node's distance times its depth squared)."""
        return self.time_weight * dt * dt
