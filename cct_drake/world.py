"""A world, checked: a workspace, the obstacles every problem on it has and optionally a
fixed goal, with the checks every map reader applies (:mod:`cct_drake.maps` reads GeoJSON,
WKT and inline obstacles, :mod:`cct_drake.occupancy_grid` occupancy grids).

A bad feature is a one-line :class:`MapError` naming it (:func:`check_world`,
:func:`polygon_of_ring`); an axis-aligned rectangular workspace is the plain box, the
planners' fastest path (:func:`workspace_of_outline`); :func:`free_space` is the free set
the checks and the benchmarks measure, and :func:`read_map_text` reads every text map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import shapely

from cct_drake.shapes import Circle, Polygon, Workspace


class MapError(ValueError):
    """A map or inline world that cannot be used; the message is one line naming the feature."""


@dataclass(frozen=True)
class World:
    """A workspace, its fixed obstacles and optionally a fixed goal."""

    workspace: Workspace
    obstacles: tuple[Circle | Polygon, ...]
    goal: Circle | Polygon | None = None


def finite_number(value, name: str) -> float:
    """``value`` as a float when it is a finite real number (not a bool: YAML's and JSON's
    ``true`` is no size), else a :class:`MapError` saying ``name must be a finite number``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise MapError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def _shape(item: Circle | Polygon):
    if isinstance(item, Circle):
        return shapely.Point(item.center).buffer(item.radius, quad_segs=64)
    return shapely.Polygon(item.vertices)


def _outline(workspace: Workspace):
    """The workspace as a shapely polygon: its outline, or its box when it has none."""
    if workspace.outline is not None:
        return _shape(workspace.outline)
    return shapely.box(workspace.xmin, workspace.ymin, workspace.xmax, workspace.ymax)


def read_map_text(path) -> str:
    """The text of the map file ``path``; a one-line :class:`MapError` when it cannot be read
    (missing, unreadable, not text)."""
    try:
        return Path(path).read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise MapError(f"{path}: cannot read the map ({getattr(err, 'strerror', None) or err})"
                       ) from None


def polygon_of_ring(coords, name: str) -> Polygon:
    """A :class:`Polygon` from a ring of coordinates (closing vertex optional), checked."""
    ring = []
    for c in coords:  # repeated vertices (and the closing one) dropped
        vertex = tuple(map(float, c[:2]))
        if not ring or vertex != ring[-1]:
            ring.append(vertex)
    while len(ring) > 1 and ring[0] == ring[-1]:
        ring.pop()
    if len(ring) < 3:
        raise MapError(f"{name}: a polygon needs at least 3 vertices, got {len(ring)}")
    shape = shapely.Polygon(ring)
    if not shape.is_valid:
        raise MapError(f"{name}: not a simple polygon ({shapely.is_valid_reason(shape)})")
    if shape.area <= 0:
        raise MapError(f"{name}: the polygon has no area")
    return Polygon(tuple(ring))


def workspace_of_outline(outline: Polygon) -> Workspace:
    """The box when ``outline`` is an axis-aligned rectangle, else the outline in its box."""
    workspace = Workspace.of_polygon(outline)
    box = shapely.box(workspace.xmin, workspace.ymin, workspace.xmax, workspace.ymax)
    if _shape(outline).symmetric_difference(box).area <= 1e-12 * box.area:
        return Workspace(workspace.xmin, workspace.ymin, workspace.xmax, workspace.ymax)
    return workspace


def check_world(workspace: Workspace, obstacles, goal=None, source: str = "map") -> World:
    """The :class:`World` of named shapes ``[(name, shape), ...]``, checked with shapely.

    Raises
    ------
    MapError
        An obstacle not inside the workspace, no free space, or a goal outside the workspace
        or wholly inside obstacles (naming the feature).
    """
    outline = _outline(workspace)
    for name, shape in obstacles:
        if not outline.covers(_shape(shape)):
            raise MapError(f"{name}: the obstacle is not inside the workspace")
    free = free_space(World(workspace, tuple(s for _, s in obstacles)))
    if free.area <= 1e-9 * outline.area:
        raise MapError(f"{source}: the obstacles leave no free space")
    if goal is not None:
        name, shape = goal
        if not outline.covers(_shape(shape)):
            raise MapError(f"{name}: the goal is not inside the workspace")
        if _shape(shape).intersection(free).area <= 1e-9 * _shape(shape).area:
            raise MapError(f"{name}: the goal lies inside obstacles (no free part)")
        goal = shape
    return World(workspace, tuple(s for _, s in obstacles), goal)


def free_space(world: World):
    """The world's free space, a shapely geometry: the workspace's outline (its box when it
    has none) minus the union of the obstacles."""
    blocked = shapely.union_all([_shape(s) for s in world.obstacles])
    return _outline(world.workspace).difference(blocked)


def free_area(world: World) -> float:
    """The area of the world's free space (for benchmarks comparing worlds)."""
    return float(free_space(world).area)
