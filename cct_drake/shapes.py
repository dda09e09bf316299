"""The shapes a planning problem is made of: discs, polygons, the workspace rectangle.

Plain frozen values (:mod:`cct_drake.problems` re-exports them); the distances between them
are in :mod:`cct_drake.geometry`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class Polygon:
    """A closed simple polygon (convex or not): an obstacle, the workspace or the goal.

    ``vertices`` are its corners in order (either orientation; the ring closes itself).
    Simplicity is checked where worlds are built (:func:`cct_drake.world.polygon_of_ring`),
    with the feature's name.
    """

    vertices: tuple[tuple[float, float], ...]

    def __post_init__(self):
        ring = np.asarray(self.vertices, dtype=float)
        if ring.ndim != 2 or ring.shape[1] != 2 or len(ring) < 3 or not np.all(np.isfinite(ring)):
            raise ValueError(f"a polygon needs at least 3 finite [x, y] vertices, got "
                             f"{np.shape(self.vertices)}")
        object.__setattr__(self, "vertices", tuple((float(x), float(y)) for x, y in ring))

    def as_array(self) -> np.ndarray:
        """The vertices, ``(n, 2)``."""
        return np.array(self.vertices, dtype=float)

    @cached_property
    def _inscribed(self) -> tuple[tuple[float, float], float]:
        import shapely

        shape = shapely.Polygon(self.vertices)
        line = shapely.maximum_inscribed_circle(shape, tolerance=1e-6 * np.sqrt(shape.area))
        (cx, cy), (ex, ey) = line.coords
        return (cx, cy), float(np.hypot(ex - cx, ey - cy))

    @property
    def center(self) -> tuple[float, float]:
        """The centre of its largest inscribed disc: where a goal polygon is aimed at."""
        return self._inscribed[0]

    @property
    def radius(self) -> float:
        """The radius of its largest inscribed disc: the most goal clearance any point has."""
        return self._inscribed[1]


@dataclass(frozen=True)
class Workspace:
    """Axis-aligned workspace rectangle, in workspace units; optionally a polygon in it.

    With an ``outline`` the workspace is that polygon and the rectangle its bounding box (where
    the planners sample).
    """

    xmin: float
    ymin: float
    xmax: float
    ymax: float
    outline: Polygon | None = None

    def __post_init__(self):
        if not (self.xmax > self.xmin and self.ymax > self.ymin):
            raise ValueError(f"workspace must have xmax > xmin and ymax > ymin, got {self}")

    @classmethod
    def of_polygon(cls, outline: Polygon) -> Workspace:
        """The workspace ``outline`` inside its bounding box."""
        ring = outline.as_array()
        return cls(*map(float, ring.min(axis=0)), *map(float, ring.max(axis=0)), outline=outline)

    @property
    def region(self) -> np.ndarray | None:
        """The outline's vertices ``(R, 2)``, or None for the plain rectangle."""
        return None if self.outline is None else self.outline.as_array()

    def as_array(self) -> np.ndarray:
        return np.array([self.xmin, self.ymin, self.xmax, self.ymax], dtype=float)

    @property
    def width(self) -> float:
        return self.xmax - self.xmin

    @property
    def height(self) -> float:
        return self.ymax - self.ymin


@dataclass(frozen=True)
class Circle:
    """A closed disc: an obstacle or a goal region."""

    center: tuple[float, float]
    radius: float

    def __post_init__(self):
        object.__setattr__(self, "center", (float(self.center[0]), float(self.center[1])))
        object.__setattr__(self, "radius", float(self.radius))
        if not self.radius > 0:
            raise ValueError(f"circle radius must be positive, got {self.radius}")

    def as_array(self) -> np.ndarray:
        return np.array([self.center[0], self.center[1], self.radius], dtype=float)


def random_polygon(rng: np.random.Generator, center, n_vertices: tuple[int, int],
                   radius: tuple[float, float]) -> Polygon:
    """A random star-shaped (so simple, usually non-convex) polygon around ``center``.

    Its size ``R`` is uniform in ``radius``, its vertex count ``k`` uniform in
    ``n_vertices`` (inclusive), and its vertices lie one in each of ``k`` equal angular
    sectors, at distances uniform in ``[R/2, R]`` from the centre.
    """
    size = rng.uniform(*radius)
    k = int(rng.integers(n_vertices[0], n_vertices[1] + 1))
    # one angle in each of k equal sectors: consecutive angles differ by less than pi (for
    # k >= 4; a triangle is always simple), so the ring never folds over the centre
    angles = 2 * np.pi * (np.arange(k) + rng.uniform(0.0, 1.0, size=k)) / k
    dist = rng.uniform(0.5 * size, size, size=k)
    ring = np.asarray(center) + dist[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
    return Polygon(tuple(map(tuple, ring)))
