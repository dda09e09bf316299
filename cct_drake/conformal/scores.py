"""Nonconformity scores: how far a true trajectory strays from its nominal one.

A score turns a pair of trajectories into per-step deviations ``d_t`` and fixes the tube that
the conformal quantile ``q`` buys: the true state at step ``t`` is within ``radius_t(q)`` of the
nominal state. The calibration score of a problem is the largest ``d_t`` over its calibration
plans (and noise draws) and over ``t`` (paper eq. ``ideal-score``, Rem. ``practical-score``).
"""

from __future__ import annotations

import abc

import numpy as np


class TrajectoryScore(abc.ABC):
    """A nonconformity score over trajectories."""

    name: str

    @abc.abstractmethod
    def deviations(self, nominal_states, true_states) -> np.ndarray:
        """Per-step deviations ``(..., T + 1)`` of trajectories ``(..., T + 1, n)``."""

    @abc.abstractmethod
    def radii(self, q: float, n_states: int) -> np.ndarray:
        """Tube radius of each of ``n_states`` steps, ``(n_states,)``, for quantile ``q``."""

    def score(self, nominal_states, true_states) -> float:
        """Largest deviation over every step of every given trajectory pair."""
        return float(np.max(self.deviations(nominal_states, true_states)))

    def to_dict(self) -> dict:
        return {"name": self.name}


class FullStateScore(TrajectoryScore):
    """The paper's score: ``||x_t - x̂_t||_2`` over the full state, one radius for every step.

    Example
    -------
    >>> import numpy as np
    >>> FullStateScore().score(np.zeros((3, 2)), np.array([[0, 0], [3, 4], [1, 0]]))
    5.0
    """

    name = "full-state"

    def deviations(self, nominal_states, true_states):
        diff = np.asarray(true_states, dtype=float) - np.asarray(nominal_states, dtype=float)
        return np.sqrt(np.sum(diff * diff, axis=-1))

    def radii(self, q, n_states):
        return np.full(n_states, float(q))


def score_from_dict(data: dict) -> TrajectoryScore:
    """Rebuild a score saved with :meth:`TrajectoryScore.to_dict`."""
    scores = {FullStateScore.name: FullStateScore}
    if data.get("name") not in scores:
        raise ValueError(f"unknown score {data.get('name')!r}; known: {sorted(scores)}")
    return scores[data["name"]]()
