"""Score sections: one config class per nonconformity score, with only the options it takes.

``full-state`` is the paper's; ``position`` takes the norm over the position only;
``time-normalized`` divides the deviation (``norm``) by a profile ``σ_t``: ``power``
(``σ_t = max((t·Δt)^power, floor)``) or ``fitted`` on the first ``fit_fraction`` of the
calibration problems, whose scores then do not enter the quantile; ``displacement-normalized``
divides it by ``floor + ||p̂_t - p̂_0||``, the nominal trajectory's distance from the start;
``displacement-capsule`` measures the position deviation against a capsule along that
displacement, its shape fitted on the first ``fit_fraction`` of the calibration problems.
``auto`` chooses one of those five per level on the first ``fit_fraction`` of the calibration
problems (the pilot split, with the deployment-matched method) and fresh selection problems
(:func:`auto_candidates`, :mod:`cct_drake.workflows.auto_score`), and takes the chosen one's
quantile on the others. Each class is registered in :data:`cct_drake.registry.SCORES`; a
section's ``name`` chooses it, and an option of another score is an error naming that score.
"""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import model_serializer, model_validator

from cct_drake.bounds import PositiveFloat, PositiveInt, Probability
from cct_drake.config.base import Section, registered
from cct_drake.registry import SCORES

Norm = Literal["full-state", "position"]


class ScoreConfig(Section):
    """Base of the score sections: ``name`` is the class's, the options are its fields."""

    name: ClassVar[str]
    fitted: ClassVar[bool] = False
    """Whether the score has a profile or shape fitted on calibration problems."""

    def n_fit(self, n_problems: int) -> int:
        """How many of ``n_problems`` calibration problems fit the profile (0 if none)."""
        return round(self.fit_fraction * n_problems) if self.fitted else 0


class FullStateScoreConfig(ScoreConfig):
    """The paper's score: the largest full-state deviation over the horizon."""

    name: ClassVar[str] = "full-state"


class PositionScoreConfig(ScoreConfig):
    """The largest position deviation over the horizon."""

    name: ClassVar[str] = "position"


class TimeNormalizedScoreConfig(ScoreConfig):
    """The deviation of ``norm`` divided by a time profile, ``power`` or ``fitted``."""

    name: ClassVar[str] = "time-normalized"
    norm: Norm = "full-state"
    profile: Literal["power", "fitted"] = "fitted"
    power: PositiveFloat = 1.0
    fit_fraction: Probability = 0.3
    floor: PositiveFloat = 1e-3

    @property
    def fitted(self) -> bool:
        return self.profile == "fitted"

    @model_validator(mode="after")
    def _profile_options(self):
        other = "power" if self.fitted else "fit_fraction"
        if other in self.model_fields_set:
            owner = "power" if other == "power" else "fitted"
            raise ValueError(f"{other}: only the {owner} profile takes this option")
        return self

    @model_serializer(mode="wrap")
    def _dump_profile_options(self, handler):
        # Only the chosen profile's option is dumped, so that a dumped config validates again.
        data = handler(self)
        data.pop("power" if self.fitted else "fit_fraction")
        return data


class DisplacementNormalizedScoreConfig(ScoreConfig):
    """The deviation of ``norm`` divided by ``floor`` plus the nominal displacement."""

    name: ClassVar[str] = "displacement-normalized"
    norm: Norm = "full-state"
    floor: PositiveFloat = 1e-3


class DisplacementCapsuleScoreConfig(ScoreConfig):
    """The position deviation against a capsule along the displacement, fitted."""

    name: ClassVar[str] = "displacement-capsule"
    fitted: ClassVar[bool] = True
    fit_fraction: Probability = 0.3
    floor: PositiveFloat = 1e-3


class AutoScoreConfig(ScoreConfig):
    """The score :mod:`cct_drake.workflows.auto_score` chooses per level on the fit split.

    A candidate's tube (its quantile on the fit split) is judged on ``judge_problems`` fresh
    problems of the distribution, drawn for the choice alone. ``choose_by`` is what it is
    judged by: ``success``, the fraction on which the config's planner solves the problem
    tightened by the tube (what the choice is for); ``room``, the fraction left non-empty by
    the tube (free start, non-empty goal: no planning, for a planner too slow to run once per
    judge problem, candidate and level).
    """

    name: ClassVar[str] = "auto"
    fitted: ClassVar[bool] = True
    fit_fraction: Probability = 0.3
    floor: PositiveFloat = 1e-3
    choose_by: Literal["success", "room"] = "success"
    judge_problems: PositiveInt = 50


ScoreSection = registered(SCORES)
"""A score section: the class registered under its ``name``."""


def auto_candidates(spec: AutoScoreConfig) -> list[ScoreConfig]:
    """The scores ``auto`` chooses from, in order of preference on a tie (the paper's first):
    full-state, position, and the position-normed time-normalized (fitted),
    displacement-normalized and displacement-capsule scores with ``spec``'s floor."""
    return [FullStateScoreConfig(), PositionScoreConfig(),
            TimeNormalizedScoreConfig(norm="position", floor=spec.floor),
            DisplacementNormalizedScoreConfig(norm="position", floor=spec.floor),
            DisplacementCapsuleScoreConfig(floor=spec.floor)]


def candidate_key(candidate: ScoreConfig) -> str:
    """The envelope key of an ``auto`` candidate: ``auto/NAME``."""
    return f"{AutoScoreConfig.name}/{candidate.name}"


def owner_of(key: str) -> str:
    """The name of the config's score an envelope key belongs to (``auto`` for its
    candidates', :func:`candidate_key`)."""
    return key.split("/")[0]


def measured_scores(scores: list[ScoreConfig]) -> dict[str, ScoreConfig]:
    """The scores whose deviations a calibration problem records, by envelope key: each
    listed score under its name, an ``auto`` score's candidates under :func:`candidate_key`."""
    out = {}
    for spec in scores:
        if spec.name == AutoScoreConfig.name:
            out.update({candidate_key(c): c for c in auto_candidates(spec)})
        else:
            out[spec.name] = spec
    return out
