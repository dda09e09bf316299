"""The ``auto`` score's section: one of the other scores, chosen per level from data.

``auto`` chooses one of five scores (:func:`auto_candidates`) per level on the first
``fit_fraction`` of the calibration problems (the pilot split, with the deployment-matched
method) and fresh selection problems (:mod:`cct_drake.workflows.calibration.auto_score`), and
takes the chosen one's quantile on the others. It has no score class of its own: a
calibration records the chosen score. A calibration problem records the envelope of each
candidate under ``auto/NAME`` (:func:`candidate_key`, :func:`measured_scores`).
"""

from __future__ import annotations

from typing import ClassVar, Literal

from cct_drake.bounds import PositiveFloat, PositiveInt, Probability
from cct_drake.registry import SCORES, Kind
from cct_drake.scores.base import ScoreConfig
from cct_drake.scores.capsule import DisplacementCapsuleScoreConfig
from cct_drake.scores.displacement import DisplacementNormalizedScoreConfig
from cct_drake.scores.full_state import FullStateScoreConfig
from cct_drake.scores.position import PositionScoreConfig
from cct_drake.scores.time_profile import TimeNormalizedScoreConfig


class AutoScoreConfig(ScoreConfig):
    """The score :mod:`~cct_drake.workflows.calibration.auto_score` chooses per level on the
    fit split.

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


SCORES.register(Kind(AutoScoreConfig))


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
