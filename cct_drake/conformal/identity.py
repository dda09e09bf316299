"""What a calibration is bound to, compared field by field: identities as plain dicts.

A calibration records its *identity* (:attr:`BoundCalibration.identity
<cct_drake.conformal.base.BoundCalibration.identity>`): the true system, the nominal model,
the problem distribution, the planners whose plans were scored, the score, the method and the
tracking law. The identity is made above this module, from the config sections the
calibration was built from (:mod:`cct_drake.workflows.calibration.identity`); here two
identities are only compared, as JSON would store them, and the first differing field is
named in one line (:class:`CalibrationMismatch`).

An identity is versioned (``identity["version"]``, :data:`IDENTITY_VERSION`): a later change
of what an identity holds or how it is written bumps the version, and a calibration of
another version is then refused by name (:func:`version_mismatch`) instead of failing on
whichever field changed first. Identities written before the key existed read as version 1,
the form they have, so every earlier calibration file still loads and checks as before.

Planners are compared in a canonical form that only the config knows how to make (a section's
mapping, a seeded ``trajopt`` as its ``rrt+trajopt``, an option added later written out at its
default). A deployed planner therefore comes here as a :class:`PlannerForm`: its canonical
form and the reader that puts a recorded planner entry into that form, both made above.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass


class CalibrationMismatch(ValueError):
    """A calibration used for something it was not made for; one line naming the field."""


def _plain(value):
    """``value`` as JSON would give it back (tuples as lists, numpy scalars as floats)."""
    return json.loads(json.dumps(value))


IDENTITY_VERSION = 1
"""The version of the identities this package writes (``identity["version"]``)."""


def version_of(identity: dict) -> int:
    """An identity's version; one written before versions were recorded is version 1."""
    return identity.get("version", 1)


def version_mismatch(recorded: dict, expected: dict) -> str | None:
    """Why two identities are of different versions, in one line, or None (also when
    ``expected`` is a part of an identity that names no version)."""
    if "version" not in expected:
        return None
    have, want = version_of(recorded), expected["version"]
    if have == want:
        return None
    return (f"version: identity version {have!r} in the calibration, {want!r} expected; "
            "recalibrate with this cct_drake")


def fields(identity: dict) -> dict:
    """An identity's fields without its version (what :func:`identity_mismatch` compares once
    the versions agree)."""
    return {key: value for key, value in identity.items() if key != "version"}


def same_identity(a, b) -> bool:
    """Whether two identities (or parts of one) are equal as JSON would store them."""
    return _plain(a) == _plain(b)


def identity_mismatch(recorded: dict, expected: dict, prefix: str = "",
                      both_ways: bool = False, recorded_as: str = "in the calibration",
                      expected_as: str = "expected") -> str | None:
    """The first field where two identities differ, as ``"field: X in the calibration, Y
    expected"``, or None when every field ``expected`` names agrees.

    Fields that ``expected`` does not name are not compared (a caller checks what it knows),
    unless ``both_ways``: then a field recorded but not expected differs too. ``recorded_as``
    and ``expected_as`` name the two sides (a stored run's config against the one given:
    ``"in the stored run"``, ``"now"``).
    """
    for key, want in expected.items():
        field_name = f"{prefix}{key}"
        if key not in recorded:
            return f"{field_name}: not recorded {recorded_as}, {want!r} {expected_as}"
        have = recorded[key]
        if isinstance(want, dict) and isinstance(have, dict):
            found = identity_mismatch(have, want, f"{field_name}.", both_ways, recorded_as,
                                      expected_as)
            if found:
                return found
        elif _plain(have) != _plain(want):
            return f"{field_name}: {have!r} {recorded_as}, {want!r} {expected_as}"
    extra = next((key for key in recorded if key not in expected), None) if both_ways else None
    if extra is not None:
        return f"{prefix}{extra}: {recorded[extra]!r} {recorded_as}, not {expected_as}"
    return None


def execution_mismatch(recorded: dict | None, expected: dict | None) -> str | None:
    """How the tracking law a calibration's plans were executed under differs from the one
    expected (None: open loop, the paper's), or None when they agree. Compared both ways: a
    radius measured under one law says nothing of executions under another."""
    if same_identity(recorded, expected):
        return None
    def law(identity):
        return "open-loop" if identity is None else identity
    return (f"execution: {law(recorded)!r} in the calibration, {law(expected)!r} expected; "
            "calibrate under the execution the plans are deployed with")


@dataclass(frozen=True)
class PlannerForm:
    """A deployed planner as calibrations compare it
    (:func:`cct_drake.workflows.calibration.planner_form` makes it from a planner, its config
    section or their mapping).

    Attributes
    ----------
    form : dict
        The planner's canonical mapping, ``name`` first: two planners built alike have equal
        forms, and a planner's equals its section's.
    read : callable
        Puts one recorded ``identity["planner"]`` entry into the same form (an entry recorded
        before an option existed reads it at its default).
    """

    form: dict
    read: Callable[[dict], dict]


def planner_mismatch(recorded: list[dict] | None, planner: PlannerForm) -> str | None:
    """Why ``planner`` is none of the ``recorded`` planners (a calibration identity's
    ``planner`` entries; None: not recorded), in one line, or None when it is one of them."""
    if not isinstance(planner, PlannerForm):
        raise TypeError(f"planner: expected a PlannerForm (cct_drake.workflows.calibration."
                        f"planner_form of the planner), got {type(planner).__name__}")
    deployed = planner.form
    if recorded is None:
        return f"planner: not recorded in the calibration, {deployed['name']!r} expected"
    known = [planner.read(p) for p in recorded]
    same = [p for p in known if p["name"] == deployed["name"]]
    if any(same_identity(p, deployed) for p in same):
        return None
    if same:
        return identity_mismatch(same[0], deployed, "planner.", both_ways=True)
    return (f"planner: the calibration plans came from {[p['name'] for p in known]}, the plan "
            f"is made by {deployed['name']!r}")
