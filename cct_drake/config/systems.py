"""System sections: a case study's nominal model and true systems, chosen by ``name``.

Each class is registered in :data:`cct_drake.registry.SYSTEMS` with the function that builds
its nominal model (:mod:`cct_drake.workflows.build`).
"""

from __future__ import annotations

from dataclasses import fields
from typing import ClassVar, get_type_hints

from pydantic import Field, create_model, model_validator

from cct_drake.bounds import Fraction, NonNegativeFloat, PositiveFloat, PositiveInt
from cct_drake.config.base import Section, registered
from cct_drake.dynamics.quadrotor import QuadrotorParams
from cct_drake.registry import SYSTEMS


class DubinsMismatchConfig(Section):
    """One true Dubins car with a mismatch of any kind (:class:`~cct_drake.dynamics.DubinsParams`).

    ``label`` names its rows in the result tables (default: its non-nominal parameters, e.g.
    ``gain=0.8``).
    """

    label: str | None = None
    beta: Fraction = 0.0
    turn_gain: PositiveFloat = 1.0
    heading_drift: float = 0.0
    noise_std: NonNegativeFloat = 0.0
    noise_clip: NonNegativeFloat = 3.0

    def default_label(self) -> str:
        nominal = DubinsMismatchConfig()
        names = {"beta": "beta", "turn_gain": "gain", "heading_drift": "drift",
                 "noise_std": "noise", "noise_clip": "clip"}
        parts = [f"{short}={getattr(self, key):g}" for key, short in names.items()
                 if getattr(self, key) != getattr(nominal, key)]
        return "_".join(parts) or "nominal"


class DubinsSystemConfig(Section):
    """The Dubins car (paper Sec. V-A (i)); one true system per ``betas`` entry (the paper's
    slowdown), then one per ``true_systems`` entry (mismatches of other kinds).

    Defaults: unit speed, ``dt = 0.1`` s and ``|u| <= 1`` rad/s. A 25-unit workspace is
    crossed in a few hundred steps, the turning radius (1 unit) is small next to the
    obstacles (radius 1-3), and the RRT holding controls 1-20 steps solves most sampled
    problems within the paper's 2,000 iterations. A noisy true system executes each
    calibration plan ``noise_draws_per_plan`` times (Rem. stochastic-dynamics).
    """

    name: ClassVar[str] = "dubins"
    dt: PositiveFloat = 0.1
    speed: PositiveFloat = 1.0
    max_turn_rate: PositiveFloat = 1.0
    betas: list[Fraction] = Field(default_factory=list)
    true_systems: list[DubinsMismatchConfig] = Field(default_factory=list)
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
    **{f.name: (get_type_hints(QuadrotorParams, include_extras=True)[f.name], f.default)
       for f in fields(QuadrotorParams) if f.name != "stochastic"},
)


class QuadrotorSystemConfig(QuadrotorDynamicsConfig):
    """The planar quadrotor case study (paper Sec. V-A (ii)): one stochastic true system.

    ``nominal_model`` is the planners' model: a checkpoint path written by
    ``cct-drake train-nominal`` (relative paths are taken from the working directory), the
    checkpoint shipped in ``cct_drake/data`` when omitted, or ``analytic`` for the noiseless
    equations themselves. Each calibration plan is executed ``noise_draws_per_plan`` times on
    the true system (Rem. stochastic-dynamics).
    """

    name: ClassVar[str] = "quadrotor"
    nominal_model: str | None = None
    noise_draws_per_plan: PositiveInt = 1


SystemConfig = registered(SYSTEMS)
"""A system section: the class registered under its ``name``."""
