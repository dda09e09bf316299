"""Worlds from files and config: GeoJSON and WKT maps, inline obstacles, checked with shapely.

A *world* (:class:`World`) is a workspace, the obstacles every problem on it has, and
optionally a fixed goal. It comes from

* a GeoJSON file (``.geojson`` / ``.json``): a ``FeatureCollection`` whose features carry a
  ``role`` property, ``workspace`` (one Polygon; its holes, if any, are obstacles),
  ``obstacle`` (Polygons, MultiPolygons, or a
  Point with a ``radius`` property: a circle) or ``goal`` (at most one Polygon, or a Point
  with a ``radius``); an optional ``name`` property names the feature in errors;
* a WKT file (any other suffix): one feature per line, ``ROLE: WKT`` (``workspace:
  POLYGON ((...))``), blank lines and lines starting with ``#`` ignored;
* a ROS ``map_server`` occupancy grid (``.yaml`` / ``.yml``: the map YAML and its PGM or PNG
  image),
  polygonised by :mod:`cct_drake.occupancy_grid`;
* a config's inline list ``problems.obstacles: [{polygon: [[x, y], ...]}, {circle: [cx, cy,
  r]}]``.

Every feature is checked (:func:`~cct_drake.world.check_world`, re-exported here with the
:class:`World` and :class:`MapError`) and a bad one is a one-line :class:`MapError` naming
it: fewer than 3 vertices, a self-intersecting (invalid) polygon, an obstacle or goal with
holes, an obstacle not
inside the workspace, no free space left, a goal outside the workspace or wholly inside
obstacles. An axis-aligned rectangular workspace is the plain box
(the planners' fastest path); any other outline is a workspace polygon.
"""

from __future__ import annotations

import json
from pathlib import Path

import shapely
from shapely import wkt as shapely_wkt

from cct_drake.occupancy_grid import load_occupancy_map
from cct_drake.problems import ProblemDistribution
from cct_drake.shapes import Circle, Polygon
from cct_drake.world import (
    MapError,
    World,
    check_world,
    finite_number,
    free_area,
    polygon_of_ring,
    read_map_text,
    workspace_of_outline,
)

__all__ = ["MapError", "World", "check_world", "free_area", "inline_obstacles",
           "is_occupancy_map", "load_map", "map_distribution"]
"""The readers, and the world they return with its checks (from :mod:`cct_drake.world`)."""

ROLES = ("workspace", "obstacle", "goal")


def _from_geometry(geometry, name: str, radius=None) -> list[Circle | Polygon]:
    """The shapes of one shapely geometry (a MultiPolygon gives several)."""
    if geometry.geom_type == "Point":
        if radius is None or not finite_number(radius, f"{name}: radius") > 0:
            raise MapError(f"{name}: a point feature needs a positive 'radius' (a circle)")
        return [Circle((geometry.x, geometry.y), float(radius))]
    if geometry.geom_type == "MultiPolygon":
        return [s for i, part in enumerate(geometry.geoms)
                for s in _from_geometry(part, f"{name} part {i}")]
    if geometry.geom_type != "Polygon":
        raise MapError(f"{name}: expected a Polygon, MultiPolygon or Point, got "
                       f"{geometry.geom_type}")
    if len(geometry.interiors):
        raise MapError(f"{name}: a polygon with holes is a workspace only (its holes are then "
                       "obstacles); give an obstacle or goal as its outline, or as simple "
                       "polygons")
    return [polygon_of_ring(geometry.exterior.coords, name)]


def _workspace_parts(geometry, name: str) -> tuple[Polygon, list]:
    """The outline of a workspace polygon and its holes as named obstacle polygons.

    A hole of the workspace is space the robot cannot enter, exactly as an obstacle is, so
    the free set is the same; the holes are checked as a whole with the outline (shapely's
    validity: inside it, not crossing it or each other).
    """
    if geometry.geom_type != "Polygon":
        raise MapError(f"{name}: the workspace must be one Polygon, got {geometry.geom_type}")
    if not geometry.is_valid:
        raise MapError(f"{name}: not a valid polygon with holes "
                       f"({shapely.is_valid_reason(geometry)})")
    holes = [(f"{name} hole {i}", polygon_of_ring(ring.coords, f"{name} hole {i}"))
             for i, ring in enumerate(geometry.interiors)]
    return polygon_of_ring(geometry.exterior.coords, name), holes


