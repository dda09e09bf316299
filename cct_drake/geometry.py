"""Planar geometry of the workspace: signed distances, compiled once, used everywhere.

Every planning set in this package is a set of *positions* in the plane (the free and goal
sets of the state space are cylinders over them), so one clearance function decides
membership and tightening for every consumer:

* the RRT calls :func:`point_tube_free_clearance` / :func:`point_tube_goal_clearance` inside
  its compiled loop;
* the certificate and the evaluation call the batched :func:`tube_free_clearance` /
  :func:`tube_goal_clearance` (thin loops over the same point functions);
* the trajectory optimizer constrains the per-shape terms of :func:`clearance_terms` and the
  segment ends' :func:`goal_terms`, both with the tube already applied (their least value is
  the tube's clearance, so the optimizer bounds them below by its own small ``eps``).

A tightened state's *tube* (:class:`cct_drake.tube.Tube`, :func:`point_tube_free_clearance`)
is a ball whose radius may grow
with the distance from the start, or a *capsule*: the balls around every point of a segment
``[a, b]``. A capsule's clearance is the least clearance of the segment's points
(:func:`point_segment_free_clearance`):
the wall terms are concave, so their least value is at an end, and an obstacle's is the
distance from its centre to the segment less its radius. The goal disc is convex, so a segment
lies in it when both ends do.

Conventions
-----------
``box`` is ``[xmin, ymin, xmax, ymax]``; ``circles`` is a ``(k, 3)`` array of rows
``[cx, cy, r]``; ``goal`` is ``[cx, cy, r]``. The *free clearance* of a point is its
Euclidean distance to the complement of the free set (workspace minus obstacles) when the
point is free, and a negative number when it is not. The closed ball of radius ``q`` around
the point lies in the free set exactly when the clearance is ``>= q``; likewise for the goal.
Tightening by a margin ``m`` therefore subtracts ``m`` from the clearance, which is how the
inflated obstacles, the eroded workspace and the contracted goal of the paper are realised.

Distances are written as ``sqrt(dx*dx + dy*dy)`` in every path so that the compiled and the
batched evaluations agree bit for bit.
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, inline="always")
def point_free_clearance(px, py, box, circles):
    """Distance of point ``(px, py)`` to the boundary of the free set (negative if not free)."""
    c = min(px - box[0], py - box[1], box[2] - px, box[3] - py)
    for i in range(circles.shape[0]):
        dx = px - circles[i, 0]
        dy = py - circles[i, 1]
        d = np.sqrt(dx * dx + dy * dy) - circles[i, 2]
        if d < c:
            c = d
    return c


@nb.njit(cache=True, inline="always")
def point_goal_clearance(px, py, goal):
    """Distance of point ``(px, py)`` to the goal disc's complement (negative if outside)."""
    dx = px - goal[0]
    dy = py - goal[1]
    return goal[2] - np.sqrt(dx * dx + dy * dy)


@nb.njit(cache=True, inline="always")
def point_segment_free_clearance(ax, ay, bx, by, box, circles):
    """Least free clearance over the segment from ``(ax, ay)`` to ``(bx, by)``."""
    c = min(ax - box[0], ay - box[1], box[2] - ax, box[3] - ay,
            bx - box[0], by - box[1], box[2] - bx, box[3] - by)
    ex = bx - ax
    ey = by - ay
    ee = ex * ex + ey * ey
    for i in range(circles.shape[0]):
        s = 0.0
        if ee > 0.0:
            s = min(max(((circles[i, 0] - ax) * ex + (circles[i, 1] - ay) * ey) / ee, 0.0), 1.0)
        dx = ax + s * ex - circles[i, 0]
        dy = ay + s * ey - circles[i, 1]
        d = np.sqrt(dx * dx + dy * dy) - circles[i, 2]
        if d < c:
            c = d
    return c


@nb.njit(cache=True, inline="always")
def point_segment_goal_clearance(ax, ay, bx, by, goal):
    """Least goal clearance over a segment: that of its worse end (the disc is convex)."""
    return min(point_goal_clearance(ax, ay, goal), point_goal_clearance(bx, by, goal))


@nb.njit(cache=True, inline="always")
def point_tube_radius(dx, dy, offset, slope):
    """The radius ``offset + slope·||δ||`` of a tube's balls at displacement ``δ = (dx, dy)``."""
    if slope > 0.0:
        return offset + slope * np.sqrt(dx * dx + dy * dy)
    return offset


