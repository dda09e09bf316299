"""The paper's score: the deviation over the whole state, one radius at every step."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from cct_drake.registry import SCORES, Kind
from cct_drake.scores.base import PerStepMeasure, Score, ScoreConfig, euclidean_norm
from cct_drake.scores.sup import Sup


class FullState(PerStepMeasure):
    """``d_t = ||x_t - x̂_t||_2`` over the full state, ``(..., T + 1)``."""

    def normalized_deviations(self, nominal_states, true_states) -> np.ndarray:
        return euclidean_norm(np.asarray(true_states, dtype=float)
                              - np.asarray(nominal_states, dtype=float))


class FullStateScore(Score):
    """The paper's score: ``||x_t - x̂_t||_2`` over the full state, one radius for every step.

    Example
    -------
    >>> import numpy as np
    >>> FullStateScore().score(np.zeros((3, 2)), np.array([[0, 0], [3, 4], [1, 0]]))
    5.0
    """

    name = "full-state"

    def __init__(self):
        super().__init__(FullState(), Sup())

    def __repr__(self):
        return "FullStateScore()"


class FullStateScoreConfig(ScoreConfig):
    """The paper's score: the largest full-state deviation over the horizon."""

    name: ClassVar[str] = "full-state"


SCORES.register(Kind(FullStateScoreConfig, FullStateScore))
