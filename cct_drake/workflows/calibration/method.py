"""What the calibration workflow needs to know of a method, as one record per method.

Each method module (:mod:`~cct_drake.workflows.calibration.sup_over_plans`,
:mod:`~cct_drake.workflows.calibration.matched`) defines its :class:`Method`;
:data:`cct_drake.workflows.calibration.METHODS` maps the config's ``calibration.method`` to it,
and every place that depends on the method reads it there rather than testing the name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from cct_drake.config import CalibrationConfig


@dataclass(frozen=True)
class Method:
    """One calibration method.

    Attributes
    ----------
    name : str
        The config's ``calibration.method`` and the calibration files' ``method``.
    calibrate : callable
        ``calibrate(config, workers, progress, store, executor)``: one calibration per true
        system and score, keyed ``(label, score name)``.
    identity_options : callable
        ``identity_options(calibration_section)``: the method's options a calibration's
        identity records under ``method`` (besides ``name``, ``unplanned``, the noise draws and
        ``pac_delta``, which every method records).
    per_level : bool
        Whether its calibration exists at the config's levels only (a pilot per level).
    pools_planners : bool
        Whether the scores of several planners' calibrations can be pooled into one
        (``comparison.calibration_planners``: a sup over the union of their plans).
    not_recorded : str or None
        Why it cannot calibrate from recorded executions, or None when it can.
    """

    name: str
    calibrate: Callable
    identity_options: Callable[[CalibrationConfig], dict]
    per_level: bool
    pools_planners: bool
    not_recorded: str | None = None