@nb.njit(cache=True, inline="always")
def point_tube_free_clearance(px, py, sx, sy, offset, slope, back, front, box, circles):
    """Free clearance of the tube around one state, less its radius (``>= 0``: inside).

    The tube of :class:`~cct_drake.problems.Tube` at position ``(px, py)`` with start
    ``(sx, sy)``: balls of radius ``offset + slope·||δ||`` on the segment from ``p - back·δ`` to
    ``p + front·δ``, ``δ = p - s``. This is the one definition the RRT kernel and the
    batched checks (certificate, evaluation, plan verification) share.
    """
    dx = px - sx
    dy = py - sy
    radius = point_tube_radius(dx, dy, offset, slope)
    if back > 0.0 or front > 0.0:
        return point_segment_free_clearance(px - back * dx, py - back * dy, px + front * dx,
                                            py + front * dy, box, circles) - radius
    return point_free_clearance(px, py, box, circles) - radius


@nb.njit(cache=True, inline="always")
def point_tube_goal_clearance(px, py, sx, sy, offset, slope, back, front, goal):
    """Goal clearance of the tube around one state, less its radius (``>= 0``: inside)."""
    dx = px - sx
    dy = py - sy
    radius = point_tube_radius(dx, dy, offset, slope)
    if back > 0.0 or front > 0.0:
        return point_segment_goal_clearance(px - back * dx, py - back * dy, px + front * dx,
                                            py + front * dy, goal) - radius
    return point_goal_clearance(px, py, goal) - radius


@nb.njit(cache=True)
def _tube_free_clearance_batch(points, start, offsets, slopes, back, front, box, circles):
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        out[i] = point_tube_free_clearance(points[i, 0], points[i, 1], start[0], start[1],
                                           offsets[i], slopes[i], back[i], front[i], box,
                                           circles)
    return out


@nb.njit(cache=True)
def _tube_goal_clearance_batch(points, start, offsets, slopes, back, front, goal):
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        out[i] = point_tube_goal_clearance(points[i, 0], points[i, 1], start[0], start[1],
                                           offsets[i], slopes[i], back[i], front[i], goal)
    return out


@nb.njit(cache=True)
def _free_clearance_batch(points, box, circles):
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        out[i] = point_free_clearance(points[i, 0], points[i, 1], box, circles)
    return out


@nb.njit(cache=True)
def _goal_clearance_batch(points, goal):
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        out[i] = point_goal_clearance(points[i, 0], points[i, 1], goal)
    return out


def _as_points(points) -> tuple[np.ndarray, tuple[int, ...]]:
    pts = np.ascontiguousarray(points, dtype=np.float64)
    if pts.shape[-1] != 2:
        raise ValueError(f"points must have a last axis of size 2, got shape {pts.shape}")
    return pts.reshape(-1, 2), pts.shape[:-1]


def free_clearance(points, box, circles) -> np.ndarray:
    """Free clearance of many points.

    Parameters
    ----------
    points : array_like, shape (..., 2)
        Positions in workspace units.
    box : array_like, shape (4,)
        Workspace rectangle ``[xmin, ymin, xmax, ymax]``.
    circles : array_like, shape (k, 3)
        Circular obstacles ``[cx, cy, r]``.

    Returns
    -------
    numpy.ndarray, shape (...)
        Distance to the complement of the free set; negative for points that are not free.
    """
    pts, shape = _as_points(points)
    box = np.ascontiguousarray(box, dtype=np.float64)
    circles = np.ascontiguousarray(circles, dtype=np.float64).reshape(-1, 3)
    return _free_clearance_batch(pts, box, circles).reshape(shape)


def goal_clearance(points, goal) -> np.ndarray:
    """Goal clearance ``r - ||p - c||`` of many points, shape ``(...)`` for points ``(..., 2)``."""
    pts, shape = _as_points(points)
    goal = np.ascontiguousarray(goal, dtype=np.float64)
    return _goal_clearance_batch(pts, goal).reshape(shape)


def _tube_arrays(points, start, tube):
    pts, shape = _as_points(points)
    parts = [np.ascontiguousarray(np.broadcast_to(v, shape), dtype=np.float64).ravel()
             for v in tube]
    return pts, shape, np.ascontiguousarray(start, dtype=np.float64), parts


