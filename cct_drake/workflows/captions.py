"""One line naming how a figure's radii were calibrated: the score, the method, the size.

A coverage or success curve means little without the calibration behind it: the same
planner on the same problems succeeds more with a time-normalized score than with the
paper's, and a radius from 20 calibration problems is far noisier than one from 200. The
figures (:mod:`cct_drake.viz`) carry these lines in their titles; they are built here, where
configs and calibrations are known (the pictures sit below the conformal layer).
"""

from __future__ import annotations

from cct_drake.config import ExperimentConfig


def _pac(delta: float | None) -> str:
    """The PAC quantile's part of a caption (none for the paper's quantile)."""
    return "" if delta is None else f", PAC δ={delta:g}"


def config_caption(config: ExperimentConfig) -> str:
    """The method and the calibration size of ``config``, e.g. ``sup-over-plans, 50
    calibration problems`` (with the pilot and matched splits of the deployment-matched
    method, and a PAC quantile's ``δ``). The score is each panel's own."""
    cal = config.calibration
    size = f"{cal.n_problems} calibration problems"
    if cal.method == "deployment-matched":
        pilot = cal.n_pilot()
        size += f" (pilot {pilot}, matched {cal.n_problems - pilot})"
    return f"{cal.method}, {size}{_pac(cal.pac_delta)}"


def calibration_caption(calibration, alpha: float) -> str:
    """The score, the method and the number of scores behind ``q_α`` of one calibration, e.g.
    ``full-state score, sup-over-plans, n=100`` (``auto → time-normalized score`` where
    ``auto`` chose at ``alpha``)."""
    score = calibration.score_name
    if hasattr(calibration, "chosen"):
        score = f"{score} → {calibration.chosen(alpha)}"
    return (f"{score} score, {calibration.method}, n={calibration.n_scores(alpha)}"
            f"{_pac(calibration.pac_delta)}")
