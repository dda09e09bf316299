"""Benchmark: rrt+trajopt planning time on sampled Dubins problems tightened by q.

Samples test problems of a config (default: ``experiments/configs/dubins.yaml``), tightens
each by ``q``, and runs ``rrt``, ``rrt+trajopt`` and ``trajopt`` (straight-line seed) on them,
printing success counts, fallbacks, solver solutions rejected by the rollout check, median /
p90 planning times over all problems (failures included, as the issue's figures) and the
median over the solved ones, and the mean control effort ``sum dt u^2`` of the
plans. The target of issue 3 is a median ``rrt+trajopt`` time <= 0.25 s (RRT included).
Timings depend on machine load.

Usage::

    python experiments/bench_trajopt.py --problems 30 --q 0.5 [--hold-steps 10]
        [--group 4] [--solver snopt] [--max-iterations 30] [--active-distance 3]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from cct_drake.config import load_config
from cct_drake.planners import (
    RRTOptions,
    RRTPlanner,
    SeededPlanner,
    TrajoptOptions,
    TrajoptPlanner,
)
from cct_drake.workflows import build
from cct_drake.workflows.batch.seeds import task_rng

DEFAULT_CONFIG = Path(__file__).parent / "configs" / "dubins.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    parser.add_argument("--problems", type=int, default=30)
    parser.add_argument("--q", type=float, default=0.5)
    parser.add_argument("--hold-steps", type=int, default=TrajoptOptions.hold_steps)
    parser.add_argument("--group", type=int, default=TrajoptOptions.segments_per_constraint)
    parser.add_argument("--solver", default=TrajoptOptions.solver)
    parser.add_argument("--max-iterations", type=int, default=TrajoptOptions.max_iterations)
    parser.add_argument("--active-distance", type=float,
                        default=TrajoptOptions.active_distance)
    parser.add_argument("--no-line", action="store_true", help="Skip the straight-line seed.")
    args = parser.parse_args()

    config = load_config(args.config)
    nominal = build.nominal_model(config.system)
    options = TrajoptOptions(solver=args.solver, hold_steps=args.hold_steps,
                             segments_per_constraint=args.group,
                             max_iterations=args.max_iterations,
                             active_distance=args.active_distance)
    rrt = RRTPlanner(nominal, RRTOptions(config.planner.max_iterations))
    trajopt = TrajoptPlanner(nominal, options)
    trajopt.warm_up()  # the solver's one-off start-up, outside the timings
    planners = {"rrt": rrt, "rrt+trajopt": SeededPlanner(rrt, trajopt)}
    if not args.no_line:
        planners["trajopt"] = trajopt
    problems = [build.sample_problem(config, "test", i).tightened(args.q)
                for i in range(args.problems)]
    print(f"{args.problems} problems, q={args.q}, {options}")
    print(f"{'planner':<12} {'solved':>7} {'fallback':>8} {'rejected':>8} {'median_s':>9} "
          f"{'p90_s':>7} {'median_solved_s':>15} {'effort':>7}")
    for name, planner in planners.items():
        times, solved_times, efforts, fallback, rejected = [], [], [], 0, 0
        for i, problem in enumerate(problems):
            result = planner.plan(problem, task_rng(config.seed, "test", i, "plan"))
            times.append(result.planning_time_s)
            fallback += bool(result.info.get("fell_back"))
            rejected += result.info.get("rejected_solutions", 0)
            if result.found:
                solved_times.append(result.planning_time_s)
                efforts.append(nominal.dt * np.sum(result.controls**2))
        t = np.array(times)
        # over the solved ones: NaN (printed "nan") when none was solved
        median_solved, effort = ((np.median(solved_times), np.mean(efforts)) if solved_times
                                 else (np.nan, np.nan))
        print(f"{name:<12} {len(solved_times):>4}/{len(t):<2} {fallback:>8} {rejected:>8} "
              f"{np.median(t):>9.3f} {np.quantile(t, 0.9):>7.3f} "
              f"{median_solved:>15.3f} {effort:>7.3f}")


if __name__ == "__main__":
    main()
