"""The Dubins case study as a system (paper Sec. V-A (i)): its section, nominal model and true
systems, registered as the system ``dubins``.

The section *is* the car's parameters (:class:`~cct_drake.dynamics.dubins.DubinsCar`: ``dt``,
``speed``, ``max_turn_rate``) with the section's own keys, and a ``true_systems`` entry *is* a
mismatch's (:class:`~cct_drake.dynamics.dubins.DubinsMismatch`) with a label, as a planner
section is the planner's options; the nominal model is the car without mismatch.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import ClassVar

from cct_drake.bounds import Fraction, PositiveInt
from cct_drake.dynamics.dubins import (
    Dubins,
    DubinsCar,
    DubinsMismatch,
    DubinsParams,
    default_noise_clip,
)
from cct_drake.dynamics.true_system import (
    Label,
    TrueSystem,
    check_unique_labels,
    label_of,
    or_plugged_in,
    own_true_systems,
)
from cct_drake.registry import SYSTEMS, SystemKind

MISMATCHES = tuple(f.name for f in fields(DubinsMismatch))
"""The parameters of :class:`~cct_drake.dynamics.DubinsParams` a true car may change."""

_SHORT = {"beta": "beta", "turn_gain": "gain", "heading_drift": "drift", "noise_std": "noise",
          "noise_clip": "clip"}
"""Each mismatch's name in a default label (``gain=0.8``)."""


@dataclass(frozen=True)
class DubinsMismatchConfig(DubinsMismatch):
    """One true Dubins car with a mismatch of any kind: a
    :class:`~cct_drake.dynamics.dubins.DubinsMismatch` (nominal by default) and ``label``,
    which names its rows in the result tables (default: its non-nominal parameters, e.g.
    ``gain=0.8``). ``noise_clip`` defaults to three ``noise_std``
    (:func:`~cct_drake.dynamics.dubins.default_noise_clip`).
    """

    label: Label | None = None

    def default_label(self) -> str:
        """``gain=0.8_noise=0.05``: every field off the nominal car's, the clip only where it
        is not the default three ``noise_std``."""
        nominal = DubinsMismatch(noise_clip=default_noise_clip(self.noise_std))
        parts = [f"{_SHORT[key]}={getattr(self, key):g}" for key in MISMATCHES
                 if getattr(self, key) != getattr(nominal, key)]
        return "_".join(parts) or "nominal"


@dataclass(frozen=True)
class DubinsSystemConfig(DubinsCar):
    """The Dubins car (paper Sec. V-A (i)); one true system per ``betas`` entry (the paper's
    slowdown), then one per ``true_systems`` entry (mismatches of other kinds). ``dt``,
    ``speed`` and ``max_turn_rate`` are :class:`~cct_drake.dynamics.dubins.DubinsCar`'s.

    Defaults: unit speed, ``dt = 0.1`` s and ``|u| <= 1`` rad/s. A 25-unit workspace is
    crossed in a few hundred steps, the turning radius (1 unit) is small next to the
    obstacles (radius 1-3), and the RRT holding controls 1-20 steps solves most sampled
    problems within the paper's 2,000 iterations. A noisy true system executes each
    calibration plan ``noise_draws_per_plan`` times (Rem. stochastic-dynamics).
    """

    name: ClassVar[str] = "dubins"
    betas: list[Fraction] = field(default_factory=list)
    true_systems: list[or_plugged_in(DubinsMismatchConfig)] = field(default_factory=list)
    noise_draws_per_plan: PositiveInt = 1

    def __post_init__(self):
        super().__post_init__()
        if not self.betas and not self.true_systems:
            raise ValueError("betas: give at least one true system (betas or true_systems)")
        check_unique_labels([f"beta={b:g}" for b in self.betas]
                            + [label_of(t) for t in self.true_systems])

    def car(self, **mismatch) -> Dubins:
        """The section's car with the given :data:`MISMATCHES` (none: the nominal model)."""
        own = {f.name: getattr(self, f.name) for f in fields(DubinsCar)}
        return Dubins(DubinsParams(**own, **mismatch))


def dubins_true_systems(system: DubinsSystemConfig) -> list[TrueSystem]:
    """One slowed car per ``betas`` entry, then one per ``true_systems`` entry of its own."""
    slowed = [TrueSystem(f"beta={beta:g}", system.car(beta=beta)) for beta in system.betas]
    others = []
    for spec in own_true_systems(system):
        car = system.car(**{key: getattr(spec, key) for key in MISMATCHES})
        others.append(TrueSystem(label_of(spec), car,
                                 system.noise_draws_per_plan if car.stochastic else 1))
    return slowed + others


def dubins_from_identity(params: dict) -> Dubins:
    """The true car of a calibration's identity (its :class:`DubinsParams`)."""
    return Dubins(DubinsParams(**params))


SYSTEMS.register(SystemKind(DubinsSystemConfig, DubinsSystemConfig.car, dubins_true_systems,
                            dubins_from_identity))
