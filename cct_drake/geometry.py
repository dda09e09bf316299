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

Polygons (obstacles, a workspace outline, a goal) enter through the exact point and
segment distances of :mod:`cct_drake.polygon_distance`, composed here by the same minimum;
a circle world passes empty polygon arrays, which leave every value as it was.

Conventions
-----------
``box`` is ``[xmin, ymin, xmax, ymax]``; ``circles`` is a ``(k, 3)`` array of rows
``[cx, cy, r]``; ``goal`` is ``[cx, cy, r]``. Polygon obstacles are the three arrays of a
:class:`~cct_drake.polygon_distance.PolygonSet` (``vertices, starts, bounds``); ``region``
(the workspace polygon) and ``goal_region`` (a goal polygon) are vertex arrays ``(R, 2)``,
``(0, 2)`` when there is none. The *free clearance* of a point is its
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

from cct_drake.geometry_terms import (
    _as_points,
    clearance_terms,
    free_clearance_terms,
    goal_reach,
    goal_region_term,
    segment_clearance_terms,
)
from cct_drake.polygon_distance import (
    PolygonSet,
    point_polygon_distance,
    point_polygons_clearance,
    segment_polygon_term,
    segment_polygons_clearance,
)

__all__ = ["PolygonSet", "clearance_terms", "free_clearance", "free_clearance_terms",
           "goal_clearance", "goal_reach", "goal_region_term", "point_free_clearance",
           "point_goal_clearance", "point_segment_free_clearance",
           "point_segment_goal_clearance", "point_tube_free_clearance",
           "point_tube_goal_clearance", "point_tube_radius", "segment_clearance_terms",
           "tube_free_clearance", "tube_goal_clearance"]


@nb.njit(cache=True, inline="always")
def point_free_clearance(px, py, box, circles, vertices, starts, bounds, region, cap):
    """Distance of point ``(px, py)`` to the boundary of the free set (negative if not free).

    ``vertices, starts, bounds`` are the polygon obstacles (:class:`PolygonSet`), ``region``
    the workspace polygon's vertices (``(0, 2)``: the box alone). ``cap`` (``inf`` for the
    exact value) lets the polygons be skipped once the answer is known to reach it: the
    value is exact below ``cap`` and at least ``cap`` otherwise
    (:func:`~cct_drake.polygon_distance.point_polygons_clearance`).
    """
    c = min(px - box[0], py - box[1], box[2] - px, box[3] - py)
    for i in range(circles.shape[0]):
        dx = px - circles[i, 0]
        dy = py - circles[i, 1]
        d = np.sqrt(dx * dx + dy * dy) - circles[i, 2]
        if d < c:
            c = d
    c = point_polygons_clearance(px, py, c, cap, vertices, starts, bounds)
    if region.shape[0] > 0:
        c = min(c, -point_polygon_distance(px, py, region, 0, region.shape[0]))
    return c


@nb.njit(cache=True, inline="always")
def point_goal_clearance(px, py, goal, goal_region):
    """Distance of point ``(px, py)`` to the goal's complement (negative if outside): the disc
    ``goal`` or, when ``goal_region`` has vertices, that polygon."""
    if goal_region.shape[0] > 0:
        return -point_polygon_distance(px, py, goal_region, 0, goal_region.shape[0])
    dx = px - goal[0]
    dy = py - goal[1]
    return goal[2] - np.sqrt(dx * dx + dy * dy)


@nb.njit(cache=True, inline="always")
def point_segment_free_clearance(ax, ay, bx, by, box, circles, vertices, starts, bounds,
                                 region, cap):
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
    c = segment_polygons_clearance(ax, ay, bx, by, c, cap, vertices, starts, bounds)
    if region.shape[0] > 0:
        c = min(c, segment_polygon_term(ax, ay, bx, by, region, 0, region.shape[0], -1.0)[0])
    return c


@nb.njit(cache=True, inline="always")
def point_segment_goal_clearance(ax, ay, bx, by, goal, goal_region):
    """Least goal clearance over a segment: for the disc that of its worse end (the disc is
    convex), for a polygon the segment's (:func:`segment_polygon_term`)."""
    if goal_region.shape[0] > 0:
        return segment_polygon_term(ax, ay, bx, by, goal_region, 0, goal_region.shape[0],
                                    -1.0)[0]
    return min(point_goal_clearance(ax, ay, goal, goal_region),
               point_goal_clearance(bx, by, goal, goal_region))


@nb.njit(cache=True, inline="always")
def point_tube_radius(dx, dy, offset, slope):
    """The radius ``offset + slope·||δ||`` of a tube's balls at displacement ``δ = (dx, dy)``."""
    if slope > 0.0:
        return offset + slope * np.sqrt(dx * dx + dy * dy)
    return offset


@nb.njit(cache=True, inline="always")
def point_tube_free_clearance(px, py, sx, sy, offset, slope, back, front, box, circles,
                              vertices, starts, bounds, region, cap):
    """Free clearance of the tube around one state, less its radius (``>= 0``: inside).

    The tube of :class:`~cct_drake.problems.Tube` at position ``(px, py)`` with start
    ``(sx, sy)``: balls of radius ``offset + slope·||δ||`` on the segment from ``p - back·δ`` to
    ``p + front·δ``, ``δ = p - s``. This is the one definition the RRT kernel and the
    batched checks (certificate, evaluation, plan verification) share: the batched ones pass
    ``cap = inf`` (the exact value), the planners, which only ask whether it is ``>= 0``,
    pass ``cap = 0`` (the value is then exact below 0 and ``>= 0`` otherwise, the same
    answer, with far polygons skipped).
    """
    dx = px - sx
    dy = py - sy
    radius = point_tube_radius(dx, dy, offset, slope)
    if back > 0.0 or front > 0.0:
        return point_segment_free_clearance(px - back * dx, py - back * dy, px + front * dx,
                                            py + front * dy, box, circles, vertices,
                                            starts, bounds, region, cap + radius) - radius
    return point_free_clearance(px, py, box, circles, vertices, starts, bounds, region,
                                cap + radius) - radius


