"""Calibrations that exist at their calibrated levels only.

A deployment-matched calibration has its own pilot and scores per level, and a levelwise one
(``auto``) its own score per level: neither says anything at a level it was not made for.
:class:`ByLevel` is what they share: levels keyed by :func:`level_key`, and a one-line error
naming the calibrated levels for any other.
"""

from __future__ import annotations

from cct_drake.conformal.identity import CalibrationMismatch


def level_key(alpha: float) -> float:
    """The key of a level ``alpha`` in a calibration's ``levels`` (to 10 decimals)."""
    return round(float(alpha), 10)


class ByLevel:
    """Mixin of a calibration dataclass whose ``levels`` maps each calibrated ``alpha`` to
    that level's part; ``kind`` names the calibration in errors."""

    levels: dict
    kind: str

    def _key_levels(self, levels: dict) -> dict:
        """``levels`` keyed by :func:`level_key`; refused when empty."""
        if not levels:
            raise ValueError(f"a {self.kind} calibration needs at least one level")
        return {level_key(alpha): part for alpha, part in levels.items()}

    def level(self, alpha: float):
        """The part of level ``alpha``; a one-line error naming the calibrated levels."""
        try:
            return self.levels[level_key(alpha)]
        except KeyError:
            known = ", ".join(f"{a:g}" for a in self.alphas)
            raise CalibrationMismatch(f"alpha={alpha:g} was not calibrated by this {self.kind} "
                                      f"calibration (alphas: {known})") from None

    @property
    def alphas(self) -> list[float]:
        return sorted(self.levels)
