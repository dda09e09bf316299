"""The RRT's time-aware metric (``planner.time_weight``) on a config's untightened problems.

For each weight, the config's RRT plans the first ``--problems`` test problems (seed = problem
index) and this prints how many it solved, the median plan duration and the total planning
time; then the cost of one compiled step of the nominal model (``--nominal-model`` replaces the
config's, e.g. a checkpoint of another width)::

    python experiments/time_weight.py experiments/configs/quadrotor.yaml --weights 0 8 32
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numba as nb
import numpy as np

from cct_drake.config import load_config
from cct_drake.workflows import build


@nb.njit
def _step_many(step, x, u, params, out, n):
    for _ in range(n):
        step(x, u, params, out)
        x[-1] += 1e-9  # a fresh input each call (kept tiny: the state stays typical)


def step_cost_us(nominal, n: int = 1_000_000) -> float:
    """Mean wall time of one compiled step from a hovering state, in microseconds."""
    compiled = nominal.compiled_step()
    x, out = np.zeros(nominal.state_dim), np.empty(nominal.state_dim)
    u = 0.5 * (nominal.control_lower + nominal.control_upper)
    _step_many(compiled.function, x.copy(), u, compiled.params, out, 10)  # compile
    start = time.perf_counter()
    _step_many(compiled.function, x.copy(), u, compiled.params, out, n)
    return (time.perf_counter() - start) / n * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path)
    parser.add_argument("--weights", type=float, nargs="+", default=[0.0, 8.0])
    parser.add_argument("--problems", type=int, default=20)
    parser.add_argument("--nominal-model", help="checkpoint replacing the config's")
    args = parser.parse_args()
    config = load_config(args.config)
    if args.nominal_model:
        config = config.updated({"system": {"nominal_model": args.nominal_model}})
    nominal = build.nominal_model(config.system)
    problems = [build.sample_problem(config, "test", i) for i in range(args.problems)]
    for weight in args.weights:
        planner = build.make_planner(
            config.updated({"planner": {"time_weight": weight}}).planner, nominal)
        results = [planner.plan(p, np.random.default_rng(i)) for i, p in enumerate(problems)]
        lengths = [len(r.controls) * nominal.dt for r in results if r.found]
        total = sum(r.planning_time_s for r in results)
        median = f"{np.median(lengths):.2f} s" if lengths else "n/a"
        print(f"time_weight {weight:g}: solved {len(lengths)}/{len(problems)}, median plan "
              f"{median}, planning time {total:.1f} s")
    print(f"one compiled step of {nominal.name}: {step_cost_us(nominal):.2f} us")


if __name__ == "__main__":
    main()
