"""A score from outside the package: ``|Δx| + |Δy|``, the 1-norm of the position deviation,
registered as the score ``test-taxicab``: the score class (for calibration files) with its
config section (for configs), in one line.

It is at least the Euclidean norm of the deviation, so the balls of the plain tube (radius
``q`` around every nominal position) hold every true position whose score is at most ``q``:
the tube, the tightening and the certificate of a shipped score apply unchanged.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from cct_drake.registry import SCORES, Kind
from cct_drake.scores import PerStepMeasure, Score, ScoreConfig, Sup


class Taxicab(PerStepMeasure):
    """``|Δx| + |Δy|`` of the position deviation at each step."""

    def __init__(self, position_indices=(0, 1)):
        self.position_indices = tuple(position_indices)

    def normalized_deviations(self, nominal_states, true_states):
        idx = list(self.position_indices)
        diff = np.asarray(true_states)[..., idx] - np.asarray(nominal_states)[..., idx]
        return np.sum(np.abs(diff), axis=-1)


class TaxicabScore(Score):
    """The largest taxicab deviation along the trajectory."""

    name = "test-taxicab"

    def __init__(self, position_indices=(0, 1)):
        super().__init__(Taxicab(position_indices), Sup())

    def to_dict(self):
        return {"name": self.name, "position_indices": list(self.measure.position_indices)}

    @classmethod
    def from_dict(cls, data):
        return cls(data["position_indices"])

    @classmethod
    def from_spec(cls, spec, dynamics, fit_envelopes=None, fit_indices=()):
        """The score of a config's ``score: test-taxicab`` on ``dynamics``: its position
        coordinates are the model's (``dynamics.position_indices``), not always ``(0, 1)``."""
        return cls(dynamics.position_indices)


class TaxicabScoreConfig(ScoreConfig):
    """The ``score: test-taxicab`` config section (no options)."""

    name: ClassVar[str] = "test-taxicab"


SCORES.register(Kind(TaxicabScoreConfig, TaxicabScore))
