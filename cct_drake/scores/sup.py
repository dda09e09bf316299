"""The plain shape: the score is the largest envelope value over the steps."""

from __future__ import annotations

import numpy as np

from cct_drake.problems import Tube


class Sup:
    """``R = max_t e_t / s_t`` with the unit profile ``s_t = 1``; tube radius ``q·s_t·ρ_t``.

    ``R <= q`` exactly when ``e_t <= q·s_t`` at every step, that is when every deviation lies
    within the ball of radius ``q·s_t·ρ_t`` (``ρ_t`` the measure's state scale). The time
    profiles (:mod:`cct_drake.scores.time_profile`) are this shape with another
    ``s_t``.

    Example
    -------
    >>> import numpy as np
    >>> Sup().from_envelope(np.array([0.0, 0.4, 0.2]))
    0.4
    >>> Sup().tube(0.5, 3, (1.0, 0.0)).offsets.tolist()
    [0.5, 0.5, 0.5]
    """

    fit_indices: tuple[int, ...] = ()

    def unit_radii(self, n_states: int) -> np.ndarray:
        """The time profile ``s_t > 0`` of ``n_states`` steps, ``(n_states,)``."""
        return np.ones(n_states)

    def from_envelope(self, envelope) -> float:
        """``max_t e_t / s_t`` over envelopes ``(..., T + 1)``."""
        dev = np.asarray(envelope, dtype=float)
        return float(np.max(dev / self.unit_radii(dev.shape[-1])))

    def tube(self, q: float, n_states: int, scale_terms: tuple[float, float]) -> Tube:
        """Balls of radius ``r_t = offsets[t] + slopes[t]·||p̂_t - p̂_0||`` with
        ``(offsets, slopes) = q·s_t·(a, b)`` for the measure's ``scale_terms`` ``(a, b)``."""
        a, b = scale_terms
        radii = float(q) * self.unit_radii(n_states)
        return Tube(a * radii, b * radii)

    def __repr__(self):
        return "Sup()"
