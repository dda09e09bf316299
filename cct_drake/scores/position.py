"""The deviation over the position coordinates only, one radius at every step.

The free and goal sets are cylinders ``{x : p(x) ∈ F}`` over planar sets ``F``, so
``p(x_t) ∈ F`` follows from ``||p(x_t) - p(x̂_t)|| <= q`` and the disc ``B(p(x̂_t), q) ⊆ F``
-- which is what the certificate checks -- whatever the other coordinates do. The guarantee is
unchanged and the deviation is never larger than the full-state one, so ``q`` is never larger
either.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from cct_drake.registry import SCORES, Kind
from cct_drake.scores.base import PerStepMeasure, Score, ScoreConfig, euclidean_norm
from cct_drake.scores.sup import Sup


class Position(PerStepMeasure):
    """``d_t = ||p(x_t) - p(x̂_t)||_2``, ``(..., T + 1)``.

    Parameters
    ----------
    position_indices : tuple of int
        The state coordinates the free and goal sets depend on (``Dynamics.position_indices``).
    """

    def __init__(self, position_indices=(0, 1)):
        self.position_indices = tuple(int(i) for i in position_indices)
        if not self.position_indices or len(set(self.position_indices)) != len(
            self.position_indices
        ):
            raise ValueError(f"position_indices must be non-empty and distinct, got "
                             f"{position_indices}")

    def normalized_deviations(self, nominal_states, true_states) -> np.ndarray:
        idx = list(self.position_indices)
        diff = np.asarray(true_states, dtype=float)[..., idx] - np.asarray(
            nominal_states, dtype=float
        )[..., idx]
        return euclidean_norm(diff)


class PositionScore(Score):
    """``||p(x_t) - p(x̂_t)||_2`` over the position coordinates only, one radius for every step.

    Parameters
    ----------
    position_indices : tuple of int

    Example
    -------
    >>> import numpy as np
    >>> PositionScore((0, 1)).score(np.zeros((2, 3)), np.array([[0, 0, 0], [3, 4, 9]]))
    5.0
    """

    name = "position"

    def __init__(self, position_indices=(0, 1)):
        super().__init__(Position(position_indices), Sup())

    def to_dict(self):
        return {"name": self.name, "position_indices": list(self.measure.position_indices)}

    @classmethod
    def from_dict(cls, data):
        return cls(tuple(data["position_indices"]))

    @classmethod
    def from_spec(cls, spec, dynamics, fit_envelopes=None, fit_indices=()):
        return cls(dynamics.position_indices)

    def __repr__(self):
        return f"PositionScore({self.measure.position_indices})"


class PositionScoreConfig(ScoreConfig):
    """The largest position deviation over the horizon."""

    name: ClassVar[str] = "position"


SCORES.register(Kind(PositionScoreConfig, PositionScore))
