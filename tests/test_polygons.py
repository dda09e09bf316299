"""Polygon signed distances against shapely: points, segments, worlds, gradients."""

import numpy as np
import pytest
import shapely

from cct_drake import geometry
from cct_drake.polygon_distance import (
    PolygonSet,
    point_polygon_closest,
    point_polygon_distance,
    polygon_terms,
)
from cct_drake.problems import Circle, PlanningProblem, Polygon, Workspace, random_polygon
from cct_drake.tube import Tube

TOL = 1e-9


def _random_rings(rng, n):
    """Star-shaped (mostly non-convex) rings and convex hulls of random points."""
    rings = []
    for i in range(n):
        if i % 3 == 2:
            pts = rng.uniform(-3, 3, size=(8, 2))
            hull = shapely.MultiPoint(pts).convex_hull
            rings.append(np.asarray(hull.exterior.coords)[:-1])
        else:
            rings.append(random_polygon(rng, rng.uniform(-1, 1, 2), (3, 9), (1.0, 3.0))
                         .as_array())
    return rings


def _signed(poly: shapely.Polygon, point) -> float:
    p = shapely.Point(point)
    d = poly.exterior.distance(p)
    return -d if poly.contains(p) else d


def _probe_points(rng, ring):
    """Random points, the vertices and points on the edges."""
    s = rng.uniform(size=(len(ring), 1))
    on_edges = ring + s * (np.roll(ring, -1, axis=0) - ring)
    return np.concatenate([rng.uniform(-4, 4, size=(40, 2)), ring, on_edges])


def test_point_signed_distance_matches_shapely():
    rng = np.random.default_rng(1)
    for ring in _random_rings(rng, 30):
        poly = shapely.Polygon(ring)
        assert poly.is_valid
        points = _probe_points(rng, ring)
        ours = -geometry.goal_clearance(points, [0, 0, 1], goal_region=ring)
        theirs = np.array([_signed(poly, p) for p in points])
        np.testing.assert_allclose(ours, theirs, atol=TOL, rtol=0)
        assert np.all(np.abs(ours[-2 * len(ring):]) < TOL)  # vertices and edge points: 0


def test_point_distance_is_the_closest_features_bit_for_bit():
    """The one-root distance (the clearance's) equals the closest-feature form's value."""
    rng = np.random.default_rng(7)
    for ring in _random_rings(rng, 9):
        for p in _probe_points(rng, ring):
            assert (point_polygon_distance(p[0], p[1], ring, 0, len(ring))
                    == point_polygon_closest(p[0], p[1], ring, 0, len(ring))[0])


def _segments(rng, ring):
    a = rng.uniform(-4, 4, size=(60, 2))
    b = a + rng.normal(scale=rng.choice([0.3, 2.0]), size=a.shape)
    # segments starting at a vertex, along an edge, and through a vertex
    nxt = np.roll(ring, -1, axis=0)
    a = np.concatenate([a, ring, ring, ring - (nxt - ring)])
    b = np.concatenate([b, ring + np.array([0.7, 0.3]), 0.5 * (ring + nxt), nxt])
    return a, b


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_segment_least_distance_matches_shapely(sign):
    """Exact where positive; negative exactly when the segment enters the bad side."""
    rng = np.random.default_rng(2)
    for ring in _random_rings(rng, 20):
        poly = shapely.Polygon(ring)
        a, b = _segments(rng, ring)
        values, _, _ = polygon_terms(a, b, PolygonSet.of([ring]), sign)
        for (pa, pb), v in zip(zip(a, b, strict=True), values[:, 0], strict=True):
            line = shapely.LineString([pa, pb])
            if sign > 0:
                touches = line.intersects(poly)
                bad = line.relate_pattern(poly, "T********")
                clear = line.distance(poly)
            else:
                touches = line.intersects(poly.exterior) or not poly.covers(line)
                bad = not poly.covers(line)
                clear = line.distance(poly.exterior)
            if not touches:
                assert v == pytest.approx(clear, abs=TOL)
            else:
                assert v <= TOL
                assert (v < -TOL) == bad or abs(v) < 1e-6


def test_world_clearance_is_least_term_of_shapely_shapes():
    """Box, circles, polygon obstacles and a non-convex workspace polygon together."""
    rng = np.random.default_rng(3)
    region = np.array([[-5, -5], [5, -5], [5, 5], [0, 1], [-5, 5]], dtype=float)
    rings = _random_rings(rng, 6)
    circles = np.array([[2.0, -2.0, 0.7], [-3.0, 0.0, 0.5]])
    box = np.array([-5.0, -5.0, 5.0, 5.0])
    points = np.concatenate([rng.uniform(-5, 5, size=(300, 2)), region])
    ours = geometry.free_clearance(points, box, circles, PolygonSet.of(rings), region)
    shapes = [shapely.Polygon(r) for r in rings]
    outline = shapely.Polygon(region)
    for p, v in zip(points, ours, strict=True):
        q = shapely.Point(p)
        terms = [min(p[0] - box[0], p[1] - box[1], box[2] - p[0], box[3] - p[1]),
                 -_signed(outline, p), *(_signed(s, p) for s in shapes),
                 *(np.hypot(*(p - c[:2])) - c[2] for c in circles)]
        assert v == pytest.approx(min(terms), abs=TOL)
        free = outline.covers(q) and not any(s.contains(q) for s in shapes)
        if abs(v) > TOL:
            assert (v > 0) == (free and all(np.hypot(*(p - c[:2])) > c[2] for c in circles))


