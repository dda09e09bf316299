"""Planning problems, their tightening, and the paper's distribution of problems.

A planning problem (paper Sec. II) is ``M = (X, X_free, x_init, X_goal, H)``. Here the free and
goal sets are cylinders over planar sets of positions: a workspace rectangle (the paper's; or a
polygon in it) minus circular (the paper's) and polygonal obstacles, and a goal disc (or
polygon; the shapes are in :mod:`cct_drake.shapes`, worlds from files in
:mod:`cct_drake.maps`). Tightening (eq. ``tightened-sets``) keeps the geometry and attaches a
*tube* (:class:`~cct_drake.tube.Tube`, defined in :mod:`cct_drake.tube`) to every state: a state
is free in the tightened problem when its tube (per-step balls, optionally growing with the
distance from the start or reaching along it as a capsule) lies in the original free set, i.e.
when its tube clearance (:mod:`cct_drake.geometry`) is non-negative. With a constant margin
``q`` this is exactly the paper's inflated obstacles, eroded workspace and contracted goal.
``Tube`` is re-exported here for the modules that import it from this one.

Example
-------
>>> import numpy as np
>>> from cct_drake.problems import PlanningProblem, Workspace, Circle
>>> p = PlanningProblem(Workspace(0, 0, 10, 10), (Circle((5.0, 5.0), 1.0),),
...                     x_init=np.array([1.0, 1.0, 0.0]), goal=Circle((9.0, 9.0), 1.0), horizon=50)
>>> float(p.free_clearance(np.array([[5.0, 3.0]]), steps=0)[0])
1.0
>>> float(p.tightened(0.5).free_clearance(np.array([[5.0, 3.0]]), steps=0)[0])
0.5
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache
from typing import NamedTuple

import numpy as np

from cct_drake import geometry
from cct_drake.polygon_distance import PolygonSet
from cct_drake.shapes import Circle, Polygon, Workspace, random_polygon
from cct_drake.tube import Tube

__all__ = ["Circle", "PlanningProblem", "Polygon", "ProblemDistribution", "SamplingError",
           "Tube", "Workspace", "random_polygon"]


@dataclass(frozen=True, eq=False)
class PlanningProblem:
    """A reach-avoid planning problem, optionally tightened by per-step margins.

    Parameters
    ----------
    workspace : Workspace
    obstacles : tuple of Circle or Polygon
    x_init : numpy.ndarray, shape (n,)
        Full initial state; its position is read through ``position_indices``.
    goal : Circle or Polygon
        Goal region in the plane.
    horizon : int
        Largest admissible number of control steps ``H``; a plan has ``T <= H`` steps.
    tube : Tube, optional
        The tightening, stored as four read-only arrays of shape ``(H + 1,)`` (zero for the
        original problem). Use :meth:`tightened` rather than setting it directly.
    position_indices : tuple of int
        Which state coordinates are the planar position.
    """

    workspace: Workspace
    obstacles: tuple[Circle | Polygon, ...]
    x_init: np.ndarray
    goal: Circle | Polygon
    horizon: int
    tube: Tube = field(default=None)
    position_indices: tuple[int, int] = (0, 1)

    def __post_init__(self):
        if int(self.horizon) < 1:
            raise ValueError(f"horizon must be at least 1, got {self.horizon}")
        object.__setattr__(self, "horizon", int(self.horizon))
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "x_init", np.asarray(self.x_init, dtype=float).copy())
        object.__setattr__(self, "tube", Tube.of(0.0 if self.tube is None else self.tube)
                           .per_step(self.horizon))

    # ------------------------------------------------------------------ arrays for kernels
    @property
    def box(self) -> np.ndarray:
        """Workspace as ``[xmin, ymin, xmax, ymax]``."""
        return self.workspace.as_array()

    @cached_property
    def circles(self) -> np.ndarray:
        """The circular obstacles as a ``(k, 3)`` array of ``[cx, cy, r]``."""
        circles = [o.as_array() for o in self.obstacles if isinstance(o, Circle)]
        return np.stack(circles) if circles else np.zeros((0, 3))

    @cached_property
    def polygons(self) -> PolygonSet:
        """The polygon obstacles as flat arrays (empty in a circle world)."""
        return _polygon_set(tuple(o for o in self.obstacles if isinstance(o, Polygon)))

    @property
    def goal_array(self) -> np.ndarray:
        """The goal disc ``[cx, cy, r]`` (a polygon's largest inscribed disc)."""
        return np.array([*self.goal.center, self.goal.radius], dtype=float)

    @property
    def goal_region(self) -> np.ndarray | None:
        """The goal polygon's vertices ``(G, 2)``, or None for a goal disc."""
        return self.goal.as_array() if isinstance(self.goal, Polygon) else None

    @property
    def world(self) -> tuple:
        """The arrays of the free set in the order the compiled clearance takes them:
        ``box, circles, *polygons, region`` (``region`` ``(0, 2)`` without an outline)."""
        region = self.workspace.region
        return (self.box, self.circles, *self.polygons,
                np.zeros((0, 2)) if region is None else region)

    @property
    def goal_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``goal_array, goal polygon ((0, 2) for a disc)`` as the compiled clearance takes."""
        region = self.goal_region
        return self.goal_array, np.zeros((0, 2)) if region is None else region

    @property
    def start(self) -> np.ndarray:
        """Planar position of ``x_init``, ``(2,)``."""
        return self.positions(self.x_init)

    @property
    def is_tightened(self) -> bool:
        return not self.tube.is_zero

    def positions(self, states: np.ndarray) -> np.ndarray:
        """Planar positions ``(..., 2)`` of states ``(..., n)``."""
        return np.asarray(states)[..., list(self.position_indices)]

    # ------------------------------------------------------------------ tightening
    def tightened(self, tube) -> PlanningProblem:
        """The problem whose sets are shrunk by ``tube``: a :class:`Tube`, or a margin (a
        scalar or one value per step, ``(H + 1,)``). It adds to the problem's own tube."""
        return replace(self, tube=self.tube.plus(Tube.of(tube).per_step(self.horizon)))

    def original(self) -> PlanningProblem:
        """The untightened problem."""
        return replace(self, tube=None)

    def _steps(self, shape: tuple[int, ...], steps) -> np.ndarray:
        """The time step of each point, ``shape``, checked to lie in ``[0, H]``.

        The two common forms (every plan's verification uses both) skip the general
        broadcast and range check: ``None`` for one trajectory, and a single step.
        """
        if steps is None and len(shape) == 1:
            if shape[0] > self.horizon + 1:
                raise ValueError(f"time steps must lie in [0, {self.horizon}]")
            return np.arange(shape[0])
        if isinstance(steps, int | np.integer):
            if not 0 <= steps <= self.horizon:
                raise ValueError(f"time steps must lie in [0, {self.horizon}]")
            return np.full(shape, steps, dtype=int)
        if steps is None:
            steps = np.arange(shape[0]).reshape((-1,) + (1,) * (len(shape) - 1))
        steps = np.broadcast_to(np.asarray(steps, dtype=int), shape)
        if np.any(steps < 0) or np.any(steps > self.horizon):
            raise ValueError(f"time steps must lie in [0, {self.horizon}]")
        return steps

    def tube_ends(self, points, steps=None) -> tuple[np.ndarray, np.ndarray]:
        """The ends ``p - b_t·δ`` and ``p + f_t·δ`` of the tube's segment at each position."""
        points = np.asarray(points, dtype=float)
        return self.tube.ends(points, self.start, self._steps(points.shape[:-1], steps))

    def margin_at(self, points, steps=None) -> np.ndarray:
        """The tightening margin of positions ``(..., 2)`` at their time steps.

        ``steps`` is broadcast to ``points.shape[:-1]``; by default the points are consecutive
        states of one trajectory starting at ``t = 0`` (first axis).
        """
        points = np.asarray(points, dtype=float)
        return self.tube.radii(points, self.start, self._steps(points.shape[:-1], steps))

    def free_clearance(self, points, steps=None) -> np.ndarray:
        """Clearance of positions to the (tightened) free set's boundary; ``>= 0`` means free.

        Parameters
        ----------
        points : array_like, shape (..., 2)
        steps : array_like of int, optional
            Time step of each point, broadcast to ``points.shape[:-1]``; by default the points
            are consecutive states of one trajectory starting at ``t = 0`` (first axis).
        """
        points = np.asarray(points, dtype=float)
        return geometry.tube_free_clearance(points, self.start, self._tube_of(points, steps),
                                            self.box, self.circles, self.polygons,
                                            self.workspace.region)

    def goal_clearance(self, points, steps=None) -> np.ndarray:
        """Clearance of positions to the (tightened) goal's complement; ``>= 0`` means in goal."""
        points = np.asarray(points, dtype=float)
        return geometry.tube_goal_clearance(points, self.start, self._tube_of(points, steps),
                                            self.goal_array, self.goal_region)

    def clearance_terms(self, points, tube: Tube, shapes: ShapeSelection | None = None
                        ) -> tuple[np.ndarray, np.ndarray]:
        """:func:`geometry.clearance_terms <cct_drake.geometry.clearance_terms>` of positions
        ``(N, 2)`` with their tubes ``tube`` (parts ``(N,)``) in this world.

        The columns are the four walls, the circles, the polygon obstacles, and the workspace
        polygon if there is one (:attr:`n_shapes` in all); a selection of them
        (:meth:`select`) computes only those.
        """
        shapes = self.select() if shapes is None else shapes
        values, grads = geometry.clearance_terms(points, self.start, tube, self.box,
                                                 shapes.circles, shapes.polygons, shapes.region)
        return values[:, shapes.columns], grads[:, shapes.columns]

    def select(self, shapes=None) -> ShapeSelection:
        """The shapes of :meth:`clearance_terms`' columns ``shapes`` (ascending; all by
        default), made once for repeated evaluation."""
        k, n_poly = len(self.circles), len(self.polygons)
        shapes = np.arange(self.n_shapes) if shapes is None else np.asarray(shapes, dtype=int)
        circles = shapes[(shapes >= 4) & (shapes < 4 + k)] - 4
        polygons = shapes[(shapes >= 4 + k) & (shapes < 4 + k + n_poly)] - 4 - k
        region = self.workspace.region
        use_region = region is not None and bool(np.any(shapes == 4 + k + n_poly))
        n_more = len(circles) + len(polygons) + use_region
        return ShapeSelection(self.circles[circles],
                              self.polygons.subset(polygons) if len(polygons) else None,
                              region if use_region else None,
                              np.concatenate([shapes[shapes < 4], 4 + np.arange(n_more)]))

    @property
    def n_shapes(self) -> int:
        """The number of clearance terms (:meth:`clearance_terms`)."""
        return (4 + len(self.circles) + len(self.polygons)
                + (self.workspace.outline is not None))

    def _tube_of(self, points: np.ndarray, steps) -> Tube:
        """The tube of each point at its time step (arrays of shape ``points.shape[:-1]``)."""
        return self.tube.at(self._steps(points.shape[:-1], steps))

    def infeasibility_reason(self) -> str | None:
        """Why the tightened problem has no solution by construction, or ``None``.

        Checks the cheap exact conditions: the start must be free at step 0 and the goal disc
        must be non-empty at some step. Anything subtler is left to the planner.
        """
        if self.free_clearance(self.start[None, :], steps=0)[0] < 0:
            return "start is not free after tightening"
        if np.all(self.goal_room() <= 0):
            return "goal region is empty after tightening"
        return None

    def goal_room(self) -> np.ndarray:
        """Per step, the largest goal clearance any position has after tightening, ``(H + 1,)``
        (:meth:`Tube.goal_room <cct_drake.tube.Tube.goal_room>`)."""
        if isinstance(self.goal, Polygon):
            # every goal point has clearance <= the inscribed radius and lies at least the
            # start's distance to the polygon from the start
            import shapely

            distance = shapely.Polygon(self.goal.vertices).distance(shapely.Point(self.start))
        else:
            distance = float(np.linalg.norm(np.asarray(self.goal.center) - self.start))
        return self.tube.goal_room(self.goal.radius, distance)

    # ------------------------------------------------------------------ trajectories
    def trajectory_is_free(self, states: np.ndarray) -> bool:
        """Whether every state of a trajectory ``(T + 1, n)`` is free at its step."""
        return bool(np.all(self.free_clearance(self.positions(states)) >= 0))

    def trajectory_reaches_goal(self, states: np.ndarray) -> bool:
        """Whether the last state of a trajectory ``(T + 1, n)`` is in the goal at step ``T``."""
        end = len(states) - 1
        return bool(self.goal_clearance(self.positions(states[-1:]), steps=end)[0] >= 0)

    def solved_by(self, states: np.ndarray) -> bool:
        """Whether a trajectory solves the problem: free throughout, in the goal at the end."""
        if len(states) - 1 > self.horizon:
            return False
        return self.trajectory_is_free(states) and self.trajectory_reaches_goal(states)

    # ------------------------------------------------------------------ serialisation
    def to_dict(self) -> dict:
        """The JSON form used by ``cct-drake solve``: the circles under ``obstacles``; where
        used, the polygon obstacles' vertex lists under ``polygons``, a workspace polygon
        under ``workspace_polygon`` and a goal polygon under ``goal.polygon`` (a circle
        world's document is as before)."""
        ws = self.workspace
        goal = {"center": list(self.goal.center), "radius": self.goal.radius}
        if isinstance(self.goal, Polygon):
            goal["polygon"] = [list(v) for v in self.goal.vertices]
        data = {
            "workspace": [ws.xmin, ws.ymin, ws.xmax, ws.ymax],
            "obstacles": [[*o.center, o.radius] for o in self.obstacles
                          if isinstance(o, Circle)],
            "x_init": self.x_init.tolist(),
            "goal": goal,
            "horizon": self.horizon,
        }
        polygons = [[list(v) for v in o.vertices] for o in self.obstacles
                    if isinstance(o, Polygon)]
        if polygons:
            data["polygons"] = polygons
        if ws.outline is not None:
            data["workspace_polygon"] = [list(v) for v in ws.outline.vertices]
        return data

    @classmethod
    def from_dict(cls, data: dict, position_indices: tuple[int, int] = (0, 1)) -> PlanningProblem:
        outline = data.get("workspace_polygon")
        goal = data["goal"]
        return cls(
            workspace=Workspace(*data["workspace"],
                                outline=None if outline is None else Polygon(outline)),
            obstacles=(*(Circle((o[0], o[1]), o[2]) for o in data["obstacles"]),
                       *(Polygon(v) for v in data.get("polygons", []))),
            x_init=np.asarray(data["x_init"], dtype=float),
            goal=(Polygon(goal["polygon"]) if "polygon" in goal
                  else Circle(tuple(goal["center"]), goal["radius"])),
            horizon=int(data["horizon"]),
            position_indices=position_indices,
        )

    def __repr__(self) -> str:
        tight = f", margin={self.tube.offsets.max():.3g}" if self.is_tightened else ""
        return (
            f"PlanningProblem(workspace={self.box.tolist()}, {len(self.obstacles)} obstacles, "
            f"x_init={np.round(self.x_init, 3).tolist()}, goal=({self.goal.center[0]:.3g}, "
            f"{self.goal.center[1]:.3g}, r={self.goal.radius:.3g}), H={self.horizon}{tight})"
        )


@lru_cache(maxsize=64)
def _polygon_set(polygons: tuple[Polygon, ...]) -> PolygonSet:
    """The :class:`PolygonSet` of ``polygons``, made once per world: every tightened copy of
    a problem (one per planner call) would otherwise rebuild it (about 0.5 ms for 20
    polygons, a quarter of the RRT's search on them). Its arrays are read, never written."""
    return PolygonSet.of([o.as_array() for o in polygons])


class ShapeSelection(NamedTuple):
    """Some of a problem's shapes, as :func:`geometry.clearance_terms
    <cct_drake.geometry.clearance_terms>` takes them, and the columns of its walls kept."""

    circles: np.ndarray
    polygons: PolygonSet | None
    region: np.ndarray | None
    columns: np.ndarray


class SamplingError(ValueError):
    """The distribution's free space is (nearly) empty: no start or goal can be drawn."""


@dataclass(frozen=True)
class ProblemDistribution:
    """The paper's distribution of planning problems (Sec. V-A), every number configurable.

    Obstacle centres are uniform in the workspace with radii uniform in ``obstacle_radius``;
    the initial position is uniform in the free space; the goal centre is uniform in the free
    space at least ``min_goal_distance`` from the initial position. The rest of the initial
    state comes from ``initial_state(position, rng)`` (the robot decides, e.g. a random
    heading for the Dubins car).

    Beyond the paper (all off by default, and then drawing the same numbers as before):
    ``fixed_obstacles`` (a map's, :mod:`cct_drake.maps`) are in every problem besides the
    random ones; ``n_polygons`` random star-shaped polygons (:func:`random_polygon`) are
    added after the circles; a ``fixed_goal`` (a map's goal) replaces the goal disc, and the
    start is then drawn at least ``min_goal_distance`` from its centre.
    """

    workspace: Workspace
    n_obstacles: int
    obstacle_radius: tuple[float, float]
    goal_radius: float
    min_goal_distance: float
    horizon: int
    max_rejections: int = 10_000
    fixed_obstacles: tuple[Circle | Polygon, ...] = ()
    n_polygons: int = 0
    polygon_vertices: tuple[int, int] = (3, 8)
    polygon_radius: tuple[float, float] = (1.0, 3.0)
    fixed_goal: Circle | Polygon | None = None

    def _describe(self) -> str:
        ws = self.workspace
        lo, hi = self.obstacle_radius
        extra = f" and {len(self.fixed_obstacles)} map obstacles" if self.fixed_obstacles else ""
        return (f"{self.n_obstacles} obstacles of radius {lo:g}-{hi:g}{extra} in a "
                f"{ws.width:g} x {ws.height:g} workspace")

    def _obstacles(self, rng: np.random.Generator) -> tuple:
        ws = self.workspace
        lo, hi = np.array([ws.xmin, ws.ymin]), np.array([ws.xmax, ws.ymax])
        centers = rng.uniform(lo, hi, size=(self.n_obstacles, 2))
        radii = rng.uniform(*self.obstacle_radius, size=self.n_obstacles)
        circles = tuple(Circle(tuple(c), r) for c, r in zip(centers, radii, strict=True))
        polygons = tuple(random_polygon(rng, rng.uniform(lo, hi), self.polygon_vertices,
                                        self.polygon_radius) for _ in range(self.n_polygons))
        return (*self.fixed_obstacles, *circles, *polygons)

    def sample(self, rng: np.random.Generator, initial_state, position_indices=(0, 1)):
        """Draw one problem.

        Parameters
        ----------
        rng : numpy.random.Generator
        initial_state : callable ``(position (2,), rng) -> x_init (n,)``

        Raises
        ------
        SamplingError
            When no free start (or goal) is found in ``max_rejections`` uniform draws.
        """
        ws = self.workspace
        lo, hi = np.array([ws.xmin, ws.ymin]), np.array([ws.xmax, ws.ymax])
        world = PlanningProblem(ws, self._obstacles(rng), np.zeros(2), Circle((0, 0), 1), 1)

        def free_point(what, condition=None):
            for _ in range(self.max_rejections):
                p = rng.uniform(lo, hi)
                if geometry.free_clearance(p[None], *world.world[:2], world.polygons,
                                           ws.region)[0] > 0 and (
                    condition is None or condition(p)
                ):
                    return p
            raise SamplingError(
                f"problems: cannot sample a free {what} after {self.max_rejections} tries "
                f"({self._describe()}); use fewer or smaller obstacles or a shorter "
                "min_goal_distance"
            )

        far = f"at least {self.min_goal_distance:g} from the "
        if self.fixed_goal is None:
            start = free_point("start")
            goal = Circle(tuple(free_point(f"goal {far}start", lambda p: np.linalg.norm(
                p - start) >= self.min_goal_distance)), self.goal_radius)
        else:
            goal = self.fixed_goal
            start = free_point(f"start {far}goal", lambda p: np.linalg.norm(
                p - np.asarray(goal.center)) >= self.min_goal_distance)
        return PlanningProblem(
            workspace=ws,
            obstacles=world.obstacles,
            x_init=initial_state(start, rng),
            goal=goal,
            horizon=self.horizon,
            position_indices=position_indices,
        )
