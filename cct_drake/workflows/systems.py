"""The true systems of a case study: what the plans are executed on, and how each is named.

A true system (:class:`~cct_drake.dynamics.true_system.TrueSystem`: its label and its
dynamics with their own options) is identified by its
:class:`~cct_drake.dynamics.true_system.SystemId` (its label, ``beta=0.05`` or ``gain=0.8``),
never by its ``beta``: two systems may share a ``beta`` (a slowed car and one with a turn gain
error), and the quadrotor has none. ``beta`` is the Dubins car's parameter, and
:func:`select_by_beta` is the command line's convenience (``--beta``) that finds one by it.

A simulator of the user's is plugged in by import path as a true system: a config names one
as ``true_systems: [{name: python, entry: "my_pkg.sim:make", options: {...}}]``
(:class:`~cct_drake.config.PythonTrueSystemConfig`); ``make(**options)`` returns a
:class:`~cct_drake.dynamics.true_system.Simulator`. :class:`PluginDynamics` stands where the
workflows expect a true system's dynamics (``rollout``, state bounds, ``identity``), so
``calibrate``, ``experiment``, ``compare`` and ``solve`` execute plans on it as on the
package's own systems,
each execution with its own seeded ``rng``. The identity is ``{name: python, entry,
options}``: a calibration file made on it names the simulator it was measured on, and
``solve --calibration`` rebuilds that simulator from it.
"""

from __future__ import annotations

import importlib

import numpy as np

from cct_drake.config import SystemConfig
from cct_drake.dynamics.true_system import (
    PythonTrueSystemConfig,
    SystemId,
    TrueSystem,
    label_of,
)


def true_systems(system: SystemConfig) -> list[TrueSystem]:
    """The true systems ``f`` the plans are executed on, by the system's registered kind
    (:data:`cct_drake.registry.SYSTEMS`), then the simulators plugged in by import path
    (:func:`plugin_true_systems`)."""
    from cct_drake.registry import SYSTEMS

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


PYTHON = "python"


def load_simulator(entry: str, options: dict):
    """``function(**options)`` of ``entry`` (``"module:function"``); one-line errors."""
    module_name, _, function_name = entry.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise ValueError(f"true system {entry!r}: cannot import {module_name} ({err})") from None
    make = getattr(module, function_name, None)
    if not callable(make):
        raise ValueError(f"true system {entry!r}: {module_name} has no function "
                         f"{function_name}")
    try:
        simulator = make(**options)
    except TypeError as err:
        raise ValueError(f"true system {entry!r}: its options do not fit ({err})") from None
    if not callable(getattr(simulator, "execute", None)):
        raise ValueError(f"true system {entry!r}: {function_name}() returned an object "
                         "without execute(controls, x_init, rng)")
    return simulator


class PluginDynamics:
    """A plugged-in simulator as a true system's dynamics, with the nominal model's state
    bounds (for ``evaluation.task_within_state_bounds``) and dimensions."""

    name = PYTHON

    def __init__(self, entry: str, options: dict, nominal):
        self.entry, self.options = entry, dict(options)
        self.simulator = load_simulator(entry, self.options)
        self.stochastic = bool(getattr(self.simulator, "stochastic", False))
        self.nominal = nominal
        self.dt = nominal.dt

    def rollout(self, x0, controls, rng: np.random.Generator | None = None) -> np.ndarray:
        """The simulator's execution, checked: ``(T + 1, n)`` finite states from ``x0``."""
        controls = np.asarray(controls, dtype=float)
        states = np.asarray(self.simulator.execute(controls, np.asarray(x0, dtype=float), rng),
                            dtype=float)
        want = (len(controls) + 1, self.nominal.state_dim)
        if states.shape != want or not np.all(np.isfinite(states)):
            raise ValueError(f"true system {self.entry!r}: execute returned states of shape "
                             f"{states.shape} (finite {want} expected)")
        return states

    def states_within_bounds(self, states, tol: float = 0.0) -> bool:
        return self.nominal.states_within_bounds(states, tol)

    def identity(self) -> dict:
        return {"name": PYTHON, "entry": self.entry, "options": self.options}

    def describe(self) -> dict:
        return self.identity()


def plugin_true_systems(system) -> list[TrueSystem]:
    """The ``name: python`` entries of a system section's ``true_systems``, built."""
    specs = [s for s in getattr(system, "true_systems", None) or ()
             if isinstance(s, PythonTrueSystemConfig)]
    if not specs:
        return []
    from cct_drake.registry import SYSTEMS

    nominal = SYSTEMS.get(system.name).build(system)  # the nominal model
    return [_labelled(label_of(spec),
                      PluginDynamics(spec.entry, spec.options, nominal),
                      system.noise_draws_per_plan) for spec in specs]


def _labelled(label: str, dynamics: PluginDynamics, draws: int) -> TrueSystem:
    return TrueSystem(label, dynamics, draws if dynamics.stochastic else 1)


def from_identity(label: str, identity: dict, nominal, draws: int) -> TrueSystem:
    """The plugged-in true system a calibration's identity names (``solve --calibration``)."""
    return _labelled(label, PluginDynamics(identity["entry"], identity.get("options", {}),
                                           nominal), draws)
