"""Simulators plugged in by import path as true systems (``name: python`` entries).

A config names one as ``true_systems: [{name: python, entry: "my_pkg.sim:make", options:
{...}}]`` (:class:`~cct_drake.config.PythonTrueSystemConfig`); ``make(**options)`` returns a
:class:`~cct_drake.dynamics.TrueSystem`. :class:`PluginDynamics` stands where the workflows
expect a true system's dynamics (``rollout``, state bounds, ``identity``), so ``calibrate``,
``experiment``, ``compare`` and ``solve`` execute plans on it as on the package's own systems,
each execution with its own seeded ``rng``. The identity is ``{name: python, entry,
options}``: a calibration file made on it names the simulator it was measured on, and
``solve --calibration`` rebuilds that simulator from it.
"""

from __future__ import annotations

import importlib

import numpy as np

from cct_drake.config import PythonTrueSystemConfig
from cct_drake.workflows.systems import TrueSystem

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
    specs = [s for s in getattr(system, "true_systems", [])
             if isinstance(s, PythonTrueSystemConfig)]
    if not specs:
        return []
    from cct_drake.workflows.build import nominal_model

    nominal = nominal_model(system)
    return [_labelled(spec.label or spec.default_label(),
                      PluginDynamics(spec.entry, spec.options, nominal),
                      system.noise_draws_per_plan) for spec in specs]


def _labelled(label: str, dynamics: PluginDynamics, draws: int) -> TrueSystem:
    return TrueSystem(label, None, dynamics, draws if dynamics.stochastic else 1)


def from_identity(label: str, identity: dict, nominal, draws: int) -> TrueSystem:
    """The plugged-in true system a calibration's identity names (``solve --calibration``)."""
    return _labelled(label, PluginDynamics(identity["entry"], identity.get("options", {}),
                                           nominal), draws)
