"""System sections: a case study's nominal model and true systems, chosen by ``name``.

Each class is registered in :data:`cct_drake.registry.SYSTEMS` with the function that builds
its nominal model (:mod:`cct_drake.workflows.build`).
"""

from __future__ import annotations

from dataclasses import fields
from typing import ClassVar, Literal, get_type_hints

from pydantic import Field, create_model, model_serializer, model_validator

from cct_drake.bounds import Fraction, PositiveInt
from cct_drake.config.base import Section, registered
from cct_drake.config.true_systems import or_plugged_in
from cct_drake.dynamics.drake_quadrotor import DrakeQuadrotorParams
from cct_drake.dynamics.dubins import DubinsParams, default_noise_clip
from cct_drake.dynamics.quadrotor import QuadrotorParams
from cct_drake.registry import SYSTEMS


def params_fields(params: type, names) -> dict:
    """``{name: (type, default)}`` of the fields ``names`` of the dataclass ``params``, read
    from it (types with their bounds), to define a config section by (``create_model``)."""
    hints = get_type_hints(params, include_extras=True)
    defaults = {f.name: f.default for f in fields(params)}
    return {name: (hints[name], defaults[name]) for name in names}


MISMATCHES = ("beta", "turn_gain", "heading_drift", "noise_std", "noise_clip")
"""The parameters of :class:`~cct_drake.dynamics.DubinsParams` a true car may change."""

_DubinsMismatch = create_model("_DubinsMismatch", __base__=Section,
                               **params_fields(DubinsParams, MISMATCHES))


class DubinsMismatchConfig(_DubinsMismatch):
    """One true Dubins car with a mismatch of any kind: the fields :data:`MISMATCHES` of
    :class:`~cct_drake.dynamics.DubinsParams` (read from it, nominal by default).

    ``label`` names its rows in the result tables (default: its non-nominal parameters, e.g.
    ``gain=0.8``). ``noise_clip`` defaults to three ``noise_std``
    (:func:`~cct_drake.dynamics.dubins.default_noise_clip`).
    """

    label: str | None = None

    @model_validator(mode="before")
    @classmethod
    def _clip_at_three_sigma(cls, data):
        std = data.get("noise_std", 0.0) if isinstance(data, dict) else None
        if data.get("noise_clip") is None and isinstance(std, int | float) \
                and not isinstance(std, bool):
            data = {**data, "noise_clip": default_noise_clip(std)}
        return data

    def default_label(self) -> str:
        """``gain=0.8_noise=0.05``: every field off the nominal car's, the clip only where it
        is not the default three ``noise_std``."""
        names = dict(zip(MISMATCHES, ("beta", "gain", "drift", "noise", "clip"), strict=True))
        nominal = DubinsMismatchConfig().model_dump()
        nominal["noise_clip"] = default_noise_clip(self.noise_std)
        parts = [f"{short}={getattr(self, key):g}" for key, short in names.items()
                 if getattr(self, key) != nominal[key]]
        return "_".join(parts) or "nominal"


_DubinsCar = create_model("_DubinsCar", __base__=Section,
                          **params_fields(DubinsParams, ("dt", "speed", "max_turn_rate")))


class DubinsSystemConfig(_DubinsCar):
    """The Dubins car (paper Sec. V-A (i)); one true system per ``betas`` entry (the paper's
    slowdown), then one per ``true_systems`` entry (mismatches of other kinds). ``dt``,
    ``speed`` and ``max_turn_rate`` are :class:`~cct_drake.dynamics.DubinsParams`' (read from it).

    Defaults: unit speed, ``dt = 0.1`` s and ``|u| <= 1`` rad/s. A 25-unit workspace is
    crossed in a few hundred steps, the turning radius (1 unit) is small next to the
    obstacles (radius 1-3), and the RRT holding controls 1-20 steps solves most sampled
    problems within the paper's 2,000 iterations. A noisy true system executes each
    calibration plan ``noise_draws_per_plan`` times (Rem. stochastic-dynamics).
    """

    name: ClassVar[str] = "dubins"
    betas: list[Fraction] = Field(default_factory=list)
    true_systems: list[or_plugged_in(DubinsMismatchConfig)] = Field(default_factory=list)
    noise_draws_per_plan: PositiveInt = 1

    @model_validator(mode="after")
    def _some_true_system(self):
        if not self.betas and not self.true_systems:
            raise ValueError("betas: give at least one true system (betas or true_systems)")
        labels = [f"beta={b:g}" for b in self.betas] + [
            t.label or t.default_label() for t in self.true_systems]
        if len(set(labels)) != len(labels):
            raise ValueError(f"true_systems: labels must be unique, got {labels}")
        return self


