"""Nonconformity scores: how far a true trajectory strays from its nominal one.

A score is a *measure* composed with a *shape* (:mod:`~cct_drake.scores.base`).
The measure turns a plan's nominal states and an execution's true states into a per-step
envelope ``e_t``: the deviation ``d_t`` divided by a state scale ``ρ_t = a + b·||p̂_t - p̂_0||``
(``a = 1, b = 0`` unless the measure says otherwise), or, for a capsule, four components per
step. The shape turns an envelope into the score ``R`` and the conformal quantile ``q`` into the
tube; for a time profile ``s_t > 0`` that is ``R = max_t e_t / s_t`` and the radius
``r_t = q·s_t·ρ_t``, so that

    R <= q   exactly when   d_t <= q·s_t·ρ_t  for every step t.

The calibration score of a problem is the largest ``R`` over its calibration plans (and noise
draws) (paper eq. ``ideal-score``, Rem. ``practical-score``). Since the shape is shared by the
plans, that is the shape applied to the step-wise maximum of the plans' envelopes (the
problem's *envelope*), which :meth:`Score.from_deviations` takes. In the plane the tube is the
per-step margin of :class:`~cct_drake.problems.PlanningProblem` (:meth:`Score.tube`).

The scores
----------
``full-state`` (the paper's)
    :class:`FullStateScore` = :class:`FullState` + :class:`Sup`: ``d_t = ||x_t - x̂_t||_2``
    over the whole state, one radius ``q`` at every step.
``position``
    :class:`PositionScore` = :class:`Position` + :class:`Sup`: the norm over the position
    coordinates only (:mod:`~cct_drake.scores.position` says why the guarantee is
    unchanged).
``time-normalized``
    :class:`TimeNormalizedScore` = a plain measure + a :class:`Profile`: ``R = max_t d_t / σ_t``
    and ``r_t = q·σ_t``, ``σ_t`` fixed by the config or fitted on a split of the calibration
    problems (:mod:`~cct_drake.scores.time_profile`).
``displacement-normalized``
    :class:`DisplacementNormalizedScore` = :class:`DisplacementNormalized` + :class:`Sup`:
    ``d_t / (floor + ||p̂_t - p̂_0||)``, a tube growing with the distance from the start
    (:mod:`~cct_drake.scores.displacement`).
``displacement-capsule``
    :class:`DisplacementCapsuleScore` = :class:`CapsuleComponents` + :class:`Capsule`:
    capsules reaching along the displacement, their shape fitted on a split
    (:mod:`~cct_drake.scores.capsule`).

A new score is one file in this package: a measure or a shape, a :class:`Score` subclass
composing it, its config section (a :class:`ScoreConfig` with only the options it takes) and
the line ``SCORES.register(Kind(MyScoreConfig, MyScore))``. The registry finds the module by
walking this package (:mod:`cct_drake.registry`); calibration files
(:func:`score_from_dict`) and configs (:func:`score_class`) then find the score by name.
``auto`` (:mod:`~cct_drake.scores.auto`) is a section without a class: it chooses one of the
others per level.

This package sits below :mod:`cct_drake.conformal` (which takes its scores from here) and
imports neither it nor the config package, so that reading a config, which reads the score
sections, loads no calibration code.
"""

from cct_drake.scores.auto import (
    AutoScoreConfig,
    auto_candidates,
    candidate_key,
    measured_scores,
    owner_of,
)
from cct_drake.scores.base import (
    Measure,
    Norm,
    PerStepMeasure,
    Score,
    ScoreConfig,
    Shape,
    score_class,
    score_from_dict,
)
from cct_drake.scores.capsule import (
    Capsule,
    DisplacementCapsuleScore,
    DisplacementCapsuleScoreConfig,
    fit_capsule,
)
from cct_drake.scores.capsule_components import CapsuleComponents
from cct_drake.scores.displacement import (
    DisplacementNormalized,
    DisplacementNormalizedScore,
    DisplacementNormalizedScoreConfig,
)
from cct_drake.scores.full_state import FullState, FullStateScore, FullStateScoreConfig
from cct_drake.scores.position import Position, PositionScore, PositionScoreConfig
from cct_drake.scores.sup import Sup
from cct_drake.scores.time_profile import (
    FittedProfile,
    PowerProfile,
    Profile,
    TimeNormalizedScore,
    TimeNormalizedScoreConfig,
    fit_profile,
    profile_from_dict,
)

__all__ = [
    "AutoScoreConfig",
    "Capsule",
    "CapsuleComponents",
    "DisplacementCapsuleScore",
    "DisplacementCapsuleScoreConfig",
    "DisplacementNormalized",
    "DisplacementNormalizedScore",
    "DisplacementNormalizedScoreConfig",
    "FittedProfile",
    "FullState",
    "FullStateScore",
    "FullStateScoreConfig",
    "Measure",
    "Norm",
    "PerStepMeasure",
    "Position",
    "PositionScore",
    "PositionScoreConfig",
    "PowerProfile",
    "Profile",
    "Score",
    "ScoreConfig",
    "Shape",
    "Sup",
    "TimeNormalizedScore",
    "TimeNormalizedScoreConfig",
    "auto_candidates",
    "candidate_key",
    "fit_capsule",
    "fit_profile",
    "measured_scores",
    "owner_of",
    "profile_from_dict",
    "score_class",
    "score_from_dict",
]
