"""Compiled inner loop of the kinodynamic RRT (LaValle & Kuffner 2001).

Kept apart from :mod:`cct_drake.planners.rrt` so the Python side stays readable: this module
holds only the numba kernel. The kernel grows a tree whose nodes are the end states of
extensions; an extension holds one random control for a random number of steps, checks every
discrete state against the state bounds and the (per-step tightened) free set, keeps the valid
prefix, and stops the search as soon as a state lies in the (tightened) goal.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from cct_drake.geometry import point_free_clearance, point_goal_clearance

TWO_PI = 2.0 * np.pi


@nb.njit(cache=False)
def rrt_kernel(
    step,
    params,
    x_init,
    box,
    circles,
    goal,
    margins,
    u_lo,
    u_hi,
    x_lo,
    x_hi,
    s_lo,
    s_hi,
    weights,
    wrap,
    pos_i,
    pos_j,
    max_iterations,
    goal_bias,
    hold_min,
    hold_max,
    seed,
):
    """Grow the tree; return ``(solved, iterations, goal_node, parent, control, hold)``.

    Node 0 is ``x_init``. Node ``k > 0`` was reached from ``parent[k]`` by holding
    ``control[k]`` for ``hold[k]`` steps. On success ``goal_node`` is the node that lies in the
    goal (the plan ends there); otherwise it is -1.
    """
    np.random.seed(seed)
    n = x_init.shape[0]
    m = u_lo.shape[0]
    horizon = margins.shape[0] - 1
    cap = max_iterations + 1
    states = np.empty((cap, n))
    depth = np.zeros(cap, np.int64)
    parent = np.full(cap, -1, np.int64)
    control = np.zeros((cap, m))
    hold = np.zeros(cap, np.int64)
    states[0] = x_init
    n_nodes = 1

    sample = np.empty(n)
    u = np.empty(m)
    x = np.empty(n)
    nxt = np.empty(n)

    for it in range(max_iterations):
        # Sample a state: the goal centre with probability goal_bias, else the workspace.
        for d in range(n):
            sample[d] = s_lo[d] + (s_hi[d] - s_lo[d]) * np.random.random()
        if np.random.random() < goal_bias:
            sample[pos_i] = goal[0]
            sample[pos_j] = goal[1]
        else:
            sample[pos_i] = box[0] + (box[2] - box[0]) * np.random.random()
            sample[pos_j] = box[1] + (box[3] - box[1]) * np.random.random()

        # Nearest node under the weighted metric (angles compared modulo 2π).
        best = 0
        best_d = np.inf
        for k in range(n_nodes):
            dist = 0.0
            for d in range(n):
                diff = abs(states[k, d] - sample[d])
                if wrap[d]:
                    diff = diff % TWO_PI
                    if diff > np.pi:
                        diff = TWO_PI - diff
                dist += weights[d] * diff * diff
                if dist >= best_d:
                    break
            if dist < best_d:
                best_d = dist
                best = k

        # Random control held for a random number of steps, within the horizon.
        for d in range(m):
            u[d] = u_lo[d] + (u_hi[d] - u_lo[d]) * np.random.random()
        steps = np.random.randint(hold_min, hold_max + 1)
        t0 = depth[best]
        if steps > horizon - t0:
            steps = horizon - t0
        if steps <= 0:
            continue

        x[:] = states[best]
        valid = 0
        reached = False
        for s in range(steps):
            step(x, u, params, nxt)
            t = t0 + s + 1
            ok = True
            for d in range(n):
                if nxt[d] < x_lo[d] or nxt[d] > x_hi[d]:
                    ok = False
                    break
            if ok:
                px, py = nxt[pos_i], nxt[pos_j]
                ok = point_free_clearance(px, py, box, circles) - margins[t] >= 0.0
            if not ok:
                break
            x[:] = nxt
            valid = s + 1
            if point_goal_clearance(x[pos_i], x[pos_j], goal) - margins[t] >= 0.0:
                reached = True
                break
        if valid == 0:
            continue
        k = n_nodes
        states[k] = x
        depth[k] = t0 + valid
        parent[k] = best
        control[k] = u
        hold[k] = valid
        n_nodes += 1
        if reached:
            return True, it + 1, k, parent[:n_nodes], control[:n_nodes], hold[:n_nodes]
    return False, max_iterations, -1, parent[:n_nodes], control[:n_nodes], hold[:n_nodes]
