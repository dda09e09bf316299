"""Where one RRT call's time goes on the polygon map of ``bench_maps.py``.

    OPENBLAS_NUM_THREADS=1 python experiments/profile_rrt_call.py     # docs/maps.md's split
    python experiments/profile_rrt_call.py --problems 20 --repeat 1

A planner call (:meth:`~cct_drake.planners.rrt.RRTPlanner.plan`, as ``bench_maps.py`` times
it) is the tightening of the problem, the start and goal checks
(:meth:`~cct_drake.planners.base.Planner.infeasible`), the compiled search
(:meth:`~cct_drake.planners.rrt.RRTPlanner.search`, with the generator ``plan`` gets) and the
verification of the plan by the nominal rollout
(:meth:`~cct_drake.planners.base.Planner.verified`). This times each part alone on the same
start/goal pairs, tightened by ``--margin``, and prints their medians over the problems the
RRT solves, with the whole call's and the median iterations to a solution (the tree size that
``bench_nearest.py`` replays). Times are the calling thread's CPU seconds, each the least over
``--repeat`` passes over all the problems (as in ``bench_maps.py``).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from bench_maps import circle_world_like, polygon_world, problem_pairs

from cct_drake.config import parse_config
from cct_drake.dynamics import Dubins
from cct_drake.workflows import build


def cpu_seconds(call) -> float:
    """CPU seconds of one ``call()`` in the calling thread."""
    start = time.thread_time()
    call()
    return time.thread_time() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=100)
    parser.add_argument("--margin", type=float, default=0.5)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    if args.problems < 1 or args.repeat < 1:
        parser.error("--problems and --repeat must be at least 1")
    car = Dubins()
    polygons = polygon_world()
    pairs = problem_pairs([polygons, circle_world_like(polygons)], args.problems, car)
    config = parse_config({"system": {"name": "dubins", "betas": [0.05]}})
    rrt = build.make_planner(config.planner_named("rrt"), car)
    rrt.warm_up()
    solved, iterations = [], []
    for i, (problem, _) in enumerate(pairs):
        tightened = problem.tightened(args.margin)
        result = rrt.plan(tightened, np.random.default_rng(i))
        if not result.found:
            continue
        calls = {
            "tightening": lambda p=problem: p.tightened(args.margin),
            "start and goal checks": lambda t=tightened: rrt.infeasible(t, 0.0),
            "search": lambda t=tightened, k=i: rrt.search(t, np.random.default_rng(k)),
            "verification": lambda t=tightened, r=result: rrt.verified(t, r.controls),
            "whole call": lambda p=problem, k=i: rrt.plan(p.tightened(args.margin),
                                                            np.random.default_rng(k)),
        }
        solved.append(calls)
        iterations.append(result.iterations)
    # each part's least over whole passes (a call repeated at once would find warm caches)
    least = np.min([[[cpu_seconds(call) for call in calls.values()] for calls in solved]
                    for _ in range(args.repeat)], axis=0)
    print(f"{len(iterations)} of {len(pairs)} problems solved; median iterations "
          f"{np.median(iterations):.0f}; CPU per part, median over the solved (least of "
          f"{args.repeat} passes):")
    for name, values in zip(solved[0], least.T, strict=True):
        print(f"  {name:<22} {1e3 * np.median(values):.3f} ms")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
