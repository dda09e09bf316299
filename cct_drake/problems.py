"""Planning problems, their tightening, and the paper's distribution of problems.

A planning problem (paper Sec. II) is ``M = (X, X_free, x_init, X_goal, H)``. Here the free and
goal sets are cylinders over planar sets of positions: a workspace rectangle minus circular
obstacles, and a goal disc. Tightening (eq. ``tightened-sets``) keeps the geometry and attaches a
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

import numpy as np

from cct_drake import geometry
from cct_drake.tube import Tube


@dataclass(frozen=True)
class Workspace:
    """Axis-aligned workspace rectangle, in workspace units."""

    xmin: float
    ymin: float
    xmax: float
    ymax: float

    def __post_init__(self):
        if not (self.xmax > self.xmin and self.ymax > self.ymin):
            raise ValueError(f"workspace must have xmax > xmin and ymax > ymin, got {self}")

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


@dataclass(frozen=True, eq=False)
class PlanningProblem:
    """A reach-avoid planning problem, optionally tightened by per-step margins.

    Parameters
    ----------
    workspace : Workspace
    obstacles : tuple of Circle
    x_init : numpy.ndarray, shape (n,)
        Full initial state; its position is read through ``position_indices``.
    goal : Circle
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
    obstacles: tuple[Circle, ...]
    x_init: np.ndarray
    goal: Circle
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

    @property
    def circles(self) -> np.ndarray:
        """Obstacles as a ``(k, 3)`` array of ``[cx, cy, r]``."""
        if not self.obstacles:
            return np.zeros((0, 3))
        return np.stack([o.as_array() for o in self.obstacles])

    @property
    def goal_array(self) -> np.ndarray:
        return self.goal.as_array()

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
                                            self.box, self.circles)

    def goal_clearance(self, points, steps=None) -> np.ndarray:
        """Clearance of positions to the (tightened) goal's complement; ``>= 0`` means in goal."""
        points = np.asarray(points, dtype=float)
        return geometry.tube_goal_clearance(points, self.start, self._tube_of(points, steps),
                                            self.goal_array)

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
        """The JSON form used by ``cct-drake solve``."""
        ws = self.workspace
        return {
            "workspace": [ws.xmin, ws.ymin, ws.xmax, ws.ymax],
            "obstacles": [[*o.center, o.radius] for o in self.obstacles],
            "x_init": self.x_init.tolist(),
            "goal": {"center": list(self.goal.center), "radius": self.goal.radius},
            "horizon": self.horizon,
        }

    @classmethod
    def from_dict(cls, data: dict, position_indices: tuple[int, int] = (0, 1)) -> PlanningProblem:
        return cls(
            workspace=Workspace(*data["workspace"]),
            obstacles=tuple(Circle((o[0], o[1]), o[2]) for o in data["obstacles"]),
            x_init=np.asarray(data["x_init"], dtype=float),
            goal=Circle(tuple(data["goal"]["center"]), data["goal"]["radius"]),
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
    """

    workspace: Workspace
    n_obstacles: int
    obstacle_radius: tuple[float, float]
    goal_radius: float
    min_goal_distance: float
    horizon: int
    max_rejections: int = 10_000

    def _describe(self) -> str:
        ws = self.workspace
        lo, hi = self.obstacle_radius
        return (f"{self.n_obstacles} obstacles of radius {lo:g}-{hi:g} in a "
                f"{ws.width:g} x {ws.height:g} workspace")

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
        centers = rng.uniform(lo, hi, size=(self.n_obstacles, 2))
        radii = rng.uniform(*self.obstacle_radius, size=self.n_obstacles)
        obstacles = tuple(Circle(tuple(c), r) for c, r in zip(centers, radii, strict=True))
        box = ws.as_array()
        circles = np.column_stack([centers, radii]) if self.n_obstacles else np.zeros((0, 3))

        def free_point(what, condition=None):
            for _ in range(self.max_rejections):
                p = rng.uniform(lo, hi)
                if geometry.free_clearance(p[None], box, circles)[0] > 0 and (
                    condition is None or condition(p)
                ):
                    return p
            raise SamplingError(
                f"problems: cannot sample a free {what} after {self.max_rejections} tries "
                f"({self._describe()}); use fewer or smaller obstacles or a shorter "
                "min_goal_distance"
            )

        start = free_point("start")
        goal = free_point(f"goal at least {self.min_goal_distance:g} from the start",
                          lambda p: np.linalg.norm(p - start) >= self.min_goal_distance)
        return PlanningProblem(
            workspace=ws,
            obstacles=obstacles,
            x_init=initial_state(start, rng),
            goal=Circle(tuple(goal), self.goal_radius),
            horizon=self.horizon,
            position_indices=position_indices,
        )
