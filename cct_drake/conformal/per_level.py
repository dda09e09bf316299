"""A calibration whose score is chosen per level: one paper's calibration for each level.

The ``auto`` score (:mod:`cct_drake.workflows.auto_score`) chooses, at each level ``α`` of the
config, the candidate score that leaves the planner the most room at that level, looking at
the fit split of the calibration problems only. Which score is best depends on the level (under
a turn-rate gain error a displacement score solves the most problems at ``1 - α = 0.5`` and
swallows the goal at ``0.9``), so one choice for all levels gives up planner success at the
others. :class:`LevelwiseCalibration` holds, for each calibrated level, the
:class:`~cct_drake.conformal.calibration.Calibration` of the score chosen there.

The guarantee, level by level
-----------------------------
At a level ``α``, the score and its fitted shape are functions of the fit split ``F`` only.
Given ``F`` they are fixed, and the scores of the quantile split and of a test problem are
exchangeable, so the level's calibration gives ``P(R <= q_α | F) >= 1 - α`` for its score's
tube, and the certificate at ``α`` inherits the paper's statement for that tube; averaging
over ``F`` gives it marginally. Each level's statement is about its own score: two levels may
certify with tubes of different shapes, and nothing is claimed at a level that was not
calibrated (the choice at ``α`` was made for ``α``), so any other ``alpha`` is an error.

Example
-------
>>> import numpy as np
>>> from cct_drake.conformal import Calibration
>>> low = Calibration(np.arange(1.0, 20.0), system="dubins")
>>> cal = LevelwiseCalibration({0.5: low, 0.1: low}, system="dubins")
>>> cal.q(0.1), cal.alphas
(18.0, [0.1, 0.5])
"""

from __future__ import annotations

from dataclasses import dataclass, field

from cct_drake.conformal.calibration import (
    METHOD,
    BoundCalibration,
    Calibration,
    CalibrationMismatch,
)
from cct_drake.conformal.matched import level_key
from cct_drake.problems import PlanningProblem, Tube


@dataclass(eq=False)
class LevelwiseCalibration(BoundCalibration):
    """One :class:`~cct_drake.conformal.calibration.Calibration` per calibrated level.

    Parameters
    ----------
    levels : dict of float to Calibration
        Level ``alpha`` -> the calibration certifying at that level (its own score).
    system : str
        Name of the true system the scores were measured on.
    score_name : str
        The configured score these were chosen for (``auto``).
    metadata, identity : dict
        As for :class:`~cct_drake.conformal.calibration.Calibration`; ``metadata["auto"]``
        records what was chosen at each level and why.
    """

    levels: dict[float, Calibration]
    system: str
    score_name: str = "auto"
    metadata: dict = field(default_factory=dict)
    identity: dict = field(default_factory=dict)

    method = METHOD

    def __post_init__(self):
        self.levels = {level_key(alpha): cal for alpha, cal in self.levels.items()}
        if not self.levels:
            raise ValueError("a levelwise calibration needs at least one level")

    def level(self, alpha: float) -> Calibration:
        """The calibration of level ``alpha``; a one-line error naming the calibrated ones."""
        try:
            return self.levels[level_key(alpha)]
        except KeyError:
            known = ", ".join(f"{a:g}" for a in self.alphas)
            raise CalibrationMismatch(
                f"alpha={alpha:g} was not calibrated: the {self.score_name} score was chosen "
                f"per level, at alphas {known}") from None

    @property
    def alphas(self) -> list[float]:
        return sorted(self.levels)

    @property
    def pac_delta(self) -> float | None:
        """The levels' PAC ``δ`` (one for all of them: they come from one config)."""
        return next(iter(self.levels.values())).pac_delta

    def chosen(self, alpha: float) -> str:
        """The name of the score certifying at level ``alpha``."""
        return self.level(alpha).score.name

    def n_scores(self, alpha: float) -> int:
        return self.level(alpha).n

    def q(self, alpha: float) -> float:
        return self.level(alpha).q(alpha)

    def tightening_q(self, alpha: float) -> float:
        return self.level(alpha).tightening_q(alpha)

    def rank(self, alpha: float) -> int:
        return self.level(alpha).rank(alpha)

    def tube(self, alpha: float, n_states: int) -> Tube:
        return self.level(alpha).tube(alpha, n_states)

    def tighten(self, problem: PlanningProblem, alpha: float) -> PlanningProblem:
        return self.level(alpha).tighten(problem, alpha)

    def infinite_reason(self, alpha: float) -> str:
        return self.level(alpha).infinite_reason(alpha)

    def covered(self, nominal_states, true_states, alpha: float) -> bool:
        return self.level(alpha).covered(nominal_states, true_states, alpha)

    # ------------------------------------------------------------------ persistence
    def to_dict(self) -> dict:
        """One entry of a calibration file: each level's calibration without the identity
        and metadata, which the entry holds once."""
        levels = [{"alpha": alpha, **{k: v for k, v in cal.to_dict().items()
                                      if k not in ("identity", "metadata", "method", "system")}}
                  for alpha, cal in sorted(self.levels.items())]
        return {"method": self.method, "system": self.system, "score_name": self.score_name,
                "levels": levels, "identity": self.identity, "metadata": self.metadata}

    @classmethod
    def from_dict(cls, data: dict) -> LevelwiseCalibration:
        levels = {float(lv["alpha"]): Calibration.from_dict({**lv, "system": data["system"]})
                  for lv in data["levels"]}
        return cls(levels, data["system"], data.get("score_name", "auto"),
                   data.get("metadata", {}), data.get("identity", {}))

    def __repr__(self) -> str:
        parts = ", ".join(f"1-α={1 - a:.2g}: {cal.score.name} q {cal.q(a):.3g}"
                          for a, cal in sorted(self.levels.items()))
        return (f"LevelwiseCalibration(system={self.system!r}, label={self.label!r}, "
                f"score={self.score_name!r}; {parts})")
