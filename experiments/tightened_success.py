"""Which planner change raises success on tightened problems that have a plan at all.

The paper's ball condition includes the start, so a tightened problem whose start lies within
q of an obstacle or the workspace's edge (or whose goal is contracted away) has no plan; this
script takes the others — the test problems of CONFIG tightened by the calibration in CAL at
level 1 - ALPHA that are feasible at the start and goal — and reports how many the config's
planner solves, as configured and with a larger goal bias or a 4x iteration budget::

    python experiments/tightened_success.py experiments/configs/quadrotor.yaml \\
        runs/quadrotor/calibration_quadrotor_full-state.json --alpha 0.1 --problems 60
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from cct_drake.config import load_config
from cct_drake.conformal import load_calibrations
from cct_drake.workflows import build


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path)
    parser.add_argument("calibration", type=Path, help="a calibration file of one true system")
    parser.add_argument("--alpha", type=float, default=0.1)
    parser.add_argument("--problems", type=int, default=60)
    args = parser.parse_args()
    config = load_config(args.config)
    nominal = build.nominal_model(config.system)
    (calibration,) = load_calibrations(args.calibration)
    tightened = [calibration.tighten(build.sample_problem(config, "test", i), alpha=args.alpha)
                 for i in range(args.problems)]
    feasible = [p for p in tightened if p.infeasibility_reason() is None]
    print(f"q = {calibration.q(args.alpha):.2f}: {len(feasible)} of {args.problems} tightened "
          "problems feasible at the start and goal")
    budget = getattr(config.planner, "max_iterations", None)
    variants = [{}, {"goal_bias": 0.2}] + ([{"max_iterations": 4 * budget}] if budget else [])
    for change in variants:
        planner = build.make_planner(config.updated({"planner": change}).planner, nominal)
        start = time.perf_counter()
        found = sum(planner.plan(p, np.random.default_rng(i)).found
                    for i, p in enumerate(feasible))
        print(f"{change or 'as configured'}: {found}/{len(feasible)} solved in "
              f"{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
