"""Speed on polygon maps: the RRT on polygons against circles and against OMPL, rrt+trajopt.

    OPENBLAS_NUM_THREADS=1 python experiments/bench_maps.py     # the figures of docs/maps.md
    python experiments/bench_maps.py --problems 20 --ompl-problems 5

(One BLAS thread: the timed calls run in one thread, whose CPU time is what is measured.)

The polygon world is 20 random star-shaped polygons of 3-8 vertices
(:func:`cct_drake.problems.random_polygon`, seed 0) in the paper's 25 x 25 workspace; the
circle world has 20 circles at the same centres whose radii are scaled so that its free
area equals the polygon world's (shapely areas, to 0.1 %). On each world the same
``--problems`` start/goal pairs (the paper's sampling: free start, goal disc of radius 5 at
least 15 away; pairs free in both worlds) are tightened by ``--margin`` and planned on with
the Dubins car:

* ``rrt``: median time to solution over the solved problems, on both worlds, calls
  alternating between them (target: the polygon world's within 2x of the circle world's);
* ``ompl-rrt`` on the polygon world (the first ``--ompl-problems`` problems), the same
  compiled validity checker (:func:`cct_drake.planners.ompl._free`, the RRT's clearance),
  budget, control durations and goal bias: its median time to solution over ours on the
  problems both solved (target >= 10x);
* ``rrt+trajopt``: median planning time on both worlds (target on polygons: <= 0.2 s).

Times are CPU seconds of the planner calls (:func:`one_call`), so that other jobs on a
shared machine change them little, and each is the least over ``--repeat`` passes over the
whole problem list with the same seeds (which plan alike): the timeit convention, since
interference only ever adds time. Whole passes, not a call repeated at once: a call run
again straight away finds its data in the caches, which favours short calls (ours) over
long ones (OMPL's).
Planners are warmed up (compiled, solver loaded) before timing. The script prints the load
average it saw.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import shapely

from cct_drake.config import parse_config
from cct_drake.dynamics import Dubins
from cct_drake.maps import World, free_area
from cct_drake.problems import Circle, PlanningProblem, Workspace, random_polygon
from cct_drake.workflows import build

WORKSPACE = Workspace(0.0, 0.0, 25.0, 25.0)


def polygon_world(seed: int = 0, n: int = 20) -> World:
    """20 random star-shaped polygons of up to 8 vertices, size 0.8-2.2."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array([2.0, 2.0]), np.array([23.0, 23.0])
    return World(WORKSPACE, tuple(random_polygon(rng, rng.uniform(lo, hi), (3, 8), (0.8, 2.2))
                                  for _ in range(n)))


def circle_world_like(world: World) -> World:
    """Circles at the polygons' vertex means, radii scaled until the free areas agree."""
    rings = [o.as_array() for o in world.obstacles]
    centres = [r.mean(axis=0) for r in rings]
    base = [np.sqrt(shapely.Polygon(r).area / np.pi) for r in rings]
    target = free_area(world)
    lo, hi = 0.2, 3.0
    for _ in range(60):
        scale = 0.5 * (lo + hi)
        trial = World(WORKSPACE, tuple(Circle(tuple(c), scale * b)
                                       for c, b in zip(centres, base, strict=True)))
        lo, hi = (scale, hi) if free_area(trial) > target else (lo, scale)
    return trial


def problem_pairs(worlds, n: int, car, seed: int = 1):
    """``n`` start/goal pairs with the paper's sampling, free in every world."""
    rng = np.random.default_rng(seed)
    pairs = []
    while len(pairs) < n:
        start, goal = rng.uniform(0, 25, size=(2, 2))
        if np.linalg.norm(goal - start) < 15:
            continue
        problems = [PlanningProblem(w.workspace, w.obstacles, car.initial_state(start, rng),
                                    Circle(tuple(goal), 5.0), 500) for w in worlds]
        if all(p.free_clearance(np.stack([start, goal]), steps=0).min() > 1.0
               for p in problems):
            pairs.append(problems)
    return pairs


