import numpy as np
from shapely.geometry import Point, box

from cct_drake import geometry


def _shapely_free_clearance(points, ws, circles):
    """Distance to the complement of (box minus discs), negative outside, via shapely."""
    region = box(*ws)
    for cx, cy, r in circles:
        region = region.difference(Point(cx, cy).buffer(r, quad_segs=512))
    out = []
    for p in points:
        pt = Point(p)
        out.append(region.boundary.distance(pt) if region.contains(pt) else -1.0)
    return np.array(out)


def test_free_clearance_matches_shapely():
    rng = np.random.default_rng(0)
    ws = np.array([0.0, 0.0, 25.0, 25.0])
    circles = np.column_stack([rng.uniform(0, 25, (5, 2)), rng.uniform(1, 3, 5)])
    points = rng.uniform(-2, 27, (400, 2))
    ours = geometry.free_clearance(points, ws, circles)
    ref = _shapely_free_clearance(points, ws, circles)
    free = ref >= 0
    assert free.sum() > 100
    # Polygonised discs are accurate to about r * (1 - cos(pi / 2048)) < 1e-5.
    np.testing.assert_allclose(ours[free], ref[free], atol=1e-4)
    assert np.all(ours[~free] <= 1e-4)


def test_goal_clearance_matches_shapely():
    rng = np.random.default_rng(1)
    goal = np.array([10.0, 12.0, 5.0])
    disc = Point(10.0, 12.0).buffer(5.0, quad_segs=512)
    points = rng.uniform(0, 25, (300, 2))
    ours = geometry.goal_clearance(points, goal)
    inside = np.array([disc.contains(Point(p)) for p in points])
    np.testing.assert_array_equal(ours > 0, inside)
    dist = np.array([disc.exterior.distance(Point(p)) for p in points])
    np.testing.assert_allclose(np.abs(ours), dist, atol=1e-4)


def test_terms_are_consistent_with_clearance_and_have_correct_gradients():
    rng = np.random.default_rng(2)
    ws = np.array([0.0, 0.0, 25.0, 25.0])
    circles = np.array([[5.0, 5.0, 2.0], [15.0, 10.0, 1.5]])
    points = rng.uniform(1, 24, (50, 2))
    values, grads = geometry.free_clearance_terms(points, ws, circles)
    np.testing.assert_allclose(values.min(axis=1),
                               geometry.free_clearance(points, ws, circles), atol=1e-12)
    h = 1e-6
    for axis in range(2):
        step = np.zeros(2)
        step[axis] = h
        fd = (geometry.free_clearance_terms(points + step, ws, circles)[0]
              - geometry.free_clearance_terms(points - step, ws, circles)[0]) / (2 * h)
        np.testing.assert_allclose(grads[..., axis], fd, atol=1e-6)


def test_shapes_are_preserved():
    pts = np.zeros((4, 3, 2)) + 5.0
    assert geometry.free_clearance(pts, [0, 0, 10, 10], np.zeros((0, 3))).shape == (4, 3)
