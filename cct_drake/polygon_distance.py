"""Exact signed distances of points and segments to simple polygons, compiled with numba.

The polygon half of :mod:`cct_drake.geometry` (which composes these with the box and the
circles into the one clearance function every consumer calls). A polygon is a run of rows
``vertices[lo:hi]`` of a flat ``(V, 2)`` array (the ring is closed implicitly: the last vertex
joins the first), so that many polygons travel to a numba kernel as one vertex array and an
offset array (:class:`PolygonSet`). Polygons may be non-convex; they must be simple (checked
where they are read, :mod:`cct_drake.maps`).

* The *signed distance* of a point to a polygon is its Euclidean distance to the polygon's
  boundary (the least point-to-edge distance), negated when the point is inside (even-odd
  crossing test). A point on an edge or a vertex has distance 0.
* A segment's *least signed distance* (:func:`segment_polygon_distance`) is the least signed
  distance of its points. When the segment does not meet the boundary it is exact: the least
  segment-to-edge distance if the segment lies outside, the worse end's if inside (then
  negative: a bound on the least value, with the exact sign). When the segment meets the
  boundary, the boundary contacts cut it into pieces that each lie wholly inside or outside;
  the value is the least signed distance among the ends and the pieces' midpoints, capped at
  0: negative exactly when some piece enters the polygon, so the sign is exact everywhere and
  the value exact wherever it is positive, which is all a clearance test decides.

Each function also returns the parameter ``s`` of the segment point the value is taken at and
the gradient of the signed distance there (the unit vector from the closest boundary point,
by Danskin's theorem), which the trajectory optimizer's terms use.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np


class PolygonSet(NamedTuple):
    """Many polygons as flat arrays a numba kernel takes.

    Attributes
    ----------
    vertices : numpy.ndarray, shape (V, 2)
        All vertices, polygon after polygon.
    starts : numpy.ndarray of int64, shape (P + 1,)
        Polygon ``i`` is ``vertices[starts[i]:starts[i + 1]]``.
    bounds : numpy.ndarray, shape (P, 3)
        A disc ``[cx, cy, R]`` holding each polygon (vertex mean, farthest vertex): a point
        farther than ``R`` from the centre is outside at distance at least ``||p - c|| - R``,
        which lets the clearance skip far polygons exactly.
    """

    vertices: np.ndarray
    starts: np.ndarray
    bounds: np.ndarray

    @classmethod
    def of(cls, polygons) -> PolygonSet:
        """The set of ``polygons``, each an array ``(n_i, 2)`` of vertices (``n_i >= 3``)."""
        rings = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in polygons]
        if not rings:
            return cls(np.zeros((0, 2)), np.zeros(1, np.int64), np.zeros((0, 3)))
        starts = np.concatenate([[0], np.cumsum([len(r) for r in rings])]).astype(np.int64)
        bounds = np.empty((len(rings), 3))
        for i, ring in enumerate(rings):
            centre = ring.mean(axis=0)
            bounds[i] = (*centre, np.sqrt(np.max(np.sum((ring - centre) ** 2, axis=1))))
        return cls(np.ascontiguousarray(np.concatenate(rings)), starts, bounds)

    def __len__(self) -> int:  # the number of polygons, not of the tuple's fields
        return self.starts.shape[0] - 1

    def rings(self) -> list[np.ndarray]:
        """The polygons' vertex arrays."""
        return [self.vertices[a:b] for a, b in zip(self.starts[:-1], self.starts[1:],
                                                   strict=True)]

    def subset(self, indices) -> PolygonSet:
        """The polygons ``indices`` (in that order)."""
        rings = self.rings()
        return PolygonSet.of([rings[i] for i in indices])


@nb.njit(cache=True, inline="always")
def _edge_closest_squared(px, py, ax, ay, bx, by):
    """Closest point of the segment ``[a, b]`` to ``p`` and its squared distance."""
    ex = bx - ax
    ey = by - ay
    ee = ex * ex + ey * ey
    s = 0.0
    if ee > 0.0:
        s = min(max(((px - ax) * ex + (py - ay) * ey) / ee, 0.0), 1.0)
    cx = ax + s * ex
    cy = ay + s * ey
    dx = px - cx
    dy = py - cy
    return dx * dx + dy * dy, cx, cy


