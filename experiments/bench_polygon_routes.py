"""Two routes to trajopt's polygon clearances, measured: the package's own terms against Drake's.

    OPENBLAS_NUM_THREADS=1 python experiments/bench_polygon_routes.py     # docs/maps.md's figures
    python experiments/bench_polygon_routes.py --problems 10 --points 2000

Issue 25 asks for the better of two ways to give the trajectory optimizer the tube's signed
distance to every polygon, with gradients:

* **ours** (what ships): :func:`cct_drake.polygon_distance.polygon_terms`, the closest edge
  of each polygon with an inside test, compiled (numba) and batched over all the points of a
  constraint group, analytic gradients;
* **drake**: each polygon extruded into prisms registered with a Drake ``SceneGraph``
  (``Convex`` shapes: a convex polygon is one prism, a non-convex one the prisms of its
  constrained Delaunay triangles, from shapely), queried per point with
  ``QueryObject.ComputeSignedDistanceToPoint``, the gradient its ``grad_W`` (the double
  query's: Drake's AutoDiff path skips convex shapes). A polygon's term is the least distance
  over its prisms: exact outside the polygon, the distance to the nearest piece's boundary
  inside a non-convex one (the sign is right; trajopt only needs it near the boundary).

It prints, on :mod:`bench_maps`' world (20 random star-shaped polygons of 3-8 vertices):

1. agreement: the largest difference of the two routes' values and gradients at
   ``--points`` random points outside every obstacle (must be ~1e-12: they compute the same
   function);
2. the CPU time of one evaluation of the terms and gradients of a constraint group's points
   (``--group-points`` points, every polygon), per route: Drake's exact query (every prism
   per point) and with a distance threshold, trajopt's ``active_distance`` (Drake then skips
   the far prisms; :meth:`DrakePolygons.terms`);
3. ``rrt+trajopt`` on ``--problems`` start/goal pairs (tightened by ``--margin``; the ball
   tube of the paper's full-state score, where both routes apply), once with each route
   swapped into the optimizer's clearance terms (Drake's with the threshold, its faster
   form): median CPU seconds per call and problems
   solved. The certificate is the package's in both runs (the plan is re-rolled and checked
   by the shipped clearance), so a route only changes how the optimizer sees the polygons.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import shapely
from bench_maps import polygon_world, problem_pairs, times
from pydrake.geometry import (
    Convex,
    GeometryInstance,
    ProximityProperties,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder

from cct_drake import geometry_terms
from cct_drake.config import parse_config
from cct_drake.dynamics import Dubins
from cct_drake.planners.trajopt_options import TrajoptOptions
from cct_drake.polygon_distance import PolygonSet, polygon_terms
from cct_drake.workflows import build


def convex_pieces(ring: np.ndarray) -> list[np.ndarray]:
    """The polygon itself if convex, else its constrained Delaunay triangles (shapely)."""
    polygon = shapely.Polygon(ring)
    if polygon.convex_hull.area - polygon.area < 1e-12 * polygon.area:
        return [ring]
    triangles = shapely.constrained_delaunay_triangles(polygon)
    return [np.asarray(t.exterior.coords)[:3] for t in shapely.get_parts(triangles)]


def _prism_obj(piece: np.ndarray, folder: Path, name: str) -> str:
    """A Wavefront OBJ of the prism ``piece × [-1, 1]`` (Drake's ``Convex`` takes its hull)."""
    lines = [f"v {x} {y} {z}" for z in (-1.0, 1.0) for x, y in piece]
    k = len(piece)
    lines.append("f " + " ".join(str(i + 1) for i in reversed(range(k))))
    lines.append("f " + " ".join(str(k + i + 1) for i in range(k)))
    lines += [f"f {i + 1} {(i + 1) % k + 1} {k + (i + 1) % k + 1} {k + i + 1}" for i in range(k)]
    path = folder / f"{name}.obj"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


class DrakePolygons:
    """The polygons as Drake prisms, and the per-polygon signed distances of points."""

    def __init__(self, rings: list[np.ndarray]):
        self._folder = tempfile.TemporaryDirectory()
        builder = DiagramBuilder()
        scene = builder.AddSystem(SceneGraph())
        source = scene.RegisterSource("world")
        self.owner = {}  # GeometryId -> polygon index
        self.index = {}  # polygon vertices (bytes) -> polygon index
        for i, ring in enumerate(rings):
            self.index[np.ascontiguousarray(ring).tobytes()] = i
            for j, piece in enumerate(convex_pieces(ring)):
                shape = Convex(_prism_obj(piece, Path(self._folder.name), f"p{i}_{j}"))
                instance = GeometryInstance(RigidTransform(), shape, f"p{i}_{j}")
                instance.set_proximity_properties(ProximityProperties())
                self.owner[scene.RegisterAnchoredGeometry(source, instance)] = i
        # The query reads the diagram's context: both must outlive it.
        self._diagram = builder.Build()
        self._context = self._diagram.CreateDefaultContext()
        self._query = scene.get_query_output_port().Eval(
            scene.GetMyContextFromRoot(self._context))
        self.n = len(rings)

    def terms(self, points: np.ndarray, polygons: PolygonSet, threshold: float = np.inf):
        """``polygon_terms``' values and start gradients at ``points`` ``(N, 2)``, by Drake.

        With a finite ``threshold`` Drake skips the prisms farther than it, and a polygon with
        none nearer reads ``threshold`` with a zero gradient: exact below the threshold, a
        lower bound above it, which decides a clearance constraint alike whenever the tube's
        radius is below the threshold (trajopt's ``active_distance`` is such a distance).
        """
        wanted = [self.index[np.ascontiguousarray(
            polygons.vertices[polygons.starts[k]:polygons.starts[k + 1]]).tobytes()]
            for k in range(len(polygons.starts) - 1)]
        column = {p: c for c, p in enumerate(wanted)}
        values = np.full((len(points), len(wanted)), threshold)
        grads = np.zeros((len(points), len(wanted), 2))
        p3 = np.zeros(3)
        for r, point in enumerate(points):
            p3[:2] = point
            for hit in self._query.ComputeSignedDistanceToPoint(p3, threshold):
                c = column.get(self.owner[hit.id_G])
                if c is not None and hit.distance < values[r, c]:
                    values[r, c] = hit.distance
                    grads[r, c] = hit.grad_W[:2]
        return values, grads


def drake_polygon_terms(drake: DrakePolygons, threshold: float):
    """A drop-in for :func:`polygon_terms` on ball tubes (segment ends equal) through Drake,
    with Drake's distance ``threshold`` (:meth:`DrakePolygons.terms`)."""

    def terms(starts, ends, polygons, sign=1.0):
        if sign != 1.0 or not np.array_equal(starts, ends):
            return polygon_terms(starts, ends, polygons, sign)
        values, grads = drake.terms(np.asarray(starts, dtype=float), polygons, threshold)
        return values, grads, np.zeros_like(grads)

    return terms


def agreement(drake: DrakePolygons, rings, n_points: int, rng) -> tuple[float, float]:
    """Largest value and gradient differences of the routes at free random points."""
    union = shapely.union_all([shapely.Polygon(r) for r in rings])
    points = []
    while len(points) < n_points:
        p = rng.uniform(0.0, 25.0, size=2)
        if not union.contains(shapely.Point(p)):
            points.append(p)
    points = np.array(points)
    ours_v, ours_g, _ = polygon_terms(points, points, PolygonSet.of(rings))
    theirs_v, theirs_g = drake.terms(points, PolygonSet.of(rings))
    return float(np.abs(ours_v - theirs_v).max()), float(np.abs(ours_g - theirs_g).max())


def evaluation_times(drake: DrakePolygons, rings, n_points: int, rng, threshold: float,
                     repeats: int = 20):
    """CPU seconds of one evaluation of ``n_points`` points' terms, per route (medians): ours,
    Drake's exact one and Drake's with ``threshold``."""
    points = rng.uniform(0.0, 25.0, size=(n_points, 2))
    polygons = PolygonSet.of(rings)
    out = {}
    for name, fn in (("ours", lambda: polygon_terms(points, points, polygons)),
                     ("drake", lambda: drake.terms(points, polygons)),
                     ("drake, threshold", lambda: drake.terms(points, polygons, threshold))):
        fn()
        spent = []
        for _ in range(repeats):
            start = time.thread_time()
            fn()
            spent.append(time.thread_time() - start)
        out[name] = float(np.median(spent))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=30)
    parser.add_argument("--points", type=int, default=2000)
    parser.add_argument("--group-points", type=int, default=100)
    parser.add_argument("--margin", type=float, default=0.5)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    world = polygon_world()
    rings = [o.as_array() for o in world.obstacles]
    drake = DrakePolygons(rings)
    pieces = sum(len(convex_pieces(r)) for r in rings)
    print(f"world: {len(rings)} polygons, {pieces} Drake prisms "
          f"({sum(len(convex_pieces(r)) > 1 for r in rings)} polygons non-convex)")
    dv, dg = agreement(drake, rings, args.points, rng)
    print(f"agreement at {args.points} free points: values {dv:.1e}, gradients {dg:.1e}")
    threshold = TrajoptOptions.active_distance
    spent = evaluation_times(drake, rings, args.group_points, rng, threshold)
    print(f"one evaluation of {args.group_points} points x {len(rings)} polygons: ours "
          f"{1e3 * spent['ours']:.3f} ms, drake {1e3 * spent['drake']:.3f} ms "
          f"({spent['drake'] / spent['ours']:.0f}x), drake with threshold {threshold:g} "
          f"{1e3 * spent['drake, threshold']:.3f} ms "
          f"({spent['drake, threshold'] / spent['ours']:.0f}x)")

    car = Dubins()
    problems = [p[0] for p in problem_pairs([world], args.problems, car)]
    cfg = parse_config({"system": {"name": "dubins", "betas": [0.05]}})
    planner = build.make_planner(cfg.planner_named("rrt+trajopt"), car)
    times(planner, problems[:2], args.margin)  # warm up: compiled RRT, solver loaded
    results = {}
    shipped = geometry_terms.polygon_terms
    routes = (("ours", shipped),
              (f"drake (threshold {threshold:g})", drake_polygon_terms(drake, threshold)))
    for name, terms in routes:
        geometry_terms.polygon_terms = terms
        try:
            results[name] = times(planner, problems, args.margin)
        finally:
            geometry_terms.polygon_terms = shipped
    for name, t in results.items():
        print(f"rrt+trajopt, {name} terms: median {np.nanmedian(t):.3f} s CPU per call, "
              f"solved {int(np.sum(~np.isnan(t)))}/{len(t)}")
    ours, theirs = results.values()
    print(f"drake over ours, median: {np.nanmedian(theirs) / np.nanmedian(ours):.2f}x")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
