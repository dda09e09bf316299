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


def test_capsule_tube_clearance_matches_shapely():
    # A tube reaching back and forward along the displacement from the start: its clearance
    # plus its radius is the distance from the segment to the free set's boundary when the
    # segment is free, and the goal's is that of the segment's worse end.
    from shapely.geometry import LineString

    rng = np.random.default_rng(2)
    ws = np.array([0.0, 0.0, 25.0, 25.0])
    circles = np.column_stack([rng.uniform(0, 25, (5, 2)), rng.uniform(1, 3, 5)])
    start = np.array([3.0, 4.0])
    points = rng.uniform(0, 25, (300, 2))
    offset, slope, back, front = 0.05, 0.02, 0.3, 0.1
    ours = geometry.tube_free_clearance(points, start, (offset, slope, back, front), ws,
                                        circles)
    radius = offset + slope * np.linalg.norm(points - start, axis=1)
    region = box(*ws)
    for cx, cy, r in circles:
        region = region.difference(Point(cx, cy).buffer(r, quad_segs=512))
    checked = 0
    for p, got, rad in zip(points, ours, radius, strict=True):
        seg = LineString([p - back * (p - start), p + front * (p - start)])
        if region.contains(seg):
            np.testing.assert_allclose(got + rad, region.boundary.distance(seg), atol=1e-4)
            checked += 1
        else:
            assert got + rad <= 1e-4
    assert checked > 50
    goal = np.array([12.0, 12.0, 6.0])
    got = geometry.tube_goal_clearance(points, start, (offset, slope, back, front), goal)
    ends = [points - back * (points - start), points + front * (points - start)]
    worse = np.minimum(*(goal[2] - np.linalg.norm(e - goal[:2], axis=1) for e in ends))
    np.testing.assert_allclose(got, worse - radius, atol=1e-12)
