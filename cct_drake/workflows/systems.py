"""The true systems of a case study: what the plans are executed on, and how each is named.

A true system is identified by its :class:`SystemId` (its label, ``beta=0.05`` or
``gain=0.8``), never by its ``beta``: two systems may share a ``beta`` (a slowed car and one
with a turn gain error), and the quadrotor has none. ``beta`` stays a field of the system and
:func:`select_by_beta` is the command line's convenience (``--beta``) that finds one by it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cct_drake.config import SystemConfig
from cct_drake.dynamics import Dynamics


@dataclass(frozen=True, order=True)
class SystemId:
    """The identity of a true system within a config: its label (``beta=0.05``).

    Labels are what result tables (``true_system``), calibration files and file names carry,
    so the id compares and hashes as its label does.
    """

    label: str

    def __str__(self) -> str:
        return self.label


@dataclass(frozen=True, eq=False)
class TrueSystem:
    """One true system of a case study, with the label its results carry.

    ``beta`` is the Dubins slow-down factor (None for a system without one); it describes the
    system but does not identify it (see :attr:`id`). ``draws`` is how many times calibration
    executes each plan on it (more than one only for stochastic systems).
    """

    label: str
    beta: float | None
    dynamics: Dynamics
    draws: int = 1

    @property
    def id(self) -> SystemId:
        """The system's identity (its label)."""
        return SystemId(self.label)


def true_systems(system: SystemConfig) -> list[TrueSystem]:
    """The true systems ``f`` the plans are executed on, by the system's registered kind
    (:data:`cct_drake.registry.SYSTEMS`), then the simulators plugged in by import path
    (:mod:`cct_drake.workflows.plugin_systems`)."""
    from cct_drake.registry import SYSTEMS
    from cct_drake.workflows.plugin_systems import plugin_true_systems

    return SYSTEMS.get(system.name).true_systems(system) + plugin_true_systems(system)


def system_by_id(systems: list[TrueSystem], system_id: SystemId | str) -> TrueSystem:
    """The system of ``systems`` with the given id (or label); error naming the known ones."""
    label = str(system_id)
    for system in systems:
        if system.label == label:
            return system
    raise ValueError(f"true system {label!r} is not one of {[s.label for s in systems]}")


def select_by_beta(systems: list[TrueSystem], beta: float | None) -> TrueSystem:
    """The first system whose ``beta`` is ``beta`` (the first system when ``beta`` is None).

    This is ``--beta``'s convenience: a config's systems are identified by their ids, and a
    ``beta`` shared by two of them selects the first.
    """
    if beta is None:
        return systems[0]
    for system in systems:
        if system.beta is not None and np.isclose(system.beta, beta):
            return system
    raise ValueError(beta_unknown(beta, [(s.label, s.beta) for s in systems], "the config's"))


def beta_unknown(beta: float, systems: list[tuple[str, float | None]], whose: str) -> str:
    """Why ``--beta beta`` selects none of ``systems`` (their labels and betas; ``whose``:
    "the config's", "the file's"), and how to choose by label instead: a quadrotor's systems
    have no beta."""
    labels = ", ".join(label for label, _ in systems)
    known = [b for _, b in systems if b is not None]
    if not known:
        return (f"--beta {beta:g}: {whose} true systems have no beta; they are named by "
                f"label ({labels}): choose one with --true-system LABEL")
    return (f"--beta {beta:g} is not one of {whose} betas {known} (true systems by label: "
            f"{labels}; --true-system LABEL chooses any)")