@nb.njit(cache=True, inline="always")
def point_tube_goal_clearance(px, py, sx, sy, offset, slope, back, front, goal, goal_region):
    """Goal clearance of the tube around one state, less its radius (``>= 0``: inside)."""
    dx = px - sx
    dy = py - sy
    radius = point_tube_radius(dx, dy, offset, slope)
    if back > 0.0 or front > 0.0:
        return point_segment_goal_clearance(px - back * dx, py - back * dy, px + front * dx,
                                            py + front * dy, goal, goal_region) - radius
    return point_goal_clearance(px, py, goal, goal_region) - radius


@nb.njit(cache=True)
def _tube_free_clearance_batch(points, start, offsets, slopes, back, front, box, circles,
                               vertices, starts, bounds, region):
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        out[i] = point_tube_free_clearance(points[i, 0], points[i, 1], start[0], start[1],
                                           offsets[i], slopes[i], back[i], front[i], box,
                                           circles, vertices, starts, bounds, region, np.inf)
    return out


@nb.njit(cache=True)
def _tube_goal_clearance_batch(points, start, offsets, slopes, back, front, goal,
                               goal_region):
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        out[i] = point_tube_goal_clearance(points[i, 0], points[i, 1], start[0], start[1],
                                           offsets[i], slopes[i], back[i], front[i], goal,
                                           goal_region)
    return out


@nb.njit(cache=True)
def _free_clearance_batch(points, box, circles, vertices, starts, bounds, region):
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        out[i] = point_free_clearance(points[i, 0], points[i, 1], box, circles, vertices,
                                      starts, bounds, region, np.inf)
    return out


@nb.njit(cache=True)
def _goal_clearance_batch(points, goal, goal_region):
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        out[i] = point_goal_clearance(points[i, 0], points[i, 1], goal, goal_region)
    return out


def _world(box, circles, polygons, region) -> tuple:
    """The free set's arrays as the compiled functions take them (no polygons: empty)."""
    polygons = PolygonSet.of([]) if polygons is None else polygons
    return (np.ascontiguousarray(box, dtype=np.float64),
            np.ascontiguousarray(circles, dtype=np.float64).reshape(-1, 3), *polygons,
            _region(region))


def _region(region) -> np.ndarray:
    """A region polygon's vertices ``(R, 2)``; ``(0, 2)`` (no polygon) for None."""
    return np.zeros((0, 2)) if region is None else np.ascontiguousarray(region, dtype=np.float64)


def free_clearance(points, box, circles, polygons=None, region=None) -> np.ndarray:
    """Free clearance of many points.

    Parameters
    ----------
    points : array_like, shape (..., 2)
        Positions in workspace units.
    box : array_like, shape (4,)
        Workspace rectangle ``[xmin, ymin, xmax, ymax]``.
    circles : array_like, shape (k, 3)
        Circular obstacles ``[cx, cy, r]``.
    polygons : PolygonSet, optional
        Polygon obstacles.
    region : array_like, shape (R, 2), optional
        The workspace polygon (inside ``box``); the box alone when omitted.

    Returns
    -------
    numpy.ndarray, shape (...)
        Distance to the complement of the free set; negative for points that are not free.
    """
    pts, shape = _as_points(points)
    return _free_clearance_batch(pts, *_world(box, circles, polygons, region)).reshape(shape)


def goal_clearance(points, goal, goal_region=None) -> np.ndarray:
    """Goal clearance of many points, shape ``(...)`` for points ``(..., 2)``: ``r - ||p - c||``
    for the disc ``goal``, the inside distance for a polygon ``goal_region`` ``(G, 2)``."""
    pts, shape = _as_points(points)
    goal = np.ascontiguousarray(goal, dtype=np.float64)
    return _goal_clearance_batch(pts, goal, _region(goal_region)).reshape(shape)


def _tube_arrays(points, start, tube):
    pts, shape = _as_points(points)
    parts = [np.ascontiguousarray(v if np.shape(v) == shape else np.broadcast_to(v, shape),
                                  dtype=np.float64).ravel() for v in tube]
    return pts, shape, np.ascontiguousarray(start, dtype=np.float64), parts


def tube_free_clearance(points, start, tube, box, circles, polygons=None,
                        region=None) -> np.ndarray:
    """:func:`point_tube_free_clearance` of many positions ``(..., 2)``, shape ``(...)``.

    ``tube`` is ``(offsets, slopes, back, front)``, each broadcast to the points' shape: the
    tube of each point at its own time step. The world as for :func:`free_clearance`.
    """
    pts, shape, start, parts = _tube_arrays(points, start, tube)
    world = _world(box, circles, polygons, region)
    return _tube_free_clearance_batch(pts, start, *parts, *world).reshape(shape)


def tube_goal_clearance(points, start, tube, goal, goal_region=None) -> np.ndarray:
    """:func:`point_tube_goal_clearance` of many positions ``(..., 2)``, shape ``(...)``."""
    pts, shape, start, parts = _tube_arrays(points, start, tube)
    goal = np.ascontiguousarray(goal, dtype=np.float64)
    return _tube_goal_clearance_batch(pts, start, *parts, goal,
                                      _region(goal_region)).reshape(shape)