QuadrotorDynamicsConfig = create_model(
    "QuadrotorDynamicsConfig",
    __base__=Section,
    __doc__="""Parameters of the planar quadrotor: the fields of
    :class:`cct_drake.dynamics.QuadrotorParams` (their types and defaults, read from it) but
    ``stochastic``, which the use decides (the true system is, the nominal model is not).""",
    **params_fields(QuadrotorParams,
                    [f.name for f in fields(QuadrotorParams) if f.name != "stochastic"]),
)


_DrakeOptions = create_model("_DrakeOptions", __base__=Section, **params_fields(
    DrakeQuadrotorParams, [f.name for f in fields(DrakeQuadrotorParams)]))


class QuadrotorTrueSystemConfig(_DrakeOptions):
    """One true quadrotor: the package's noisy equations (``simulator: analytic``, the
    paper's) or the vehicle simulated by Drake (``simulator: drake``,
    :mod:`cct_drake.dynamics.drake_quadrotor`, whose options are
    :class:`~cct_drake.dynamics.drake_quadrotor.DrakeQuadrotorParams`' fields, read from it).
    Both take the section's dynamics parameters and disturbance. ``label`` names its rows."""

    label: str
    simulator: Literal["analytic", "drake"] = "analytic"

    @model_validator(mode="after")
    def _drake_options_for_drake(self):
        if self.simulator == "analytic":
            foreign = sorted(self.model_fields_set & set(_DrakeOptions.model_fields))
            if foreign:
                raise ValueError(f"{foreign[0]}: only a true system with simulator: drake "
                                 "takes this option")
        return self


class QuadrotorSystemConfig(QuadrotorDynamicsConfig):
    """The planar quadrotor case study (paper Sec. V-A (ii)): one stochastic true system.

    ``nominal_model`` is the planners' model: a checkpoint path written by
    ``cct-drake train-nominal`` (relative paths are taken from the working directory), the
    checkpoint shipped in ``cct_drake/data`` when omitted, or ``analytic`` for the noiseless
    equations themselves. Each calibration plan is executed ``noise_draws_per_plan`` times on
    the true system (Rem. stochastic-dynamics). ``true_systems`` replaces the paper's one true
    system (labelled ``quadrotor``) by a list (:class:`QuadrotorTrueSystemConfig`: the
    equations, or the vehicle simulated by Drake); simulators plugged in by import path
    (``name: python``, :mod:`.true_systems`) stand beside them, or beside the paper's noisy
    quadrotor when the list names no other. Omitted, it dumps as configs did before.
    """

    name: ClassVar[str] = "quadrotor"
    nominal_model: str | None = None
    noise_draws_per_plan: PositiveInt = 1
    true_systems: list[or_plugged_in(QuadrotorTrueSystemConfig)] | None = Field(
        default=None, min_length=1)

    @model_validator(mode="after")
    def _unique_labels(self):
        labels = [t.label or t.default_label() for t in self.true_systems or ()]
        if len(set(labels)) != len(labels):
            raise ValueError(f"true_systems: labels must be unique, got {labels}")
        return self

    @model_serializer(mode="wrap")
    def _dump_given_systems_only(self, handler):
        # none given: the section dumps (and its configs hash) as before
        data = handler(self)
        if self.true_systems is None:
            data.pop("true_systems", None)
        return data


SystemConfig = registered(SYSTEMS)
"""A system section: the class registered under its ``name``."""
