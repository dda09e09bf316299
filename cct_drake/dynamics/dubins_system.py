"""The Dubins case study as a system (paper Sec. V-A (i)): its section, nominal model and true
systems, registered as the system ``dubins``.

The section's car parameters (``dt``, ``speed``, ``max_turn_rate``) and a true car's
mismatches (:data:`MISMATCHES`) are :class:`~cct_drake.dynamics.DubinsParams`' fields, read
from it with their types, bounds and defaults; the nominal model is the car without mismatch.
"""

from __future__ import annotations

from typing import ClassVar

from pydantic import Field, create_model, model_validator

from cct_drake.bounds import Fraction, PositiveInt
from cct_drake.dynamics.dubins import Dubins, DubinsParams, default_noise_clip
from cct_drake.dynamics.true_system import TrueSystem, or_plugged_in, own_true_systems
from cct_drake.registry import SYSTEMS, SystemKind
from cct_drake.sections import Section, params_fields

MISMATCHES = ("beta", "turn_gain", "heading_drift", "noise_std", "noise_clip")
"""The parameters of :class:`~cct_drake.dynamics.DubinsParams` a true car may change."""

CAR = ("dt", "speed", "max_turn_rate")
"""The parameters of :class:`~cct_drake.dynamics.DubinsParams` the nominal car and its true
cars share: the section's."""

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


_DubinsCar = create_model("_DubinsCar", __base__=Section, **params_fields(DubinsParams, CAR))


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

    def car(self, **mismatch) -> Dubins:
        """The section's car with the given :data:`MISMATCHES` (none: the nominal model)."""
        return Dubins(DubinsParams(**{key: getattr(self, key) for key in CAR}, **mismatch))


def dubins_true_systems(system: DubinsSystemConfig) -> list[TrueSystem]:
    """One slowed car per ``betas`` entry, then one per ``true_systems`` entry of its own."""
    slowed = [TrueSystem(f"beta={beta:g}", system.car(beta=beta)) for beta in system.betas]
    others = []
    for spec in own_true_systems(system):
        car = system.car(**{key: getattr(spec, key) for key in MISMATCHES})
        others.append(TrueSystem(spec.label or spec.default_label(), car,
                                 system.noise_draws_per_plan if car.stochastic else 1))
    return slowed + others


def dubins_from_identity(params: dict) -> Dubins:
    """The true car of a calibration's identity (its :class:`DubinsParams`)."""
    return Dubins(DubinsParams(**params))


SYSTEMS.register(SystemKind(DubinsSystemConfig, DubinsSystemConfig.car, dubins_true_systems,
                            dubins_from_identity))
