"""A calibration whose score is chosen per level: one calibration for each level.

The ``auto`` score (:mod:`cct_drake.workflows.calibration.auto_score`) chooses, at each level
``α`` of the config, the candidate score under which the planner solves the most tightened
problems at that level, looking at the fit split of the calibration problems and at fresh
selection problems only. Which score is best depends on the level (under a turn-rate gain error
a displacement score solves the most problems at ``1 - α = 0.5`` and swallows the goal at
``0.9``), so one choice for all levels gives up planner success at the others.
:class:`LevelwiseCalibration` holds, for each calibrated level, the calibration of the score
chosen there: a :class:`~cct_drake.conformal.calibration.Calibration` (the paper's method) or a
:class:`~cct_drake.conformal.matched.MatchedCalibration` (deployment-matched), whose guarantee
the level then carries.

The guarantee, level by level
-----------------------------
At a level ``α``, the score and its fitted shape are functions of the fit split ``F`` and the
selection problems only. Given them they are fixed, and the scores of the quantile split and of
a test problem are exchangeable, so the level's calibration gives ``P(R <= q_α | F) >= 1 - α``
for its score's tube, and the certificate at ``α`` inherits the paper's statement for that tube;
averaging over ``F`` gives it marginally. Each level's statement is about its own score: two
levels may certify with tubes of different shapes, and nothing is claimed at a level that was
not calibrated (the choice at ``α`` was made for ``α``), so any other ``alpha`` is an error. A
deployment-matched level carries that method's statement
(:mod:`cct_drake.conformal.matched`: for plans of its own planner on the problem tightened by
its pilot) in place of the paper's, by the same argument with ``F`` the pilot split.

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

import numpy as np

from cct_drake.conformal.base import BoundCalibration
from cct_drake.conformal.identity import same_identity
from cct_drake.conformal.levels import ByLevel
from cct_drake.scores import Score


@dataclass(eq=False)
class LevelwiseCalibration(ByLevel, BoundCalibration):
    """One calibration per calibrated level, each of the score chosen there.

    Parameters
    ----------
    levels : dict of float to Calibration or MatchedCalibration
        Level ``alpha`` -> the calibration certifying at that level (its own score), all of
        one method.
    system : str
        Name of the true system the scores were measured on.
    score_name : str
        The configured score these were chosen for (``auto``).
    metadata, identity : dict
        As for :class:`~cct_drake.conformal.calibration.Calibration`; ``metadata["auto"]``
        records what was chosen at each level and why.
    """

    levels: dict[float, BoundCalibration]
    system: str
    score_name: str = "auto"
    metadata: dict = field(default_factory=dict)
    identity: dict = field(default_factory=dict)

    kind = "levelwise"

    def __post_init__(self):
        self.levels = self._key_levels(self.levels)
        if len({cal.method for cal in self.levels.values()}) > 1:
            raise ValueError("a levelwise calibration's levels need one calibration method")

    @property
    def method(self) -> str:
        """The levels' calibration method (``sup-over-plans`` or ``deployment-matched``)."""
        return next(iter(self.levels.values())).method

    @property
    def plans_of_its_planner(self) -> bool:
        """Whether :meth:`certify` needs the planner: as the levels' method says."""
        return next(iter(self.levels.values())).plans_of_its_planner

    @property
    def pac_delta(self) -> float | None:
        """The levels' PAC ``δ`` (one for all of them: they come from one config)."""
        return next(iter(self.levels.values())).pac_delta

    def chosen(self, alpha: float) -> str:
        """The name of the score certifying at level ``alpha``."""
        return self.level(alpha).score.name

    def scores_at(self, alpha: float) -> np.ndarray:
        return self.level(alpha).scores_at(alpha)

    def score_at(self, alpha: float) -> Score:
        return self.level(alpha).score_at(alpha)

    def tightening_q(self, alpha: float) -> float:
        return self.level(alpha).tightening_q(alpha)

    def infinite_cause(self, alpha: float) -> str:
        return self.level(alpha).infinite_cause(alpha)

    # ------------------------------------------------------------------ persistence
    def to_dict(self) -> dict:
        """One entry of a calibration file: each level's calibration without the identity,
        which the entry holds once, and without its metadata where that is the entry's."""
        levels = []
        for alpha, cal in sorted(self.levels.items()):
            entry = {k: v for k, v in cal.to_dict().items()
                     if k not in ("identity", "method", "system")}
            if same_identity(entry["metadata"], self.metadata):
                del entry["metadata"]
            levels.append({"alpha": alpha, **entry})
        return {"method": self.method, "system": self.system, "score_name": self.score_name,
                "levels": levels, "identity": self.identity, "metadata": self.metadata}

    @classmethod
    def from_dict(cls, data: dict, level_class: type[BoundCalibration]) -> LevelwiseCalibration:
        """The inverse of :meth:`to_dict`; each level is read by ``level_class`` (the class
        of the entry's method, :data:`cct_drake.conformal.file_format.METHODS`)."""
        metadata = data.get("metadata", {})
        levels = {float(lv["alpha"]): level_class.from_dict(
                      {"metadata": metadata, **lv, "method": data["method"],
                       "system": data["system"], "identity": data.get("identity", {})})
                  for lv in data["levels"]}
        return cls(levels, data["system"], data.get("score_name", "auto"), metadata,
                   data.get("identity", {}))

    def __repr__(self) -> str:
        parts = ", ".join(f"1-α={1 - a:.2g}: {cal.score.name} q {cal.q(a):.3g}"
                          for a, cal in sorted(self.levels.items()))
        return (f"LevelwiseCalibration(system={self.system!r}, label={self.label!r}, "
                f"score={self.score_name!r}; {parts})")
