"""The deviation per unit of distance the nominal trajectory has moved from the start.

``d_t`` of a plain measure divided by ``ρ_t = floor + ||p̂_t - p̂_0||``, so that the tube is
``r_t = q·(floor + ||p̂_t - p̂_0||)``. It suits model errors that scale with the motion (a
speed or gain error: the Dubins slowdown deviates by exactly ``β·||p̂_t - p̂_0||``), and the
tube is thin wherever the plan stays near the start whatever the time. ``ρ_t`` is a fixed
function of the nominal trajectory, chosen before any score is seen, so the split-conformal
argument applies unchanged: ``P(d_t <= q_α·ρ_t for all t) >= 1 - α``.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from cct_drake.bounds import PositiveFloat
from cct_drake.registry import SCORES, Kind
from cct_drake.scores.base import (
    Measure,
    Norm,
    PerStepMeasure,
    Score,
    ScoreConfig,
    nominal_displacement,
    positive_floor,
    score_class,
    score_from_dict,
)
from cct_drake.scores.full_state import FullStateScore
from cct_drake.scores.sup import Sup


class DisplacementNormalized(PerStepMeasure):
    """``d_t / (floor + ||p̂_t - p̂_0||)`` of a plain measure, ``(..., T + 1)``.

    Parameters
    ----------
    base : Measure
        The unnormalized per-step deviation (full-state or position).
    position_indices : tuple of int
        The nominal state's position coordinates (``Dynamics.position_indices``).
    floor : float
        Added to the displacement (workspace units) so that ``ρ_t > 0``; it is the tube's
        radius per unit ``q`` at the start, where ``d_0 = 0``.
    """

    def __init__(self, base: Measure, position_indices=(0, 1), floor: float = 1e-3):
        self.base = base
        self.position_indices = tuple(int(i) for i in position_indices)
        if len(self.position_indices) != 2:
            raise ValueError(f"need two position indices, got {position_indices}")
        self.floor = positive_floor(floor)
        self.scale_terms = (self.floor, 1.0)

    def normalized_deviations(self, nominal_states, true_states) -> np.ndarray:
        scale = self.floor + nominal_displacement(nominal_states, self.position_indices)[2]
        return self.base.normalized_deviations(nominal_states, true_states) / scale


class DisplacementNormalizedScore(Score):
    """``R = max_t d_t / (floor + ||p̂_t - p̂_0||)``: deviation per unit of distance travelled.

    Parameters
    ----------
    base : Score
        The plain score whose deviation is measured (full-state or position: a plain maximum
        of an unnormalized measure).
    position_indices : tuple of int
    floor : float

    Example
    -------
    >>> import numpy as np
    >>> from cct_drake.scores import PositionScore
    >>> score = DisplacementNormalizedScore(PositionScore(), floor=1.0)
    >>> nominal = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]])
    >>> round(score.score(nominal, 0.9 * nominal), 12)  # max(0.1 / 2, 0.3 / 4)
    0.075
    >>> tube = score.tube(0.5, 3)  # r_t = 0.5 + 0.5 ||p_t - p_0||
    >>> tube.offsets.tolist(), tube.slopes.tolist()
    ([0.5, 0.5, 0.5], [0.5, 0.5, 0.5])
    """

    name = "displacement-normalized"

    def __init__(self, base: Score | None = None, position_indices=(0, 1),
                 floor: float = 1e-3):
        self.base = base if base is not None else FullStateScore()
        if type(self.base.shape) is not Sup or tuple(self.base.measure.scale_terms) != (1, 0):
            raise ValueError("the base of a displacement-normalized score must be a plain score")
        super().__init__(DisplacementNormalized(self.base.measure, position_indices, floor),
                         Sup())

    def to_dict(self):
        return {"name": self.name, "base": self.base.to_dict(),
                "position_indices": list(self.measure.position_indices),
                "floor": self.measure.floor}

    @classmethod
    def from_dict(cls, data):
        return cls(score_from_dict(data["base"]), tuple(data["position_indices"]),
                   float(data["floor"]))

    @classmethod
    def from_spec(cls, spec, dynamics, fit_envelopes=None, fit_indices=()):
        return cls(score_class(spec.norm).from_spec(spec, dynamics), dynamics.position_indices,
                   spec.floor)

    def __repr__(self):
        return (f"DisplacementNormalizedScore(base={self.base.name!r}, "
                f"floor={self.measure.floor})")


class DisplacementNormalizedScoreConfig(ScoreConfig):
    """The deviation of ``norm`` divided by ``floor`` plus the nominal displacement."""

    name: ClassVar[str] = "displacement-normalized"
    norm: Norm = "full-state"
    floor: PositiveFloat = 1e-3


SCORES.register(Kind(DisplacementNormalizedScoreConfig, DisplacementNormalizedScore))