@nb.njit(cache=True, inline="always")
def _edge_closest(px, py, ax, ay, bx, by):
    """Closest point of the segment ``[a, b]`` to ``p`` and its distance."""
    d2, cx, cy = _edge_closest_squared(px, py, ax, ay, bx, by)
    return np.sqrt(d2), cx, cy


@nb.njit(cache=True, inline="always")
def _polygon_scan(px, py, vertices, lo, hi, rooted):
    """``(inside, least edge distance, its closest point x, y)`` of ``p`` and polygon ``lo:hi``.

    ``inside`` is the even-odd rule's; the distance is the least squared one, or with
    ``rooted`` the least of each edge's distance (the first edge attaining it gives the
    point). Inlined into its two callers, so that each compiles its own loop with ``rooted``
    a constant (called per polygon, a shared one branched on it at every edge).
    """
    best = np.inf
    cx = cy = 0.0
    inside = False
    j = hi - 1
    for i in range(lo, hi):
        ax, ay = vertices[j, 0], vertices[j, 1]
        bx, by = vertices[i, 0], vertices[i, 1]
        if (ay > py) != (by > py) and px < ax + (py - ay) * (bx - ax) / (by - ay):
            inside = not inside
        d, qx, qy = _edge_closest_squared(px, py, ax, ay, bx, by)
        if rooted:
            d = np.sqrt(d)
        if d < best:
            best, cx, cy = d, qx, qy
        j = i
    return inside, best, cx, cy


@nb.njit(cache=True)
def point_polygon_closest(px, py, vertices, lo, hi):
    """``(signed distance, closest boundary point x, y)`` of ``p`` to polygon ``lo:hi``."""
    inside, best, cx, cy = _polygon_scan(px, py, vertices, lo, hi, True)
    return (-best if inside and best > 0.0 else best), cx, cy


@nb.njit(cache=True)
def point_polygon_distance(px, py, vertices, lo, hi):
    """Signed distance of ``p`` to polygon ``lo:hi`` (negative inside, 0 on the boundary).

    The value of :func:`point_polygon_closest`, bit for bit, with one square root instead of
    one per edge: the least squared edge distance is taken first, and as the square root is
    correctly rounded and monotone, the root of the least is the least of the roots. (The
    clearance's hot path: the RRT calls it for every polygon near every propagated state.)
    """
    inside, best, _, _ = _polygon_scan(px, py, vertices, lo, hi, False)
    best = np.sqrt(best)
    return -best if inside and best > 0.0 else best


@nb.njit(cache=True)
def _point_gradient(px, py, d, cx, cy):
    """Gradient of the signed distance ``d`` at ``p`` with closest boundary point ``c``."""
    if d == 0.0:
        return 0.0, 0.0
    r = abs(d)
    sign = 1.0 if d > 0.0 else -1.0
    return sign * (px - cx) / r, sign * (py - cy) / r


