"""A simulator plugged in by import path in tests (``entry: "tests.sim_plugin:make"``): the
package's own Dubins car, which implements the ``TrueSystem`` interface by its rollout, and
one that returns states of the wrong shape."""

import numpy as np

from cct_drake.dynamics import Dubins, DubinsParams


def make(**params):
    """A Dubins car with ``params`` (``beta``, ``turn_gain``, ``noise_std``, ...)."""
    return Dubins(DubinsParams(**params))


class _Short:
    def execute(self, controls, x_init, rng):
        return np.tile(x_init, (len(controls), 1))  # one state short


def short():
    return _Short()
