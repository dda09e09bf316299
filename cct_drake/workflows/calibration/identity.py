"""Identities made from config sections: what a calibration is bound to, and a deployed
planner's form.

:mod:`cct_drake.conformal.identity` compares identities as plain dicts and never reads a
config section; the dicts are made here. A calibration's identity is the canonical dump of the
sections its scores depend on (:func:`calibration_identity`); a planner is compared in the form
of its section (:func:`planner_form`): a built planner, the section it was built from and their
mappings are the same planner, and an option added after a calibration was recorded reads at
its default.
"""

from __future__ import annotations

import dataclasses
import json

from cct_drake.config import ExperimentConfig, PlannerConfig, ScoreConfig
from cct_drake.config.planners import mapping_identity, section_identity, with_omitted_defaults
from cct_drake.conformal import PlannerForm
from cct_drake.conformal.identity import IDENTITY_VERSION
from cct_drake.dynamics import Dynamics
from cct_drake.sections import dump_registered
from cct_drake.workflows import build
from cct_drake.workflows.calibration.method import Method
from cct_drake.workflows.systems import TrueSystem


def calibration_identity(config: ExperimentConfig, method: Method, system: TrueSystem,
                         spec: ScoreConfig, planners: list[PlannerConfig],
                         nominal: Dynamics) -> dict:
    """What a calibration of ``config`` by ``method`` on ``system`` under ``spec`` depends
    on, made with the plans of ``planners`` (:attr:`cct_drake.conformal.Calibration.identity`),
    and the tracking law its plans were executed under unless that is open loop: the
    canonical dumps of those sections, under the identity version
    (:data:`~cct_drake.conformal.identity.IDENTITY_VERSION`)."""
    cal = config.calibration
    options = {"name": method.name, "unplanned": cal.unplanned,
               "noise_draws_per_plan": system.draws, **method.identity_options(cal)}
    if cal.pac_delta is not None:
        options["pac_delta"] = cal.pac_delta
    identity = {
        "version": IDENTITY_VERSION,
        "true_system": system.dynamics.identity(),
        "nominal_model": nominal.identity(),
        "problems": build.problems_identity(config.problems),
        "planner": [dump_registered(p) for p in planners],
        "score": dump_registered(spec),
        "method": options,
    }
    law = build.tracking_law(config, nominal)
    if law.closed_loop:  # open loop (the paper's) is recorded by its absence, as before
        identity["execution"] = law.identity()
    return identity


def planner_identity(planner) -> dict:
    """A planner in the form in which two planners compare equal exactly when they are built
    alike: its config section's mapping (``identity["planner"]`` entries), ``name`` first.

    Parameters
    ----------
    planner : Planner, planner config section, or dict
        A built planner (its :meth:`~cct_drake.planners.Planner.identity`), a config section
        (``RRTOptions``, ``TrajoptConfig``, ``RRTTrajoptConfig``, ...; its
        :func:`~cct_drake.config.planners.section_identity`), or the mapping of either with
        every option given (:func:`~cct_drake.config.planners.mapping_identity`).
    """
    if callable(getattr(planner, "identity", None)):
        return planner.identity()
    if isinstance(planner, dict):
        if not isinstance(planner.get("name"), str):
            raise ValueError(f"planner: a planner's mapping needs its name, got {planner!r}")
        return mapping_identity(json.loads(json.dumps(planner)))
    if dataclasses.is_dataclass(planner) and isinstance(getattr(planner, "name", None), str):
        return section_identity(planner)
    raise TypeError(f"planner: expected a planner, a planner config section or its "
                    f"mapping, got {type(planner).__name__}")


def compared_form(planner) -> dict:
    """:func:`planner_identity` with the options left out at their default written out
    (:func:`~cct_drake.config.planners.with_omitted_defaults`): the form planners are compared
    in, so that a calibration recorded before an option existed reads it at its default."""
    return with_omitted_defaults(planner_identity(planner))


def planner_form(planner) -> PlannerForm:
    """``planner`` (a built planner, its config section or their mapping) as calibrations
    compare it (:meth:`~cct_drake.conformal.BoundCalibration.check_planner`)."""
    return PlannerForm(compared_form(planner), compared_form)
