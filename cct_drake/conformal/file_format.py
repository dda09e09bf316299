"""Calibration files: ``{"format": FORMAT, "calibrations": [entry, ...]}``, one entry per
calibration, each read by the class of its method (:data:`METHODS`).

An entry is a calibration's :meth:`~cct_drake.conformal.base.BoundCalibration.to_dict`. Its
``method`` key names the class that reads it (an entry without one is the paper's
``sup-over-plans``, as files written before there were several methods); an entry with a
``score_name`` holds a score chosen per level
(:class:`~cct_drake.conformal.per_level.LevelwiseCalibration`), each level read by the class of
that method. Every file written since identity checks exist reads (files of an older format
are refused in one line that says to recalibrate).

Example
-------
>>> import numpy as np
>>> from cct_drake.conformal import Calibration
>>> cal = Calibration(np.arange(1.0, 20.0), system="dubins")
>>> calibration_from_json(calibrations_to_json([cal])).q(0.5)
10.0
"""

from __future__ import annotations

import json
from pathlib import Path

from cct_drake.conformal.base import BoundCalibration
from cct_drake.conformal.calibration import Calibration
from cct_drake.conformal.matched import MatchedCalibration
from cct_drake.conformal.per_level import LevelwiseCalibration

FORMAT = "cct_drake.calibrations/2"
"""The file format: ``{"format": FORMAT, "calibrations": [entry, ...]}``."""

METHODS: dict[str, type[BoundCalibration]] = {
    Calibration.method: Calibration,
    MatchedCalibration.method: MatchedCalibration,
}
"""Calibration method (an entry's ``method``) -> the class that reads its entries."""


OBJECT_FIELDS = ("identity", "metadata", "score")
"""The fields of an entry (or of one of its levels) that hold a JSON object when present."""


def calibration_from_dict(data: dict) -> BoundCalibration:
    """One file entry as the calibration class of its method (a one-line ``ValueError``
    naming the field when a field of :data:`OBJECT_FIELDS` or ``pac_delta`` has the wrong
    JSON type, which the classes would meet later as an AttributeError or in ``q``)."""
    if not isinstance(data, dict):
        raise ValueError("a calibration entry must be a JSON object")
    method = data.get("method", Calibration.method)
    if method not in METHODS:
        raise ValueError(f"unknown calibration method {method!r}")
    _check_field_types(data)
    if "score_name" in data:  # a score chosen per level, one calibration per level
        levels = data.get("levels")
        for level in levels if isinstance(levels, list) else []:
            if isinstance(level, dict):
                _check_field_types(level, "levels: ")
        return LevelwiseCalibration.from_dict(data, METHODS[method])
    return METHODS[method].from_dict(data)


def _check_field_types(data: dict, where: str = "") -> None:
    for key in OBJECT_FIELDS:
        if key in data and not isinstance(data[key], dict):
            raise ValueError(f"{where}{key}: expected a JSON object, got {_json_kind(data[key])}")
    delta = data.get("pac_delta")
    if delta is not None and (isinstance(delta, bool) or not isinstance(delta, int | float)):
        raise ValueError(f"{where}pac_delta: expected a number or null, got {_json_kind(delta)}")


def _json_kind(value) -> str:
    """What a JSON value is, for an error message (the value itself may be long)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    return {str: "a string", list: "a list", dict: "an object"}.get(type(value), repr(value))


def calibrations_to_json(calibrations) -> str:
    """The text of a file holding ``calibrations``."""
    return json.dumps({"format": FORMAT, "calibrations": [c.to_dict() for c in calibrations]},
                      indent=1)


def calibrations_from_json(text: str) -> list[BoundCalibration]:
    """Every calibration of a file's text; a one-line ``ValueError`` for anything else."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise ValueError(f"not a calibration file (not JSON: {err.msg})") from None
    if not isinstance(data, dict):
        raise ValueError("not a calibration file (expected a JSON object)")
    if "format_version" in data:
        raise ValueError(f"unsupported calibration format {data['format_version']!r}: it "
                         "predates identity checks; recalibrate with cct-drake calibrate")
    if data.get("format") != FORMAT:
        raise ValueError(f"unsupported calibration format {data.get('format')!r} "
                         f"(this version reads {FORMAT!r})")
    entries = data.get("calibrations")
    if not isinstance(entries, list) or not entries:
        raise ValueError("not a calibration file (no calibrations)")
    try:
        return [calibration_from_dict(entry) for entry in entries]
    except (KeyError, TypeError) as err:
        raise ValueError(f"not a calibration file (bad entry: {err})") from None


def calibration_from_json(text: str) -> BoundCalibration:
    """The calibration of a file's text that holds exactly one."""
    return _single(calibrations_from_json(text), "this text")


def save_calibrations(path, calibrations) -> None:
    """Write several calibrations (true systems, scores) into one file."""
    Path(path).write_text(calibrations_to_json(calibrations))


def load_calibrations(path) -> list[BoundCalibration]:
    """Every calibration of the file at ``path`` (a one-line ``ValueError`` if it is not a
    calibration file, ``OSError`` if it cannot be read)."""
    return calibrations_from_json(Path(path).read_text())


def load_calibration(path) -> BoundCalibration:
    """The calibration of a file that holds exactly one."""
    return _single(load_calibrations(path), path)


def _single(calibrations: list, source) -> BoundCalibration:
    if len(calibrations) != 1:
        labels = ", ".join(f"{c.label} ({c.score_name})" for c in calibrations)
        raise ValueError(f"{source} holds {len(calibrations)} calibrations ({labels}); read "
                         "it with load_calibrations and choose one")
    return calibrations[0]
