"""What a score is made of: a measure, a shape, and the score that composes them.

A *measure* turns a plan's nominal states and an execution's true states into a per-step
envelope array (the deviation at each step, normalized by a state scale the measure fixes).
A *shape* turns an envelope into the score ``R`` and a quantile ``q`` into the tube, and may
have been fitted on a split of calibration envelopes. A :class:`Score` is one of each, under a
registered name (:mod:`cct_drake.conformal.scores.registry`).

The measure never sees the quantile and the shape never sees a trajectory, which is why a
problem's envelope (the maximum of its plans' measures) can be gathered before the shape is
fitted on a split of such envelopes.
"""

from __future__ import annotations

from typing import ClassVar, Protocol

import numpy as np

from cct_drake.problems import Tube


class Measure(Protocol):
    """Plan and execution -> per-step envelope.

    Attributes
    ----------
    scale_terms : tuple of float
        ``(a, b)`` of the state scale ``ρ_t = a + b·||p̂_t - p̂_0||`` the deviations are divided
        by, so that a unit of envelope at step ``t`` is a ball of radius ``ρ_t`` in the plane
        (``(1, 0)``: not normalized).
    """

    scale_terms: tuple[float, float]

    def normalized_deviations(self, nominal_states, true_states) -> np.ndarray:
        """The envelope of trajectory pairs ``(..., T + 1, n)``: ``(..., T + 1)`` for one value
        per step, or ``(..., k, T + 1)`` for ``k`` components per step."""

    def empty_envelope(self, n_states: int) -> np.ndarray:
        """The envelope of no plans (zeros), shaped like :meth:`normalized_deviations`."""


class Shape(Protocol):
    """Envelope -> score ``R``; quantile ``q`` -> tube.

    Attributes
    ----------
    fit_indices : tuple of int
        The calibration problems the shape was fitted on (empty for a shape fixed by the
        config); their scores must not give the quantile.
    """

    fit_indices: tuple[int, ...]

    def from_envelope(self, envelope) -> float:
        """The score ``R`` of an envelope (of one plan, or the maximum over several)."""

    def tube(self, q: float, n_states: int, scale_terms: tuple[float, float]) -> Tube:
        """The tube of ``n_states`` steps at quantile ``q``, for a measure of ``scale_terms``.

        ``R <= q`` exactly when every true state lies in the tube around its nominal one."""


class Score:
    """A nonconformity score: a :class:`Measure` composed with a :class:`Shape`.

    A new score subclasses this with a class attribute ``name`` and a constructor that builds
    its measure and shape, and registers itself
    (:func:`~cct_drake.conformal.scores.registry.register_score`). It overrides
    :meth:`to_dict` / :meth:`from_dict` when it has parameters, and :meth:`from_spec` /
    :meth:`measure_for` when its config section has options.

    Parameters
    ----------
    measure : Measure
    shape : Shape
    """

    name: ClassVar[str]

    def __init__(self, measure: Measure, shape: Shape):
        self.measure = measure
        self.shape = shape

    @property
    def fit_indices(self) -> tuple[int, ...]:
        """Calibration problems the shape was fitted on (none unless it was fitted)."""
        return self.shape.fit_indices

    def normalized_deviations(self, nominal_states, true_states) -> np.ndarray:
        """The measure's envelope of trajectory pairs ``(..., T + 1, n)``."""
        return self.measure.normalized_deviations(nominal_states, true_states)

    def empty_envelope(self, n_states: int) -> np.ndarray:
        """The envelope of no plans, shaped like :meth:`normalized_deviations`."""
        return self.measure.empty_envelope(n_states)

    def from_deviations(self, envelope) -> float:
        """The score ``R`` of an envelope (e.g. a problem's maximum over its plans)."""
        return self.shape.from_envelope(envelope)

    def score(self, nominal_states, true_states) -> float:
        """The score ``R`` of one or more trajectory pairs ``(..., T + 1, n)``."""
        return self.from_deviations(self.normalized_deviations(nominal_states, true_states))

    def tube(self, q: float, n_states: int) -> Tube:
        """The tube at quantile ``q`` over ``n_states`` steps, as planar margins."""
        return self.shape.tube(q, n_states, self.measure.scale_terms)

    def to_dict(self) -> dict:
        """The score's parameters, enough to rebuild it (:func:`score_from_dict`)."""
        return {"name": self.name}

    @classmethod
    def from_dict(cls, data: dict) -> Score:
        """Rebuild a score saved with :meth:`to_dict` (a score without parameters)."""
        return cls()

    @classmethod
    def from_spec(cls, spec, dynamics, fit_envelopes=None, fit_indices=()) -> Score:
        """The score of a config section.

        Parameters
        ----------
        spec : object
            The score's config section; its options are read as attributes (``norm``,
            ``floor``, ``power``, ``profile``), those the score does not take are ignored.
        dynamics : Dynamics
            The nominal model (``position_indices``, ``dt``).
        fit_envelopes : array_like, shape (k, ..., H + 1), optional
            The envelopes (under :meth:`measure_for`) of the fit split, for a fitted shape.
        fit_indices : sequence of int, length k
            The calibration problems of ``fit_envelopes``.
        """
        return cls()

    @classmethod
    def measure_for(cls, spec, dynamics) -> Measure:
        """What a problem's envelope collects for ``spec``, before any shape is fitted."""
        return cls.from_spec(spec, dynamics).measure


class PerStepMeasure:
    """Base of the measures with one unnormalized value per step (envelope ``(..., T + 1)``)."""

    scale_terms: tuple[float, float] = (1.0, 0.0)

    def empty_envelope(self, n_states: int) -> np.ndarray:
        """The envelope of no plans, ``(n_states,)`` zeros."""
        return np.zeros(n_states)


def euclidean_norm(diff: np.ndarray) -> np.ndarray:
    """``||diff||_2`` over the last axis."""
    return np.sqrt(np.sum(diff * diff, axis=-1))


def positive_floor(floor: float) -> float:
    """``floor`` as a float, or a one-line error when it is not positive."""
    if not floor > 0:
        raise ValueError(f"the floor must be positive, got {floor}")
    return float(floor)


def nominal_displacement(nominal_states, position_indices) -> tuple[np.ndarray, np.ndarray,
                                                                    np.ndarray]:
    """The nominal positions ``p̂_t``, their displacements ``δ_t = p̂_t - p̂_0`` from the start
    and ``||δ_t||``: shapes ``(..., T + 1, 2)``, ``(..., T + 1, 2)``, ``(..., T + 1)``."""
    positions = np.asarray(nominal_states, dtype=float)[..., list(position_indices)]
    delta = positions - positions[..., :1, :]
    return positions, delta, euclidean_norm(delta)
