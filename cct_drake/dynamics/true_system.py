"""The interface of a true system: what executes a plan (``execute(controls, x_init, rng)``).

A true system is whatever a plan's controls are executed on to see what the robot really
does: the package's own simulated mismatches (every :class:`~cct_drake.dynamics.Dynamics`
implements it, by its rollout), a simulator of the user's own plugged in by import path
(``true_systems: [{name: python, entry: "my_pkg.sim:make", options: {...}}]``,
:func:`cct_drake.workflows.systems.plugin_true_systems`), or a robot, whose executions
are recorded instead (:mod:`cct_drake.workflows.recorded`).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class TrueSystem(Protocol):
    """Executes control sequences.

    A simulator that draws noise sets ``stochastic = True`` (each calibration plan is then
    executed ``noise_draws_per_plan`` times, each with its own ``rng``); one without the
    attribute is taken as deterministic.
    """

    def execute(self, controls: np.ndarray, x_init: np.ndarray,
                rng: np.random.Generator) -> np.ndarray:
        """The states ``x_0 .. x_T`` ``(T + 1, n)`` reached from ``x_init`` under ``controls``
        ``(T, m)``, drawing any randomness from ``rng`` (so that runs are reproducible)."""