def _geojson_features(text: str, source: str):
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise MapError(f"{source}: not valid JSON ({err.msg}, line {err.lineno})") from None
    features = data.get("features") if isinstance(data, dict) else None
    if not isinstance(features, list):
        raise MapError(f"{source}: expected a GeoJSON FeatureCollection with 'features'")
    for i, feature in enumerate(features):
        props = (feature.get("properties") or {}) if isinstance(feature, dict) else {}
        if not isinstance(props, dict):
            raise MapError(f"{source}: feature {i}: properties must be a JSON object, got "
                           f"{props!r}")
        name = f"{source}: feature {props.get('name', i)!s}"
        try:
            geometry = shapely.geometry.shape(feature["geometry"])
        except (KeyError, TypeError, ValueError, AttributeError, shapely.errors.GEOSException):
            raise MapError(f"{name}: no readable GeoJSON geometry") from None
        yield name, props.get("role"), geometry, props.get("radius")


def _wkt_features(text: str, source: str):
    for line_no, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        role, sep, body = line.partition(":")
        name = f"{source}: line {line_no}"
        if not sep:
            raise MapError(f"{name}: expected 'ROLE: WKT' with ROLE one of {list(ROLES)}")
        try:
            geometry = shapely_wkt.loads(body)
        except shapely.errors.GEOSException:
            raise MapError(f"{name}: not valid WKT") from None
        yield name, role.strip(), geometry, None


OCCUPANCY_SUFFIXES = (".yaml", ".yml")
"""The suffixes of a ROS map_server map (an occupancy grid)."""


def is_occupancy_map(path) -> bool:
    """Whether ``path`` names a map_server occupancy grid rather than a GeoJSON or WKT map."""
    return Path(path).suffix.lower() in OCCUPANCY_SUFFIXES


def load_map(path, simplify_tolerance: float | None = None) -> World:
    """Read and check a GeoJSON, WKT or map_server occupancy-grid map (see the module).

    Parameters
    ----------
    path : str or Path
        The map file; its suffix chooses the reader.
    simplify_tolerance : float, optional
        An occupancy grid's simplification tolerance in world units (default one cell;
        :mod:`cct_drake.occupancy_grid`); only a grid takes one.

    Raises
    ------
    MapError
        Unreadable file, unknown role, a bad feature (named), or a world with no free space.
    """
    if is_occupancy_map(path):
        return load_occupancy_map(path, simplify_tolerance)
    if simplify_tolerance is not None:
        raise MapError(f"{path}: a simplification tolerance applies to occupancy grids only")
    path = Path(path)
    text = read_map_text(path)
    reader = _geojson_features if path.suffix.lower() in (".geojson", ".json") else _wkt_features
    parts = {role: [] for role in ROLES}
    for name, role, geometry, radius in reader(text, str(path)):
        if role not in ROLES:
            raise MapError(f"{name}: role must be one of {list(ROLES)}, got {role!r}")
        if role == "workspace":
            outline, holes = _workspace_parts(geometry, name)
            parts["workspace"].append((name, outline))
            parts["obstacle"] += holes
        else:
            parts[role] += [(name, s) for s in _from_geometry(geometry, name, radius)]
    if len(parts["workspace"]) != 1:
        raise MapError(f"{path}: needs exactly one workspace polygon, got "
                       f"{len(parts['workspace'])}")
    if len(parts["goal"]) > 1:
        raise MapError(f"{path}: at most one goal, got {len(parts['goal'])}")
    goal = parts["goal"][0] if parts["goal"] else None
    return check_world(workspace_of_outline(parts["workspace"][0][1]), parts["obstacle"], goal,
                       str(path))


def inline_obstacles(items, source: str = "problems.obstacles") -> list:
    """``(name, shape)`` of a config's inline list ``[{polygon: [...]}, {circle: [...]}]``."""
    out = []
    for i, item in enumerate(items):
        name = f"{source}[{i}]"
        if item.get("polygon") is not None:
            out.append((name, polygon_of_ring(item["polygon"], name)))
        else:
            cx, cy, r = item["circle"]  # r > 0: the config's PositiveFloat, checked again by Circle
            out.append((name, Circle((cx, cy), r)))
    return out


def map_distribution(problems) -> ProblemDistribution:
    """The distribution of a ``problems`` config section with a map, inline obstacles or
    random polygons: the paper's start and goal sampling on the fixed world
    (:meth:`ProblemsConfig.world <cct_drake.config.experiment.ProblemsConfig.world>`), with
    the section's random circles and polygons added in every problem."""
    world = problems.world()
    return ProblemDistribution(
        workspace=world.workspace,
        n_obstacles=problems.n_obstacles,
        obstacle_radius=tuple(problems.obstacle_radius),
        goal_radius=problems.goal_radius,
        min_goal_distance=problems.min_goal_distance,
        horizon=problems.horizon,
        fixed_obstacles=world.obstacles,
        n_polygons=problems.n_polygons,
        polygon_vertices=tuple(problems.polygon_vertices),
        polygon_radius=tuple(problems.polygon_radius),
        fixed_goal=world.goal,
    )