def tube_free_clearance(points, start, tube, box, circles) -> np.ndarray:
    """:func:`point_tube_free_clearance` of many positions ``(..., 2)``, shape ``(...)``.

    ``tube`` is ``(offsets, slopes, back, front)``, each broadcast to the points' shape: the
    tube of each point at its own time step.
    """
    pts, shape, start, parts = _tube_arrays(points, start, tube)
    box = np.ascontiguousarray(box, dtype=np.float64)
    circles = np.ascontiguousarray(circles, dtype=np.float64).reshape(-1, 3)
    return _tube_free_clearance_batch(pts, start, *parts, box, circles).reshape(shape)


def tube_goal_clearance(points, start, tube, goal) -> np.ndarray:
    """:func:`point_tube_goal_clearance` of many positions ``(..., 2)``, shape ``(...)``."""
    pts, shape, start, parts = _tube_arrays(points, start, tube)
    goal = np.ascontiguousarray(goal, dtype=np.float64)
    return _tube_goal_clearance_batch(pts, start, *parts, goal).reshape(shape)


def segment_clearance_terms(starts, ends, box, circles):
    """Per-shape least clearances of segments and their gradients with respect to both ends.

    The segment analogue of :func:`free_clearance_terms`: a wall term is the smaller of its
    values at the two ends, an obstacle term the distance from the centre to the segment less
    the radius. The gradient of an obstacle term is that at the segment's closest point
    (Danskin's theorem), split between the ends in proportion ``1 - s`` and ``s`` of where that
    point lies.

    Returns
    -------
    values : numpy.ndarray, shape (N, 4 + k)
    grad_start, grad_end : numpy.ndarray, shape (N, 4 + k, 2)
    """
    a, _ = _as_points(starts)
    b, _ = _as_points(ends)
    box = np.asarray(box, dtype=np.float64)
    circles = np.asarray(circles, dtype=np.float64).reshape(-1, 3)
    va, ga = free_clearance_terms(a, box, circles[:0])
    vb, gb = free_clearance_terms(b, box, circles[:0])
    use_a = va <= vb
    n, k = a.shape[0], circles.shape[0]
    values = np.empty((n, 4 + k))
    grad_a = np.zeros((n, 4 + k, 2))
    grad_b = np.zeros((n, 4 + k, 2))
    values[:, :4] = np.where(use_a, va, vb)
    grad_a[:, :4] = np.where(use_a[..., None], ga, 0.0)
    grad_b[:, :4] = np.where(use_a[..., None], 0.0, gb)
    if k:
        e = b - a
        ee = np.sum(e * e, axis=1)[:, None]
        to_centre = circles[None, :, :2] - a[:, None, :]
        s = np.sum(to_centre * e[:, None, :], axis=2) / np.where(ee > 0, ee, 1.0)
        s = np.where(ee > 0, np.clip(s, 0.0, 1.0), 0.0)
        diff = a[:, None, :] + s[..., None] * e[:, None, :] - circles[None, :, :2]
        dist = np.sqrt(diff[..., 0] * diff[..., 0] + diff[..., 1] * diff[..., 1])
        values[:, 4:] = dist - circles[None, :, 2]
        unit = np.where((dist > 0.0)[..., None], diff / np.where(dist > 0, dist, 1.0)[..., None],
                        0.0)
        grad_a[:, 4:] = (1.0 - s)[..., None] * unit
        grad_b[:, 4:] = s[..., None] * unit
    return values, grad_a, grad_b


def free_clearance_terms(points, box, circles) -> tuple[np.ndarray, np.ndarray]:
    """Per-shape signed distances and their gradients, for smooth optimisers.

    The free clearance is the minimum of these terms: four wall terms (distance to each side
    of the workspace, positive inside) followed by one term per obstacle (distance to the
    circle, positive outside).

    Returns
    -------
    values : numpy.ndarray, shape (N, 4 + k)
    gradients : numpy.ndarray, shape (N, 4 + k, 2)
        Gradient of each term with respect to the point. At a circle's centre, where the
        distance is not differentiable, the gradient is taken as zero.
    """
    pts, _ = _as_points(points)
    box = np.asarray(box, dtype=np.float64)
    circles = np.asarray(circles, dtype=np.float64).reshape(-1, 3)
    n, k = pts.shape[0], circles.shape[0]
    values = np.empty((n, 4 + k))
    grads = np.zeros((n, 4 + k, 2))
    values[:, 0] = pts[:, 0] - box[0]
    values[:, 1] = pts[:, 1] - box[1]
    values[:, 2] = box[2] - pts[:, 0]
    values[:, 3] = box[3] - pts[:, 1]
    grads[:, 0, 0], grads[:, 1, 1], grads[:, 2, 0], grads[:, 3, 1] = 1.0, 1.0, -1.0, -1.0
    if k:
        diff = pts[:, None, :] - circles[None, :, :2]
        dist = np.sqrt(diff[..., 0] * diff[..., 0] + diff[..., 1] * diff[..., 1])
        values[:, 4:] = dist - circles[None, :, 2]
        safe = np.where(dist > 0.0, dist, 1.0)
        grads[:, 4:, :] = np.where((dist > 0.0)[..., None], diff / safe[..., None], 0.0)
    return values, grads