def one_call(planner, problem, margin: float, seed: int) -> float:
    """CPU seconds of one planner call on ``problem`` tightened by ``margin`` (the calling
    thread's), NaN where it found nothing.

    CPU time rather than wall time: on a machine shared with other jobs the wall time of a
    call depends on when it ran, the CPU time much less. Every planner here (our RRT,
    OMPL's, SNOPT) runs in the calling thread; the call covers what ``planning_time_s``
    covers (search and the plan's verification) and the tightening.
    """
    start = time.thread_time()
    result = planner.plan(problem.tightened(margin), np.random.default_rng(seed))
    spent = time.thread_time() - start
    return spent if result.found else np.nan


def times(planner, problems, margin: float, seed: int = 0, repeat: int = 1):
    """:func:`one_call` of each problem ``(n,)``, the least over ``repeat`` passes over the
    whole list (problem ``i`` planned with seed ``seed + i`` in every pass, so alike)."""
    passes = [[one_call(planner, p, margin, seed + i) for i, p in enumerate(problems)]
              for _ in range(repeat)]
    return np.min(passes, axis=0)


def interleaved(planner, first, second, margin: float, repeat: int = 1):
    """:func:`times` of two problem lists, alternating calls so both see the same load."""
    passes = [[(one_call(planner, p, margin, i), one_call(planner, q, margin, i))
               for i, (p, q) in enumerate(zip(first, second, strict=True))]
              for _ in range(repeat)]
    least = np.min(passes, axis=0)
    return least[:, 0], least[:, 1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=60)
    # all 60 by default: OMPL's calls are ~15 ms each, and a 15-problem median swung
    # between 8.9x and 13.5x in two runs a minute apart
    parser.add_argument("--ompl-problems", type=int, default=60)
    parser.add_argument("--margin", type=float, default=0.5)
    parser.add_argument("--repeat", type=int, default=3,
                        help="calls per problem and planner, the least time kept")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    car = Dubins()
    polygons = polygon_world()
    circles = circle_world_like(polygons)
    print(f"free area: polygons {free_area(polygons):.2f}, circles {free_area(circles):.2f}; "
          f"polygon vertices {sum(len(o.vertices) for o in polygons.obstacles)} "
          f"(max {max(len(o.vertices) for o in polygons.obstacles)} per polygon); times: the "
          f"least of {args.repeat} calls per problem")
    pairs = problem_pairs([polygons, circles], args.problems, car)
    on_polygons, on_circles = [p[0] for p in pairs], [p[1] for p in pairs]
    cfg = parse_config({"system": {"name": "dubins", "betas": [0.05]}})

    def planner(name):
        return build.make_planner(cfg.planner_named(name), car)

    rrt = planner("rrt")
    t_poly, t_circ = interleaved(rrt, on_polygons, on_circles, args.margin, args.repeat)
    med_poly, med_circ = np.nanmedian(t_poly), np.nanmedian(t_circ)
    print(f"rrt: polygons median {1e3 * med_poly:.2f} ms (solved {np.mean(~np.isnan(t_poly)):.2f}),"
          f" circles {1e3 * med_circ:.2f} ms (solved {np.mean(~np.isnan(t_circ)):.2f}); "
          f"ratio {med_poly / med_circ:.2f} (target <= 2)")
    try:
        ompl = planner("ompl-rrt")
    except (ImportError, ValueError) as err:
        print(f"ompl-rrt: skipped ({err})")
    else:
        k = args.ompl_problems
        t_ompl = times(ompl, on_polygons[:k], args.margin, repeat=args.repeat)
        both = ~np.isnan(t_ompl) & ~np.isnan(t_poly[:k])
        print(f"ompl-rrt on polygons: median {1e3 * np.nanmedian(t_ompl):.1f} ms (solved "
              f"{np.mean(~np.isnan(t_ompl)):.2f} of {k}); over ours on the {int(both.sum())} "
              f"both solved: {np.median(t_ompl[both]) / np.median(t_poly[:k][both]):.1f}x "
              f"(target >= 10)")
    t_seeded, t_seeded_circ = interleaved(planner("rrt+trajopt"), on_polygons, on_circles,
                                          args.margin, args.repeat)
    print(f"rrt+trajopt: polygons median {np.nanmedian(t_seeded):.3f} s (solved "
          f"{np.mean(~np.isnan(t_seeded)):.2f}; target <= 0.2 s), circles "
          f"{np.nanmedian(t_seeded_circ):.3f} s (solved {np.mean(~np.isnan(t_seeded_circ)):.2f})")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
