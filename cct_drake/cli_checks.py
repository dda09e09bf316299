"""Checks the command line makes before any work, so that a run that cannot succeed (or
would overwrite an input) fails in one line at once, not after minutes of computing.

- :func:`check_certifiable`: a level so strict that no calibration of the config's size can
  give a finite radius (``--alpha 1e-30``).
"""

from __future__ import annotations

import math

from cct_drake.cli_errors import UsageError


def check_certifiable(config, alpha: float) -> None:
    """Refuse a level ``alpha`` at which the config's calibration size cannot give a finite
    radius (the quantile's rank exceeds every possible number of scores)."""
    from cct_drake.conformal.quantile import min_calibration_size

    n_max, delta = config.calibration.n_problems, config.calibration.pac_delta
    needed = min_calibration_size(alpha, delta)
    if needed > n_max:
        smallest = 1 / (n_max + 1) if delta is None else max(1 / (n_max + 1),
                                                             -math.expm1(math.log(delta) / n_max))
        step = 10.0 ** (math.floor(math.log10(smallest)) - 2)  # up to 3 significant digits
        smallest = math.ceil(smallest / step) * step
        raise UsageError(
            f"--alpha {alpha:g}: q would be infinite (nothing certifiable): the level needs at "
            f"least {needed:.3g} calibration scores and the config has {n_max} "
            f"(calibration.n_problems); choose --alpha of at least {smallest:.3g}")
