"""The position deviation in the frame of the displacement from the start, in four parts."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cct_drake.scores.base import (
    euclidean_norm,
    nominal_displacement,
    positive_floor,
)


@dataclass(frozen=True)
class CapsuleComponents:
    """What a problem's envelope collects for a capsule score (a :class:`Measure`).

    The components do not depend on the capsule's shape, so they can be gathered before the
    shape is fitted on them (:func:`~cct_drake.scores.capsule.fit_capsule`).

    Attributes
    ----------
    position_indices : tuple of int
    floor : float
        Added to the displacement (workspace units), so that ``ρ > 0`` at the start.
    """

    position_indices: tuple[int, int] = (0, 1)
    floor: float = 1e-3

    def __post_init__(self):
        object.__setattr__(self, "position_indices", tuple(int(i) for i in self.position_indices))
        positive_floor(self.floor)

    @property
    def scale_terms(self) -> tuple[float, float]:
        """``(floor, 1)``: the capsule's radius per unit width is ``floor + ||p̂_t - p̂_0||``."""
        return (self.floor, 1.0)

    def normalized_deviations(self, nominal_states, true_states) -> np.ndarray:
        """Per-step ``(back, front, perp, 1 - w)`` of position deviations, ``(..., 4, T + 1)``.

        With ``δ = p̂_t - p̂_0``, ``d = ||δ||``, ``ρ = floor + d`` and ``e = p_t - p̂_t``:
        ``back`` and ``front`` are the parts of ``e`` along ``-δ`` and ``+δ``, ``perp`` the
        length of its part across ``δ``, all divided by ``ρ``; ``w = d / ρ``. A capsule's gauge
        grows with the first three and with ``1 - w``, so the component-wise maximum over plans
        bounds every plan's gauge from above.
        """
        p_nom, delta, d = nominal_displacement(nominal_states, self.position_indices)
        err = np.asarray(true_states, dtype=float)[..., list(self.position_indices)] - p_nom
        rho = self.floor + d
        unit = np.where(d[..., None] > 0, delta / np.where(d > 0, d, 1.0)[..., None], 0.0)
        along = np.sum(err * unit, axis=-1)
        across = euclidean_norm(err - along[..., None] * unit)
        return np.stack([np.maximum(-along, 0.0) / rho, np.maximum(along, 0.0) / rho,
                         across / rho, self.floor / rho], axis=-2)

    def empty_envelope(self, n_states: int) -> np.ndarray:
        """The envelope of no plans, ``(4, n_states)``."""
        return np.zeros((4, n_states))
