"""True systems: what executes a plan, and a true system of a case study with its label.

A :class:`Simulator` is whatever a plan's controls are executed on to see what the robot
really does: the package's own simulated mismatches (every :class:`~cct_drake.dynamics.Dynamics`
implements it, by its rollout), a simulator of the user's own plugged in by import path
(``true_systems: [{name: python, entry: "my_pkg.sim:make", options: {...}}]``,
:class:`PythonTrueSystemConfig`, :func:`cct_drake.workflows.systems.plugin_true_systems`), or
a robot, whose executions are recorded instead (:mod:`cct_drake.workflows.recorded`).

A :class:`TrueSystem` is one true system of a case study: its label (``beta=0.05``,
``gain=0.8``; what result tables, calibration files and file names carry), its dynamics with
their own options, and how many times calibration executes each plan on it. A system's
registered kind builds its true systems from its section (:data:`cct_drake.registry.SYSTEMS`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, Literal, Protocol, runtime_checkable

import numpy as np
from pydantic import Discriminator, Field, Tag

from cct_drake.sections import Section, booleans_refused


@runtime_checkable
class Simulator(Protocol):
    """Executes control sequences.

    A simulator that draws noise sets ``stochastic = True`` (each calibration plan is then
    executed ``noise_draws_per_plan`` times, each with its own ``rng``); one without the
    attribute is taken as deterministic.
    """

    def execute(self, controls: np.ndarray, x_init: np.ndarray,
                rng: np.random.Generator) -> np.ndarray:
        """The states ``x_0 .. x_T`` ``(T + 1, n)`` reached from ``x_init`` under ``controls``
        ``(T, m)``, drawing any randomness from ``rng`` (so that runs are reproducible)."""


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
    """One true system of a case study: its label and its dynamics, with their own options.

    ``draws`` is how many times calibration executes each plan on it (more than one only for
    stochastic systems). It is identified by its label (:attr:`id`), never by an option.
    """

    label: str
    dynamics: Any
    draws: int = 1

    @property
    def id(self) -> SystemId:
        """The system's identity (its label)."""
        return SystemId(self.label)

    @property
    def beta(self) -> float | None:
        """The Dubins slowdown among the dynamics' own parameters (the result tables' ``beta``
        column, ``--beta``), None for a system without one."""
        return getattr(getattr(self.dynamics, "params", None), "beta", None)


Label = Annotated[str, Field(min_length=1)]
"""A true system's label as a config gives it: it names the system's rows, so it is not empty."""


def label_of(entry) -> str:
    """The label of a ``true_systems`` entry: its own, else its ``default_label()``."""
    return entry.label or entry.default_label()


def check_unique_labels(labels: list[str]) -> None:
    """Raise ``ValueError`` (one line) unless the true systems' ``labels`` are all different."""
    if len(set(labels)) != len(labels):
        raise ValueError(f"true_systems: labels must be unique, got {labels}")


class PythonTrueSystemConfig(Section):
    """A simulator of the user's own, as a true system of any case study.

    ``entry`` is ``"module:function"``; ``function(**options)`` returns a :class:`Simulator`
    (an object with ``execute(controls, x_init, rng) -> states``). ``label`` names its rows
    (default: ``python=`` and the entry). The calibration's identity records the entry and the
    options, so a file certifies only plans of that simulator.
    """

    name: Literal["python"]
    entry: str = Field(pattern=r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")
    options: dict[str, Any] = Field(default_factory=dict)
    label: Label | None = None

    def default_label(self) -> str:
        return f"python={self.entry}"


def _kind(entry) -> str:
    name = entry.get("name") if isinstance(entry, dict) else getattr(entry, "name", None)
    return "python" if name == "python" else "own"


def or_plugged_in(own: type):
    """The type of a ``true_systems`` entry: ``own`` (a system's own kind of true system), or
    a plugged-in one when the entry says ``name: python`` (so that a bad entry's error is
    about the kind it means)."""
    return Annotated[Annotated[booleans_refused(own), Tag("own")]
                     | Annotated[PythonTrueSystemConfig, Tag("python")], Discriminator(_kind)]


def own_true_systems(system) -> list:
    """The entries of a system section's ``true_systems`` that are its own kind (not plugged
    in by import path, which :func:`cct_drake.workflows.systems.plugin_true_systems` builds)."""
    return [spec for spec in getattr(system, "true_systems", None) or ()
            if not isinstance(spec, PythonTrueSystemConfig)]
