"""Compiled inner loop of the kinodynamic RRT (LaValle & Kuffner 2001).

Kept apart from :mod:`cct_drake.planners.rrt` so the Python side stays readable: this module
holds only the numba kernel. :func:`rrt_kernel` takes the model's step function as an argument,
so numba cannot cache it (its helpers, which do not, are cached); it is the template that
:mod:`cct_drake.planners._kernel_cache` specialises per step function into a cached kernel
(and the fallback for a step that cannot be imported).

The kernel grows a tree whose nodes are the end states of extensions; an extension holds one
random control for a random number of steps, checks every discrete state against the state
bounds and the tightened free set (the tube of
:class:`~cct_drake.problems.Tube`: balls of radius ``margins[t] + slopes[t]·||δ||`` on the
segment from ``p - back[t]·δ`` to ``p + front[t]·δ``, ``δ = p - p_init``), keeps the valid
prefix, and stops the search when the extension reaches the tightened goal: by default
(``goal_every_step`` false, ``goal_check: motion-end``) when the extension's end state lies in
it, as OMPL's ``oc::RRT`` tests a motion; with ``goal_every_step`` at the first state of the
extension that lies in it (the plan then ends on the goal's rim).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from cct_drake.geometry import point_tube_free_clearance, point_tube_goal_clearance

TWO_PI = 2.0 * np.pi
GRID = 32
LINEAR_SCAN_NODES = 1024


@nb.njit(cache=True)
def _cell_coords(px, py, box):
    ci = int((px - box[0]) / (box[2] - box[0]) * GRID)
    cj = int((py - box[1]) / (box[3] - box[1]) * GRID)
    return min(max(ci, 0), GRID - 1), min(max(cj, 0), GRID - 1)


@nb.njit(cache=True)
def _cell(px, py, box):
    ci, cj = _cell_coords(px, py, box)
    return ci * GRID + cj


@nb.njit(cache=True, _nrt=False)
def _node_distance(states, depth, k, sample, weights, wrap, time_weight, bound):
    """The nearest-node metric from node ``k`` to ``sample``, summed until it exceeds ``bound``.

    The weighted squared distance of the states (angles, where ``wrap``, compared modulo 2π)
    plus ``time_weight · depth[k]²`` (the node's plan time in steps, squared). Once the sum
    exceeds ``bound`` (the best distance so far) the node cannot be the nearest and the partial
    sum is returned: every term is non-negative, so the comparison with ``bound`` comes out as
    for the whole sum. Compiled without numba's reference counting (``_nrt=False``; it
    allocates nothing): with it, every call would update the count of each array it takes,
    on the scans' innermost loop (inlining the function keeps those updates).
    """
    dist = 0.0
    if time_weight > 0.0:  # the classical metric skips the term
        dist = time_weight * depth[k] * depth[k]
    for d in range(sample.shape[0]):
        diff = abs(states[k, d] - sample[d])
        if wrap[d]:
            diff = diff % TWO_PI
            if diff > np.pi:
                diff = TWO_PI - diff
        dist += weights[d] * diff * diff
        if dist > bound:
            break
    return dist


@nb.njit(cache=True, _nrt=False)
def _position_bounds(pos_x, pos_y, n_nodes, sx, sy, wx, wy, out):
    """``out[k] = wx·(x_k - sx)² + wy·(y_k - sy)²`` for the first ``n_nodes`` nodes.

    The position terms of the nearest-node metric, a lower bound of each node's distance (see
    :func:`_nearest_linear`), computed from contiguous position arrays in one loop that numba
    vectorises.
    """
    for k in range(n_nodes):
        dx = pos_x[k] - sx
        dy = pos_y[k] - sy
        out[k] = wx * dx * dx + wy * dy * dy


@nb.njit(cache=True)
def _nearest_linear(states, depth, n_nodes, sample, weights, wrap, time_weight, pos_x, pos_y,
                    pos_i, pos_j, lower):
    """The nearest node by a scan in index order (the lowest index among the nearest).

    The nodes' position terms are computed first, all at once (:func:`_position_bounds`, into
    ``lower``); a node whose position terms alone exceed the best distance so far is skipped
    without computing the rest. The skip is exact, not a tolerance: the position terms are
    the same floating-point products :func:`_node_distance` adds, and adding non-negative
    numbers never decreases a rounded sum, so a node's full distance is at least their
    rounded sum (its speed against the plain scan: ``experiments/bench_nearest.py``; its
    share of a search: ``experiments/profile_rrt_call.py``). A wrapped position coordinate
    would break the bound, so then nothing is skipped.
    """
    wx, wy = weights[pos_i], weights[pos_j]
    if wrap[pos_i] or wrap[pos_j]:
        wx = wy = 0.0
    _position_bounds(pos_x, pos_y, n_nodes, sample[pos_i], sample[pos_j], wx, wy, lower)
    best = 0
    best_d = np.inf
    for k in range(n_nodes):
        if lower[k] > best_d:
            continue
        dist = _node_distance(states, depth, k, sample, weights, wrap, time_weight, best_d)
        if dist < best_d:
            best_d = dist
            best = k
    return best


@nb.njit(cache=True)
def _nearest_grid(states, depth, sample, weights, wrap, time_weight, pos_i, pos_j, box, head,
                  next_in_cell):
    """The node the linear scan returns (the lowest index among the nearest), from the grid.

    Every node lies in the workspace (it passed the free-set check), so the weighted squared
    distance from the sample's position to a cell's rectangle bounds the distance of the cell's
    nodes from below: cells whose bound exceeds the best distance so far are skipped, and the
    search stops at the first ring of cells that lies wholly beyond it (the time term
    ``time_weight · depth²`` only adds to a node's distance, so the bounds hold with it;
    bucketing the nodes by depth as well, or bounding a cell by its shallowest node, measured
    slower).
    """
    px, py = sample[pos_i], sample[pos_j]
    ci, cj = _cell_coords(px, py, box)
    cx = (box[2] - box[0]) / GRID
    cy = (box[3] - box[1]) / GRID
    wx, wy = weights[pos_i], weights[pos_j]
    best = -1
    best_d = np.inf
    for r in range(GRID):
        # A cell r rings out is at least (r - 1) cell widths away along x or along y.
        gap = r - 1.0 if r > 0 else 0.0
        if min(wx * cx * cx, wy * cy * cy) * gap * gap > best_d:
            break
        for i in range(max(ci - r, 0), min(ci + r, GRID - 1) + 1):
            edge_row = i == ci - r or i == ci + r
            dx = max(box[0] + i * cx - px, 0.0, px - (box[0] + (i + 1) * cx))
            j = cj - r
            while j <= cj + r:
                if 0 <= j < GRID:
                    k = head[i * GRID + j]
                    if k >= 0:
                        dy = max(box[1] + j * cy - py, 0.0, py - (box[1] + (j + 1) * cy))
                        if wx * dx * dx + wy * dy * dy <= best_d:
                            while k >= 0:
                                dist = _node_distance(states, depth, k, sample, weights, wrap,
                                                      time_weight, best_d)
                                if dist < best_d or (dist == best_d and k < best):
                                    best_d = dist
                                    best = k
                                k = next_in_cell[k]
                # Rows strictly inside the ring contribute only their two end cells.
                if edge_row or j == cj + r:
                    j += 1
                else:
                    j = cj + r
    return best


@nb.njit(cache=False)
def rrt_kernel(
    step,
    params,
    x_init,
    box,
    circles,
    vertices,
    starts,
    bounds,
    region,
    goal,
    goal_region,
    margins,
    slopes,
    back,
    front,
    u_lo,
    u_hi,
    x_lo,
    x_hi,
    s_lo,
    s_hi,
    weights,
    wrap,
    time_weight,
    pos_i,
    pos_j,
    max_iterations,
    goal_bias,
    hold_min,
    hold_max,
    goal_every_step,
    seed,
):
    """Grow the tree; return ``(solved, iterations, goal_node, parent, control, hold)``.

    The world is ``box, circles`` and the polygon obstacles ``vertices, starts, bounds``
    (:class:`~cct_drake.polygon_distance.PolygonSet`) with the workspace polygon ``region``
    (``(0, 2)``: none); the goal is the disc ``goal`` (also the goal bias's target) or, when
    ``goal_region`` has vertices, that polygon. Node 0 is ``x_init``. Node ``k > 0`` was
    reached from ``parent[k]`` by holding ``control[k]`` for ``hold[k]`` steps. On success
    ``goal_node`` is the node that lies in the goal (the plan ends there); otherwise it is -1.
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
    # Nodes bucketed by position on a GRID x GRID grid over the workspace (linked lists).
    head = np.full(GRID * GRID, -1, np.int64)
    next_in_cell = np.full(cap, -1, np.int64)
    head[_cell(x_init[pos_i], x_init[pos_j], box)] = 0
    # The nodes' positions again, contiguous, for the linear scan's bounds.
    pos_x = np.empty(cap)
    pos_y = np.empty(cap)
    pos_x[0] = x_init[pos_i]
    pos_y[0] = x_init[pos_j]
    lower = np.empty(min(cap, LINEAR_SCAN_NODES))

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

        # Nearest node under the weighted metric (angles compared modulo 2π) plus time_weight
        # times the node's depth squared (its plan time in steps). Both searches
        # return the same node; the grid is faster once the tree is large (a linear scan
        # made the 75,000-iteration quadrotor searches quadratic).
        if n_nodes <= LINEAR_SCAN_NODES:
            best = _nearest_linear(states, depth, n_nodes, sample, weights, wrap, time_weight,
                                   pos_x, pos_y, pos_i, pos_j, lower)
        else:
            best = _nearest_grid(states, depth, sample, weights, wrap, time_weight, pos_i,
                                 pos_j, box, head, next_in_cell)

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
                ok = point_tube_free_clearance(nxt[pos_i], nxt[pos_j], x_init[pos_i],
                                               x_init[pos_j], margins[t], slopes[t], back[t],
                                               front[t], box, circles, vertices, starts,
                                               bounds, region, 0.0) >= 0.0
            if not ok:
                break
            x[:] = nxt
            valid = s + 1
            if goal_every_step and point_tube_goal_clearance(
                    x[pos_i], x[pos_j], x_init[pos_i], x_init[pos_j], margins[t], slopes[t],
                    back[t], front[t], goal, goal_region) >= 0.0:
                reached = True
                break
        if valid == 0:
            continue
        if not goal_every_step:
            # OMPL's oc::RRT rule: the goal is tested on the motion's end state (the last
            # valid one), so a plan may end up to one motion inside the goal.
            t = t0 + valid
            reached = point_tube_goal_clearance(x[pos_i], x[pos_j], x_init[pos_i],
                                                x_init[pos_j], margins[t], slopes[t], back[t],
                                                front[t], goal, goal_region) >= 0.0
        k = n_nodes
        states[k] = x
        pos_x[k] = x[pos_i]
        pos_y[k] = x[pos_j]
        cell = _cell(x[pos_i], x[pos_j], box)
        next_in_cell[k] = head[cell]
        head[cell] = k
        depth[k] = t0 + valid
        parent[k] = best
        control[k] = u
        hold[k] = valid
        n_nodes += 1
        if reached:
            return True, it + 1, k, parent[:n_nodes], control[:n_nodes], hold[:n_nodes]
    return False, max_iterations, -1, parent[:n_nodes], control[:n_nodes], hold[:n_nodes]
