"""Planner sections: the planners' own option dataclasses, chosen by ``name``.

``rrt`` is :class:`~cct_drake.planners.RRTOptions` itself; ``trajopt`` is
:class:`~cct_drake.planners.TrajoptOptions` plus where its initial guess comes from;
``rrt+trajopt`` holds one of each (both in :mod:`cct_drake.planners.trajopt_options`). A
planner section without ``name`` is the RRT (configs written before there were several
planners). Every planner registers its section in :data:`cct_drake.registry.PLANNERS`, in its
own module.

A section's *identity* (:func:`section_identity`) is the form in which calibrations compare
planners: its mapping (what they record), except that ``trajopt`` seeded by an RRT is the
``rrt+trajopt`` it builds (:meth:`TrajoptConfig.seeded`), so it equals the identity of the
planner built from it (:meth:`cct_drake.planners.Planner.identity`). :func:`mapping_identity`
reads a stored mapping of either form, a section's or a planner's ``describe()``, and
:func:`with_omitted_defaults` writes out the options a mapping leaves out at their default.
"""

from __future__ import annotations

import json
from dataclasses import MISSING, fields, is_dataclass

from cct_drake.planners.rrt import RRTOptions
from cct_drake.planners.seeded import seeded_identity
from cct_drake.planners.trajopt_options import TrajoptConfig
from cct_drake.registry import PLANNERS
from cct_drake.sections import dump_registered, registered

RRTConfig = RRTOptions
"""The ``rrt`` section is the RRT's options (the name is kept for callers)."""


PlannerConfig = registered(PLANNERS, default="rrt")
"""A planner section: the config class registered under its ``name`` (default ``rrt``)."""


def section_identity(section) -> dict:
    """The identity of a planner section: its JSON mapping, ``name`` first (without the options
    it omits at their default), with ``trajopt`` seeded by an RRT as its ``rrt+trajopt``
    (:meth:`TrajoptConfig.seeded`). It equals the identity of the planner built from it."""
    seeded = section.seeded() if isinstance(section, TrajoptConfig) else None
    return dump_registered(section if seeded is None else seeded)


def mapping_identity(data: dict) -> dict:
    """The identity of a JSON-plain planner mapping with its ``name``, in either form: a
    section's (:func:`section_identity`, as calibrations record it; options read as they are,
    so that an old record compares as it was written) or a planner's ``describe()``.

    A planner's description is its section's mapping but in two places: a seeded planner
    names its stages ``guess`` and ``optimizer``
    (:func:`~cct_drake.planners.seeded.seeded_identity`), and a trajectory optimizer does not
    describe ``initial_guess`` (on its own it starts from the section's default, the straight
    line).
    """
    if "guess" in data and "optimizer" in data:  # a seeded planner's describe()
        return seeded_identity(data["name"], mapping_identity(data["guess"]), data["optimizer"])
    if data["name"] != TrajoptConfig.name:
        return data
    options = {k: v for k, v in data.items() if k not in ("name", "initial_guess")}
    guess = data.get("initial_guess", TrajoptConfig.initial_guess)
    if guess == "rrt":  # the section's rule (TrajoptConfig.seeded), with these options
        return {**section_identity(TrajoptConfig(initial_guess="rrt")), "trajopt": options}
    return {"name": data["name"], **options, "initial_guess": guess}


def with_omitted_defaults(identity: dict) -> dict:
    """``identity`` with each option that its section leaves out at its default
    (``OMITTED_AT_DEFAULT``, :func:`~cct_drake.bounds.omit_defaults`) written out where it is
    missing, in the section's stages too.

    Two identities are the same planner exactly when these forms are equal: an option added
    after a calibration was made is missing from its record and reads as its default. A
    planner whose name is not registered is returned as it is.
    """
    name = identity.get("name")
    return identity if name not in PLANNERS else _filled(identity, PLANNERS.get(name).config)


def _filled(data: dict, section: type) -> dict:
    """``data``, a mapping of the option dataclass ``section``, with its omitted defaults."""
    if not is_dataclass(section):
        return data
    filled = dict(data)
    omitted = getattr(section, "OMITTED_AT_DEFAULT", ())
    for f in fields(section):
        if f.name in omitted:
            filled.setdefault(f.name, json.loads(json.dumps(f.default)))
        elif isinstance(filled.get(f.name), dict) and f.default_factory is not MISSING:
            stage = f.default_factory()  # a stage section (rrt+trajopt's rrt and trajopt)
            filled[f.name] = _filled(filled[f.name], type(stage))
    return filled
