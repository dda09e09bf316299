"""Per-shape clearance terms with their gradients, for the trajectory optimizer.

The smooth-optimiser form of :mod:`cct_drake.geometry`'s one clearance function (which
re-exports these): the free clearance of a tube is the least of these terms, so the optimizer
bounds every term below instead of the non-smooth minimum. Circles and walls are closed forms
in numpy; polygons come from the compiled closest-feature terms of
:mod:`cct_drake.polygon_distance`, which evaluate the same distances as the RRT's checks.
"""

from __future__ import annotations

import numpy as np

from cct_drake.polygon_distance import PolygonSet, polygon_terms


def _as_points(points) -> tuple[np.ndarray, tuple[int, ...]]:
    pts = np.ascontiguousarray(points, dtype=np.float64)
    if pts.shape[-1] != 2:
        raise ValueError(f"points must have a last axis of size 2, got shape {pts.shape}")
    return pts.reshape(-1, 2), pts.shape[:-1]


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


def clearance_terms(points, start, tube, box, circles, polygons=None,
                    region=None) -> tuple[np.ndarray, np.ndarray]:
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
    box, circles, polygons, region
        As for :func:`free_clearance`.

    Returns
    -------
    values : numpy.ndarray, shape (N, 4 + k + P [+ 1])
        Four wall terms, one per circle, one per polygon (its least signed distance,
        :func:`~cct_drake.polygon_distance.polygon_terms`), and one for the workspace polygon
        when there is one, in workspace units.
    gradients : numpy.ndarray, shape (N, 4 + k + P [+ 1], 2)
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
    if (polygons is not None and len(polygons)) or region is not None:
        more, more_grads = _polygon_columns(pts - back * delta, pts + front * delta, back, front,
                                            polygons, region)
        values = np.concatenate([values, more], axis=1)
        grads = np.concatenate([grads, more_grads], axis=1)
    if np.any(slopes > 0):
        dist = np.maximum(np.linalg.norm(delta, axis=1, keepdims=True), 1e-12)
        values = values - slopes * dist
        grads = grads - (slopes * delta / dist)[:, None, :]
    return values, grads


def _polygon_columns(a, b, back, front, polygons, region):
    """The polygon obstacles' terms, then the workspace polygon's, of the tubes' segments
    ``[a, b]``, and their gradients with respect to the positions (as in
    :func:`clearance_terms`)."""
    sets = [] if polygons is None else [(polygons, 1.0)]
    if region is not None:
        sets.append((PolygonSet.of([region]), -1.0))
    parts = [polygon_terms(a, b, shapes, sign) for shapes, sign in sets]
    values = np.concatenate([v for v, _, _ in parts], axis=1)
    grads = np.concatenate([(1.0 - back)[..., None] * ga + (1.0 + front)[..., None] * gb
                            for _, ga, gb in parts], axis=1)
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


def goal_region_term(point, start, tube, region) -> tuple[float, np.ndarray]:
    """The goal clearance of the tube at one position for a polygon goal, and its gradient.

    The polygon counterpart of :func:`goal_reach`: the least inside distance of the tube's
    segment to the goal polygon ``region`` ``(G, 2)`` less the growing part ``slope·||δ||``
    of the radius (the offset stays in the bound, as in :func:`clearance_terms`); the tube
    lies in the goal exactly when this is ``>= offset``.

    Returns
    -------
    value : float
    gradient : numpy.ndarray, shape (2,)
        With respect to the position.
    """
    values, grads = clearance_terms(np.asarray(point, dtype=float)[None], start,
                                    tuple(np.atleast_1d(part) for part in tube),
                                    [-np.inf, -np.inf, np.inf, np.inf], np.zeros((0, 3)),
                                    region=region)
    return float(values[0, -1]), grads[0, -1]
