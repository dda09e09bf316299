"""What a score is made of: a measure, a shape, and the score that composes them.

A *measure* turns a plan's nominal states and an execution's true states into a per-step
envelope array (the deviation at each step, normalized by a state scale the measure fixes).
A *shape* turns an envelope into the score ``R`` and a quantile ``q`` into the tube, and may
have been fitted on a split of calibration envelopes. A :class:`Score` is one of each, under a
registered name: each score's module registers its :class:`Score` class with its config section
(a :class:`ScoreConfig`) in :data:`cct_drake.registry.SCORES`, where :func:`score_class` and
:func:`score_from_dict` find it by name.

The measure never sees the quantile and the shape never sees a trajectory, which is why a
problem's envelope (the maximum of its plans' measures) can be gathered before the shape is
fitted on a split of such envelopes.
"""

from __future__ import annotations

from typing import ClassVar, Literal, Protocol

import numpy as np

from cct_drake.problems import PlanningProblem, Tube
from cct_drake.registry import SCORES
from cct_drake.sections import Section

Norm = Literal["full-state", "position"]
"""The plain deviations a normalized score may divide: over the full state or the position."""


class ScoreConfig(Section):
    """Base of the score sections: ``name`` is the class's, the options are its fields.

    Each score's section is defined in its module with the score and registered with it
    (``SCORES.register(Kind(MyScoreConfig, MyScore))``); a section's ``name`` chooses it,
    and an option of another score is an error naming that score.
    """

    name: ClassVar[str]
    fitted: ClassVar[bool] = False
    """Whether the score has a profile or shape fitted on calibration problems."""

    def n_fit(self, n_problems: int) -> int:
        """How many of ``n_problems`` calibration problems fit the profile (0 if none)."""
        return round(self.fit_fraction * n_problems) if self.fitted else 0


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
    its measure and shape, and is registered with its config section in
    :data:`cct_drake.registry.SCORES`. It overrides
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

    def tightened(self, problem: PlanningProblem, q: float) -> PlanningProblem:
        """``problem`` (its original, untightened sets) shrunk by the tube at quantile ``q``
        over its horizon: what a planner is given at that radius."""
        return problem.original().tightened(self.tube(q, problem.horizon + 1))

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


def score_class(name: str) -> type[Score]:
    """The score class registered under ``name``; a one-line error naming the known ones.

    A name the built-ins do not have is looked for in the installed plug-ins first, so that
    a calibration file of a plug-in's score reads back.

    Example
    -------
    >>> from cct_drake.scores import PositionScore
    >>> score_class("position") is PositionScore
    True
    """
    if name not in SCORES or SCORES.get(name).build is None:  # auto: a choice, no class
        known = [n for n in SCORES.names() if SCORES.get(n).build is not None]
        raise ValueError(f"unknown score {name!r}; known: {known}")
    return SCORES.get(name).build


def score_from_dict(data: dict) -> Score:
    """Rebuild a score saved with :meth:`Score.to_dict`.

    Example
    -------
    >>> score_from_dict({"name": "position", "position_indices": [0, 2]})
    PositionScore((0, 2))
    """
    return score_class(data.get("name")).from_dict(data)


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