def clearance_terms(points, start, tube, box, circles) -> tuple[np.ndarray, np.ndarray]:
    """Per-shape terms of the free clearance of the tubes around positions, for optimisers.

    The tube's free clearance (:func:`tube_free_clearance`) is ``min(values) - offset``: the
    terms are those of the tube's segment (:func:`segment_clearance_terms`; for a ball the
    point's, :func:`free_clearance_terms`) less the growing part ``slope·||δ||`` of the radius
    (``δ = p - start``). A smooth optimiser constrains every term ``>= offset`` instead of the
    non-smooth minimum; the constant ``offset`` stays in the bound because moving it into the
    terms changes the solver's iterates in their last bits (and with them the results).

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Positions in workspace units.
    start : array_like, shape (2,)
        The start's position (the tube's displacements are measured from it).
    tube : Tube
        The tube of each point: parts of shape ``(N,)`` (``Tube.at`` of the points' steps).
    box, circles
        As for :func:`free_clearance`.

    Returns
    -------
    values : numpy.ndarray, shape (N, 4 + k)
        Four wall terms then one per obstacle, in workspace units.
    gradients : numpy.ndarray, shape (N, 4 + k, 2)
        Their gradients with respect to the position. A capsule's ends are affine in ``p``
        with scalar factors, so its gradient is ``(1 - back)·∂/∂a + (1 + front)·∂/∂b``; the
        slope adds ``-slope·δ/||δ||``.
    """
    pts, _ = _as_points(points)
    start = np.asarray(start, dtype=np.float64)
    _, slopes, back, front = (np.asarray(part, dtype=np.float64).reshape(-1, 1) for part in tube)
    delta = pts - start
    if np.any(back > 0) or np.any(front > 0):
        values, grad_a, grad_b = segment_clearance_terms(pts - back * delta, pts + front * delta,
                                                         box, circles)
        grads = (1.0 - back)[..., None] * grad_a + (1.0 + front)[..., None] * grad_b
    else:
        values, grads = free_clearance_terms(pts, box, circles)
    if np.any(slopes > 0):
        dist = np.maximum(np.linalg.norm(delta, axis=1, keepdims=True), 1e-12)
        values = values - slopes * dist
        grads = grads - (slopes * delta / dist)[:, None, :]
    return values, grads


def goal_reach(point, start, tube, goal, end: int) -> tuple[float, np.ndarray]:
    """How far from the goal's centre one end of a tube's segment reaches, less the offset.

    The end ``a = start + λ·δ`` (``λ = 1 - back`` for ``end = 0``, ``1 + front`` for
    ``end = 1``; ``δ = p - start``) has a ball of radius ``offset + slope·||δ||``, which lies
    in the goal disc exactly when ``||a - g|| + slope·||δ|| <= r - offset``; the disc is
    convex, so the whole tube lies in it when both ends do (for a ball they coincide). This
    is the goal's counterpart of :func:`clearance_terms` for a single position.

    Parameters
    ----------
    point, start : numpy.ndarray, shape (2,)
        The position and the start's position.
    tube : Tube
        The tube at the position's step (scalar parts).
    goal : array_like, shape (3,)
        The goal disc ``[cx, cy, r]``.
    end : {0, 1}

    Returns
    -------
    reach : float
        ``||a - g|| + slope·||δ||``, in workspace units.
    gradient : numpy.ndarray, shape (2,)
        With respect to the position (norms floored at 1e-12 where they vanish).
    """
    factor = 1.0 - float(tube.back) if end == 0 else 1.0 + float(tube.front)
    slope = float(tube.slopes)
    from_start = point - start
    to_goal = start + factor * from_start - np.asarray(goal[:2], dtype=np.float64)
    n_goal = max(float(np.linalg.norm(to_goal)), 1e-12)
    n_start = max(float(np.linalg.norm(from_start)), 1e-12)
    return (n_goal + slope * n_start,
            factor * to_goal / n_goal + slope * from_start / n_start)
