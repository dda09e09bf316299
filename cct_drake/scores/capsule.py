"""The capsule shape: the tube at step ``t`` is a capsule along the displacement ``δ_t``.

With ``δ_t = p̂_t - p̂_0``, the tube at step ``t`` is the capsule of radius ``q·c·ρ_t`` around
the segment from ``p̂_t - q·a·δ_t`` to ``p̂_t + q·b·δ_t`` (``ρ_t = floor + ||δ_t||``), and
``R`` is the smallest ``q`` whose capsules hold the true positions at every step (the gauge of
a convex set, so ``R <= q`` exactly when every ``p_t`` lies in its capsule). The shape
``(a, b, c)`` is fitted on a split of the calibration problems, like a fitted profile: a model
error that drags the robot back towards its start (the Dubins slowdown: ``p_t - p̂_t =
-β·δ_t``) gives a thin capsule that reaches back along ``δ_t`` instead of a ball as wide as it
is long. Guarantee: ``P(p_t ∈ capsule_t(q_α) for all t) >= 1 - α``, by the argument of
:mod:`cct_drake.scores.time_profile`.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from cct_drake.bounds import PositiveFloat, Probability
from cct_drake.problems import Tube
from cct_drake.registry import SCORES, Kind
from cct_drake.scores.base import Score, ScoreConfig
from cct_drake.scores.capsule_components import CapsuleComponents


def capsule_gauge(reach, perp, w, extent, width):
    """Least ``q >= 0`` with ``max(reach - q·e, 0)² + perp² <= (q·width)²``, ``e = extent·w``.

    The gauge of a point at ``reach`` along a capsule's axis and ``perp`` across it, for the
    capsule of radius ``width`` around the segment from 0 to ``e`` along the axis. In closed
    form: beside the segment (``reach <= q·e`` at the answer, which is ``reach·width <=
    perp·e``) the radius alone binds, ``q = perp / width``; beyond its end the point lies on the
    end cap, the least root of ``(width² - e²) q² + 2·reach·e·q - (reach² + perp²) = 0``,
    written ``c / (b + sqrt(b² + a·c))`` (no cancellation, any sign of ``a = width² - e²``).

    Parameters
    ----------
    reach, perp, w : array_like, broadcastable
        Components of a deviation (:class:`CapsuleComponents`): all ``>= 0``.
    extent : float
        The capsule's reach per unit ``w`` (``>= 0``).
    width : float
        Its radius (``> 0``).

    Returns
    -------
    numpy.ndarray
        The gauge, element-wise.
    """
    reach, perp, w = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (reach, perp, w)))
    e = extent * w
    beside = reach * width <= perp * e
    b, c = reach * e, reach**2 + perp**2
    # b² + a·c = width²·c - e²·perp², positive beyond the end (reach·width > perp·e)
    root_term = np.sqrt(np.maximum(width**2 * c - (e * perp) ** 2, 0.0))
    denominator = np.where(beside, 1.0, b + root_term)
    return np.where(beside, perp / width, c / denominator)


class Capsule:
    """The capsule's shape at ``q = 1``, over :class:`CapsuleComponents` envelopes.

    Parameters
    ----------
    back, front, width : float
        It reaches ``back·δ_t`` towards the start and ``front·δ_t`` away from it, with radius
        ``width·ρ_t``; ``back, front >= 0`` and ``width > 0``.
    fit_indices : tuple of int
        The calibration problems the shape was fitted on (:meth:`fit`).
    """

    def __init__(self, back: float, front: float, width: float, fit_indices=()):
        self.back, self.front, self.width = float(back), float(front), float(width)
        if not (self.back >= 0 and self.front >= 0 and self.width > 0):
            raise ValueError("a capsule needs back, front >= 0 and width > 0, got "
                             f"{(back, front, width)}")
        self.fit_indices = tuple(int(i) for i in fit_indices)

    @classmethod
    def fit(cls, fit_components, fit_indices, min_width: float = 0.01) -> Capsule:
        """The capsule that just holds the fit split's deviations: ``back``, ``front`` and
        ``width`` are the largest back, front and across components over its problems and steps
        (the width at least ``min_width`` times the longer reach, so the tube is never flat).

        Parameters
        ----------
        fit_components : array_like, shape (k, 4, H + 1)
            Component envelopes (:class:`CapsuleComponents`, maxima over each problem's plans)
            of the fit-split problems.
        fit_indices : sequence of int, length k
        """
        comp = np.asarray(fit_components, dtype=float)
        if comp.ndim != 3 or comp.shape[1] != 4 or len(fit_indices) != comp.shape[0]:
            raise ValueError(f"need ({len(fit_indices)}, 4, H + 1) capsule components, got "
                             f"{comp.shape}")
        back, front, perp = (float(comp[:, i].max()) for i in range(3))
        return cls(back, front, max(perp, min_width * max(back, front), 1e-12), fit_indices)

    def from_envelope(self, envelope) -> float:
        """The largest gauge over the steps of component envelopes ``(..., 4, T + 1)``."""
        comp = np.asarray(envelope, dtype=float)
        back, front, perp = comp[..., 0, :], comp[..., 1, :], comp[..., 2, :]
        w = 1.0 - comp[..., 3, :]
        gauge = np.maximum(capsule_gauge(back, perp, w, self.back, self.width),
                           capsule_gauge(front, perp, w, self.front, self.width))
        return float(np.max(gauge))

    def tube(self, q: float, n_states: int, scale_terms: tuple[float, float]) -> Tube:
        """Capsules of radius ``q·width·(a + b·||δ||)`` reaching ``q·back·δ`` back and
        ``q·front·δ`` forward, for the measure's ``scale_terms`` ``(a, b)``."""
        a, b = scale_terms
        radius = float(q) * self.width
        ones = np.ones(n_states)
        return Tube(radius * a * ones, radius * b * ones, float(q) * self.back * ones,
                    float(q) * self.front * ones)

    def __repr__(self):
        return f"Capsule(back={self.back:.4g}, front={self.front:.4g}, width={self.width:.4g})"


class DisplacementCapsuleScore(Score):
    """Deviation measured against a capsule along the displacement from the start.

    Parameters
    ----------
    back, front, width : float
        The capsule's shape at ``q = 1`` (:class:`Capsule`).
    fit_indices : tuple of int
        The calibration problems the shape was fitted on (:func:`fit_capsule`).
    position_indices : tuple of int
    floor : float
        Added to the displacement in the capsule's radius (workspace units).

    Example
    -------
    >>> import numpy as np
    >>> score = DisplacementCapsuleScore(0.2, 0.0, 0.01, fit_indices=(0,))
    >>> nominal = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]])
    >>> # dragged back by 0.2 of the way: the reach and the radius share it, 0.2 / (0.2 + 0.01)
    >>> round(score.score(nominal, 0.8 * nominal), 3)
    0.952
    >>> score.tube(1.0, 3).back.tolist()
    [0.2, 0.2, 0.2]
    """

    name = "displacement-capsule"

    def __init__(self, back: float, front: float, width: float, fit_indices=(),
                 position_indices=(0, 1), floor: float = 1e-3):
        shape = Capsule(back, front, width, fit_indices)
        super().__init__(CapsuleComponents(position_indices, floor), shape)

    def to_dict(self):
        shape, measure = self.shape, self.measure
        return {"name": self.name, "back": shape.back, "front": shape.front,
                "width": shape.width, "fit_indices": list(shape.fit_indices),
                "position_indices": list(measure.position_indices), "floor": measure.floor}

    @classmethod
    def from_dict(cls, data):
        return cls(data["back"], data["front"], data["width"], tuple(data["fit_indices"]),
                   tuple(data["position_indices"]), data["floor"])

    @classmethod
    def from_spec(cls, spec, dynamics, fit_envelopes=None, fit_indices=()):
        """The capsule fitted on ``fit_envelopes`` (:func:`fit_capsule`)."""
        return fit_capsule(fit_envelopes, fit_indices, dynamics.position_indices, spec.floor)

    @classmethod
    def measure_for(cls, spec, dynamics):
        return CapsuleComponents(dynamics.position_indices, spec.floor)

    def __repr__(self):
        shape = self.shape
        return (f"DisplacementCapsuleScore(back={shape.back:.4g}, front={shape.front:.4g}, "
                f"width={shape.width:.4g})")


def fit_capsule(fit_components, fit_indices, position_indices=(0, 1), floor: float = 1e-3,
                min_width: float = 0.01) -> DisplacementCapsuleScore:
    """The capsule score whose shape just holds the fit split's deviations
    (:meth:`Capsule.fit`; ``fit_components`` ``(k, 4, H + 1)``, ``fit_indices`` length ``k``)."""
    shape = Capsule.fit(fit_components, fit_indices, min_width)
    return DisplacementCapsuleScore(shape.back, shape.front, shape.width, shape.fit_indices,
                                    position_indices, floor)


class DisplacementCapsuleScoreConfig(ScoreConfig):
    """The position deviation against a capsule along the displacement, fitted."""

    name: ClassVar[str] = "displacement-capsule"
    fitted: ClassVar[bool] = True
    fit_fraction: Probability = 0.3
    floor: PositiveFloat = 1e-3


SCORES.register(Kind(DisplacementCapsuleScoreConfig, DisplacementCapsuleScore))