def test_far_polygons_skipped_exactly():
    """The bounding-disc skip changes no value: one polygon at a time equals all together."""
    rng = np.random.default_rng(4)
    rings = [r + rng.uniform(-20, 20, 2) for r in _random_rings(rng, 12)]
    points = rng.uniform(-25, 25, size=(500, 2))
    box = np.array([-30.0, -30.0, 30.0, 30.0])
    together = geometry.free_clearance(points, box, np.zeros((0, 3)), PolygonSet.of(rings))
    alone = np.min([geometry.free_clearance(points, box, np.zeros((0, 3)), PolygonSet.of([r]))
                    for r in rings], axis=0)
    np.testing.assert_array_equal(together, alone)


@pytest.mark.parametrize("front", [0.0, 0.4])
def test_capped_clearance_decides_as_the_exact_one(front):
    """The planners' clearance (``cap = 0``: far polygons skipped by the squared bounding-disc
    test) says ``>= 0`` exactly where the exact value does, and equals it below 0; points
    and capsules (``front > 0``) near, on and inside random polygons."""
    rng = np.random.default_rng(9)
    rings = [r + rng.uniform(-15, 15, 2) for r in _random_rings(rng, 15)]
    world = (np.array([-20.0, -20.0, 20.0, 20.0]), np.zeros((0, 3)), *PolygonSet.of(rings),
             np.zeros((0, 2)))
    points = np.concatenate([rng.uniform(-19, 19, size=(3000, 2))]
                            + [_probe_points(rng, r) for r in rings])
    for p in points:
        radius = rng.uniform(0.0, 1.5)
        args = (p[0], p[1], 0.0, 0.0, radius, 0.0, 0.0, front, *world)
        capped = geometry.point_tube_free_clearance(*args, 0.0)
        exact = geometry.point_tube_free_clearance(*args, np.inf)
        assert (capped >= 0.0) == (exact >= 0.0)
        if exact < 0.0:
            assert capped == exact


def test_capsule_tube_uses_exact_segment_clearance():
    """A capsule tube's free clearance on a polygon world is shapely's buffered check."""
    rng = np.random.default_rng(5)
    ring = np.array([[4, 4], [8, 4], [8, 8], [6, 5], [4, 8]], dtype=float)
    problem = PlanningProblem(Workspace(0, 0, 12, 12), (Polygon(tuple(map(tuple, ring))),),
                              np.array([1.0, 1.0, 0.0]), Circle((10.0, 10.0), 1.5), 10)
    tube = Tube(0.3, 0.0, 0.2, 0.1)
    tight = problem.tightened(tube)
    points = rng.uniform(0.5, 11.5, size=(200, 2))
    clear = tight.free_clearance(points, steps=1)
    a, b = tight.tube_ends(points, steps=1)
    poly = shapely.Polygon(ring)
    for pa, pb, c in zip(a, b, clear, strict=True):
        capsule = shapely.LineString([pa, pb]).buffer(0.3, quad_segs=64)
        box_ok = shapely.box(0, 0, 12, 12).contains(capsule)
        if abs(c) > 1e-3:
            assert (c > 0) == (box_ok and not capsule.intersects(poly))


def test_polygon_term_gradients_match_finite_differences():
    rng = np.random.default_rng(6)
    rings = _random_rings(rng, 5)
    polygons = PolygonSet.of(rings)
    problem_tube = Tube(np.full(50, 0.2), np.full(50, 0.05), np.full(50, 0.1), np.full(50, 0.2))
    points = rng.uniform(-4, 4, size=(50, 2))
    start = np.array([-4.5, -4.5])
    box = [-10, -10, 10, 10]

    def terms(p):
        return geometry.clearance_terms(p, start, problem_tube, box, np.zeros((0, 3)),
                                        polygons, rings[0] * 3)

    _, grads = terms(points)
    h = 1e-6
    for axis in range(2):
        step = np.zeros(2)
        step[axis] = h
        fd = (terms(points + step)[0] - terms(points - step)[0]) / (2 * h)
        smooth = np.abs(fd - grads[..., axis]) < 1e-4
        # the least distance is not differentiable where two features tie: allow a few kinks
        assert smooth.mean() > 0.97


def test_polygon_set_validation_and_layout():
    rings = [np.array([[0, 0], [1, 0], [0, 1]]), np.array([[2, 2], [3, 2], [3, 3], [2, 3]])]
    s = PolygonSet.of(rings)
    assert len(s) == 2 and s.starts.tolist() == [0, 3, 7]
    np.testing.assert_array_equal(s.subset([1]).vertices, rings[1])
    with pytest.raises(ValueError, match="at least 3"):
        Polygon(((0, 0), (1, 1)))
