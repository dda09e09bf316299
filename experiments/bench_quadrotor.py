"""Quadrotor RRT solve times with the learned and the analytic nominal model (and trajopt).

Plans on the first ``--problems`` test problems of a quadrotor config (untightened) with the
config's RRT, once on the config's nominal model (the shipped MLP by default) and once on the
noiseless analytic equations, then with ``rrt+trajopt`` (default trajopt options, seeded by
that RRT) on the config's model; prints solve rate, median / p90 planning time and median
iterations::

    python experiments/bench_quadrotor.py experiments/configs/quadrotor.yaml --problems 30

Wall times are the planner's own ``planning_time_s`` (the kernel is compiled beforehand); the
process CPU time of the same calls is printed too, being less sensitive to a loaded machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from cct_drake.config import RRTTrajoptConfig, load_config
from cct_drake.workflows import build
from cct_drake.workflows.batch.seeds import task_rng


def bench(config, nominal_model: str | None, n_problems: int, planner_config=None) -> dict:
    system = dataclasses.replace(config.system, nominal_model=nominal_model)
    dynamics = build.nominal_model(system)
    planner = build.make_planner(planner_config or config.planner, dynamics)
    times, cpu, iterations, found = [], [], [], []
    for i in range(n_problems):
        problem = build.sample_problem(config, "test", i)
        start = time.process_time()
        result = planner.plan(problem, task_rng(config.seed, "test", i, "baseline"))
        cpu.append(time.process_time() - start)
        times.append(result.planning_time_s)
        iterations.append(result.iterations)
        found.append(result.found)
    return {
        "model": f"{type(dynamics).__name__} {planner.name}",
        "solved": f"{sum(found)}/{n_problems}",
        "median_s": np.median(times),
        "p90_s": np.percentile(times, 90),
        "median_cpu_s": np.median(cpu),
        "median_iterations": int(np.median(iterations)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", help="quadrotor experiment config (YAML)")
    parser.add_argument("--problems", type=int, default=30, help="test problems to plan on")
    args = parser.parse_args()
    config = load_config(args.config)
    if config.system.name != "quadrotor":
        parser.error(f"{args.config} is not a quadrotor config")
    print(f"{args.config}: N = {config.planner.max_iterations}, H = {config.problems.horizon}")
    print(f"{'model, planner':<28}{'solved':>8}{'median s':>10}{'p90 s':>8}{'median cpu s':>14}"
          f"{'median its':>12}")
    # The config's RRT on both models, then rrt+trajopt (default options) seeded by it.
    rrt_trajopt = RRTTrajoptConfig(rrt=config.planner) if config.planner.name == "rrt" else None
    runs = [(config.system.nominal_model, None), ("analytic", None)]
    if rrt_trajopt is not None:
        runs.append((config.system.nominal_model, rrt_trajopt))
    for nominal_model, planner_config in runs:
        row = bench(config, nominal_model, args.problems, planner_config)
        print(f"{row['model']:<28}{row['solved']:>8}{row['median_s']:>10.3f}{row['p90_s']:>8.3f}"
              f"{row['median_cpu_s']:>14.3f}{row['median_iterations']:>12}")


if __name__ == "__main__":
    main()