@nb.njit(cache=True)
def _cross(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@nb.njit(cache=True)
def _contacts(ax, ay, bx, by, ux, uy, vx, vy, out, n):
    """Append to ``out[n:]`` the parameters on ``[a, b]`` where it meets edge ``[u, v]``."""
    ex, ey = bx - ax, by - ay
    fx, fy = vx - ux, vy - uy
    den = ex * fy - ey * fx
    wx, wy = ux - ax, uy - ay
    ee = ex * ex + ey * ey
    if den != 0.0:
        s = (wx * fy - wy * fx) / den
        t = (wx * ey - wy * ex) / den
        if 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0:
            out[n] = s
            n += 1
    elif ee > 0.0 and _cross(ax, ay, bx, by, ux, uy) == 0.0:
        # collinear: the overlap's ends, where they lie on [a, b]
        for qx, qy in ((ux, uy), (vx, vy)):
            s = ((qx - ax) * ex + (qy - ay) * ey) / ee
            if 0.0 <= s <= 1.0:
                out[n] = s
                n += 1
    return n


@nb.njit(cache=True)
def _segments_distance(ax, ay, bx, by, ux, uy, vx, vy):
    """Distance of segments ``[a, b]`` and ``[u, v]``, and the parameter on ``[a, b]`` and
    the point of ``[u, v]`` where it is attained (0 when they meet)."""
    d1 = _cross(ax, ay, bx, by, ux, uy)
    d2 = _cross(ax, ay, bx, by, vx, vy)
    d3 = _cross(ux, uy, vx, vy, ax, ay)
    d4 = _cross(ux, uy, vx, vy, bx, by)
    if ((d1 > 0.0 and d2 < 0.0) or (d1 < 0.0 and d2 > 0.0)) and (
            (d3 > 0.0 and d4 < 0.0) or (d3 < 0.0 and d4 > 0.0)):
        return 0.0, 0.0, ux, uy
    best, s_best, qx_best, qy_best = np.inf, 0.0, ux, uy
    for k in range(2):
        px, py = (ax, ay) if k == 0 else (bx, by)
        d, qx, qy = _edge_closest(px, py, ux, uy, vx, vy)
        if d < best:
            best, s_best, qx_best, qy_best = d, float(k), qx, qy
    ex, ey = bx - ax, by - ay
    for k in range(2):
        qx, qy = (ux, uy) if k == 0 else (vx, vy)
        d, cx, cy = _edge_closest(qx, qy, ax, ay, bx, by)
        if d < best:
            ee = ex * ex + ey * ey
            s = ((cx - ax) * ex + (cy - ay) * ey) / ee if ee > 0.0 else 0.0
            best, s_best, qx_best, qy_best = d, s, qx, qy
    return best, s_best, qx_best, qy_best


@nb.njit(cache=True)
def segment_polygon_term(ax, ay, bx, by, vertices, lo, hi, sign):
    """Least of ``sign·(signed distance)`` over the segment ``[a, b]`` to polygon ``lo:hi``.

    ``sign = 1`` for an obstacle (positive outside), ``-1`` for a region that must hold the
    segment (the workspace, the goal). Returns ``(value, s, gx, gy)``: the value, the
    parameter of the segment point it is taken at, and the gradient of ``sign·distance``
    there with respect to that point (see the module's note on exactness).
    """
    best, s_best, qx, qy = np.inf, 0.0, 0.0, 0.0
    j = hi - 1
    for i in range(lo, hi):
        d, s, ux, uy = _segments_distance(ax, ay, bx, by, vertices[j, 0], vertices[j, 1],
                                          vertices[i, 0], vertices[i, 1])
        if d < best:
            best, s_best, qx, qy = d, s, ux, uy
        j = i
    if best > 0.0:
        d, cx, cy = point_polygon_closest(ax, ay, vertices, lo, hi)
        if sign * d > 0.0:  # the segment lies on the good side: the edge distance is exact
            px, py = ax + s_best * (bx - ax), ay + s_best * (by - ay)
            return best, s_best, (px - qx) / best, (py - qy) / best
        d2, c2x, c2y = point_polygon_closest(bx, by, vertices, lo, hi)
        if sign * d2 < sign * d:
            gx, gy = _point_gradient(bx, by, d2, c2x, c2y)
            return sign * d2, 1.0, sign * gx, sign * gy
        gx, gy = _point_gradient(ax, ay, d, cx, cy)
        return sign * d, 0.0, sign * gx, sign * gy
    # The segment meets the boundary: test its ends and the midpoints of its pieces.
    params = np.empty(2 * (hi - lo) + 2)
    params[0], params[1] = 0.0, 1.0
    n = 2
    j = hi - 1
    for i in range(lo, hi):
        n = _contacts(ax, ay, bx, by, vertices[j, 0], vertices[j, 1], vertices[i, 0],
                      vertices[i, 1], params, n)
        j = i
    params = np.sort(params[:n])
    value, s_value, gx, gy = 0.0, s_best, 0.0, 0.0
    for k in range(2 * n - 1):
        s = params[k // 2] if k % 2 == 0 else 0.5 * (params[k // 2] + params[k // 2 + 1])
        px, py = ax + s * (bx - ax), ay + s * (by - ay)
        d, cx, cy = point_polygon_closest(px, py, vertices, lo, hi)
        if sign * d < value:
            value, s_value = sign * d, s
            gx, gy = _point_gradient(px, py, d, cx, cy)
            gx, gy = sign * gx, sign * gy
    return value, s_value, gx, gy


@nb.njit(cache=True, inline="always")
def point_polygons_clearance(px, py, c, cap, vertices, starts, bounds):
    """``min(c, least signed distance of p to the polygons)`` where that is below ``cap``,
    else a value ``>= cap``.

    A polygon whose bounding disc lies farther than ``min(c, cap)`` and the polygons seen so
    far is skipped: its distance is at least that. The test compares squares, ``||p - c||² >
    (R + max(bound, 0))²`` (no square root: on 20 polygons the point clearance took 91 ns
    with one root per polygon, 63 ns without, as the circle world's 20 circles), which
    implies ``||p - c|| - R > max(bound, 0)`` up to rounding of the order of 1e-16 relative,
    as the root's own rounding was. With ``cap = inf`` the value is exact; a
    caller that only asks whether the clearance reaches ``r`` passes ``cap = r`` and gets the
    same answer while skipping nearly every polygon.
    """
    bound = min(c, cap)
    for i in range(starts.shape[0] - 1):
        dx = px - bounds[i, 0]
        dy = py - bounds[i, 1]
        reach = bounds[i, 2] + max(bound, 0.0)
        if dx * dx + dy * dy > reach * reach:
            continue
        d = point_polygon_distance(px, py, vertices, starts[i], starts[i + 1])
        if d < c:
            c = d
            bound = min(bound, d)
    return c


@nb.njit(cache=True, inline="always")
def segment_polygons_clearance(ax, ay, bx, by, c, cap, vertices, starts, bounds):
    """:func:`point_polygons_clearance` of the segment ``[a, b]``."""
    ex = bx - ax
    ey = by - ay
    ee = ex * ex + ey * ey
    bound = min(c, cap)
    for i in range(starts.shape[0] - 1):
        s = 0.0
        if ee > 0.0:
            s = min(max(((bounds[i, 0] - ax) * ex + (bounds[i, 1] - ay) * ey) / ee, 0.0), 1.0)
        dx = ax + s * ex - bounds[i, 0]
        dy = ay + s * ey - bounds[i, 1]
        reach = bounds[i, 2] + max(bound, 0.0)
        if dx * dx + dy * dy > reach * reach:
            continue
        d = segment_polygon_term(ax, ay, bx, by, vertices, starts[i], starts[i + 1], 1.0)[0]
        if d < c:
            c = d
            bound = min(bound, d)
    return c


@nb.njit(cache=True)
def _terms_batch(a, b, vertices, starts, sign):
    n, k = a.shape[0], starts.shape[0] - 1
    values = np.empty((n, k))
    grad_a = np.empty((n, k, 2))
    grad_b = np.empty((n, k, 2))
    for r in range(n):
        for i in range(k):
            v, s, gx, gy = segment_polygon_term(a[r, 0], a[r, 1], b[r, 0], b[r, 1], vertices,
                                                starts[i], starts[i + 1], sign)
            values[r, i] = v
            grad_a[r, i, 0], grad_a[r, i, 1] = (1.0 - s) * gx, (1.0 - s) * gy
            grad_b[r, i, 0], grad_b[r, i, 1] = s * gx, s * gy
    return values, grad_a, grad_b


def polygon_terms(starts, ends, polygons: PolygonSet, sign: float = 1.0):
    """Per-polygon least signed distances of segments, with gradients for both ends.

    ``sign`` as in :func:`segment_polygon_term` (1: obstacles, -1: a region holding the
    segments). A point is the segment with equal ends (its gradient is all on the start).

    Returns
    -------
    values : numpy.ndarray, shape (N, P)
    grad_start, grad_end : numpy.ndarray, shape (N, P, 2)
        The gradient at the segment point the value is taken at, split between the ends in
        proportion ``1 - s`` and ``s`` of where that point lies (Danskin's theorem).
    """
    a = np.ascontiguousarray(starts, dtype=np.float64).reshape(-1, 2)
    b = np.ascontiguousarray(ends, dtype=np.float64).reshape(-1, 2)
    return _terms_batch(a, b, polygons.vertices, polygons.starts, float(sign))
