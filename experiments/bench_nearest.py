"""The RRT's nearest-node scan: the bounded scan the kernel runs against the plain one.

    python experiments/bench_nearest.py                 # docs/maps.md's figures
    python experiments/bench_nearest.py --nodes 2000 --dims 6

A search grows its tree one node per iteration and asks for the nearest node before each
extension, so on a tree that ends with ``N`` nodes it scans 1 + 2 + ... + N nodes. This
replays that on random trees (positions uniform in the paper's 25 x 25 workspace, the other
coordinates angles in [-π, π), wrapped, every weight 1: the Dubins car's metric at
``--dims 3``), timing the whole run of ``N`` queries with

* ``plain``: every node's distance by :func:`~cct_drake.planners._rrt_kernel._node_distance`
  (each stopping once it exceeds the best so far), the kernel's scan before the bound;
* ``bounded``: :func:`~cct_drake.planners._rrt_kernel._nearest_linear`, which first computes
  all nodes' position terms in one vectorised loop and skips a node whose position terms
  exceed the best distance.

Both must return the same node for every query (checked; the script fails otherwise). Times
are the median over ``--repeats`` runs, in the calling thread's CPU time. Uniform random
trees are a stand-in: a real tree's nodes cluster, and the scans' share of a real search is
measured by ``profile_rrt_call.py``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numba as nb
import numpy as np

from cct_drake.planners._rrt_kernel import _nearest_linear, _node_distance


@nb.njit(cache=True)
def plain_scans(states, depth, samples, weights, wrap):
    """The nearest node of ``samples[q]`` among the first ``q + 1`` nodes, for every ``q``."""
    out = np.empty(samples.shape[0], np.int64)
    for q in range(samples.shape[0]):
        best = 0
        best_d = np.inf
        for k in range(q + 1):
            dist = _node_distance(states, depth, k, samples[q], weights, wrap, 0.0, best_d)
            if dist < best_d:
                best_d = dist
                best = k
        out[q] = best
    return out


@nb.njit(cache=True)
def bounded_scans(states, depth, samples, weights, wrap):
    """:func:`plain_scans` by the kernel's bounded scan (positions: coordinates 0 and 1)."""
    out = np.empty(samples.shape[0], np.int64)
    pos_x = states[:, 0].copy()
    pos_y = states[:, 1].copy()
    lower = np.empty(states.shape[0])
    for q in range(samples.shape[0]):
        out[q] = _nearest_linear(states, depth, q + 1, samples[q], weights, wrap, 0.0, pos_x,
                                 pos_y, 0, 1, lower)
    return out


def random_states(rng, n: int, dims: int) -> np.ndarray:
    """``n`` states: a position in [0, 25]², then ``dims - 2`` angles."""
    return np.column_stack([rng.uniform(0, 25, (n, 2)),
                            rng.uniform(-np.pi, np.pi, (n, dims - 2))])


def cpu_seconds(function, *args, repeats: int) -> float:
    """Median CPU seconds of ``function(*args)`` over ``repeats`` calls."""
    spent = []
    for _ in range(repeats):
        start = time.thread_time()
        function(*args)
        spent.append(time.thread_time() - start)
    return statistics.median(spent)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, default=500,
                        help="tree size N (about the median iterations to a Dubins solution on "
                        "bench_maps' map, profile_rrt_call.py)")
    parser.add_argument("--dims", type=int, default=3, help="state dimension (>= 3)")
    parser.add_argument("--trees", type=int, default=5, help="random trees")
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    if args.nodes < 1 or args.dims < 3 or args.trees < 1 or args.repeats < 1:
        parser.error("--nodes, --trees and --repeats must be >= 1 and --dims >= 3")
    rng = np.random.default_rng(0)
    weights = np.ones(args.dims)
    wrap = np.arange(args.dims) >= 2
    depth = np.zeros(args.nodes, np.int64)
    plain, bounded = [], []
    for _ in range(args.trees):
        states = random_states(rng, args.nodes, args.dims)
        samples = random_states(rng, args.nodes, args.dims)
        call = (states, depth, samples, weights, wrap)
        if not np.array_equal(plain_scans(*call), bounded_scans(*call)):
            raise SystemExit("the bounded scan returned another node than the plain scan")
        plain.append(cpu_seconds(plain_scans, *call, repeats=args.repeats))
        bounded.append(cpu_seconds(bounded_scans, *call, repeats=args.repeats))
    print(f"{args.nodes} queries on a growing tree of up to {args.nodes} nodes, "
          f"{args.dims} coordinates, {args.trees} random trees (same nodes returned):")
    print(f"plain scan {1e3 * statistics.median(plain):.3f} ms, bounded scan "
          f"{1e3 * statistics.median(bounded):.3f} ms "
          f"({statistics.median(plain) / statistics.median(bounded):.1f}x)")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
