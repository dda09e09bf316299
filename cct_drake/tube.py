"""What a tightening tube means: per-step margins, slopes with the displacement, capsules.

A :class:`Tube` is the shape by which a planning problem is tightened (paper eq.
``tightened-sets``), one value per time step ``t``. At position ``p`` with displacement
``δ = p - p_init`` from the start, the tube of step ``t`` is the set of balls of radius

    r_t(p) = offsets[t] + slopes[t]·||δ||

centred on every point of the segment from ``p - back[t]·δ`` to ``p + front[t]·δ`` (a
*capsule*; with ``back = front = 0`` a single ball). A state is free in the tightened problem
when its tube lies in the original free set, and in the goal when its tube lies in the goal
disc; :mod:`cct_drake.geometry` evaluates both (its compiled point functions for the RRT and the
batched checks, its :func:`~cct_drake.geometry.clearance_terms` and
:func:`~cct_drake.geometry.goal_reach` for the trajectory optimizer), and everything else
(problems, planners, certificate, pictures) asks the tube here for its radii and segments
instead of writing the arithmetic again.

Example
-------
>>> import numpy as np
>>> tube = Tube(0.5, 0.1).per_step(horizon=2)
>>> tube.radii(np.array([[3.0, 4.0]]), start=np.zeros(2), steps=np.array([1])).tolist()
[1.0]
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Tube(NamedTuple):
    """The shape of a tightening, per time step (scalars or arrays of shape ``(H + 1,)``).

    At step ``t`` and position ``p`` (displacement ``δ = p - p_init``) the tube is the set of
    balls of radius ``offsets[t] + slopes[t]·||δ||`` centred on the segment from
    ``p - back[t]·δ`` to ``p + front[t]·δ``; with ``back = front = 0`` a single ball, and a
    plain margin (a scalar or one value per step) is ``Tube(margin)``.
    """

    offsets: np.ndarray | float
    slopes: np.ndarray | float = 0.0
    back: np.ndarray | float = 0.0
    front: np.ndarray | float = 0.0

    @classmethod
    def of(cls, tube) -> Tube:
        """``tube`` if it is a :class:`Tube`, else the tube of balls of that margin (a scalar
        or one value per step)."""
        return tube if isinstance(tube, Tube) else cls(tube)

    @property
    def is_capsule(self) -> bool:
        """Whether the tube reaches along the displacement at some step (not only balls)."""
        return bool(np.any(np.asarray(self.back) > 0) or np.any(np.asarray(self.front) > 0))

    @property
    def is_sloped(self) -> bool:
        """Whether the radius grows with the displacement at some step."""
        return bool(np.any(np.asarray(self.slopes) > 0))

    @property
    def is_zero(self) -> bool:
        """Whether the tube is a point at every step (the untightened problem)."""
        return not any(bool(np.any(np.asarray(part) > 0)) for part in self)

    def per_step(self, horizon: int) -> Tube:
        """The tube as four read-only ``(H + 1,)`` arrays, checked finite and non-negative.

        Raises
        ------
        ValueError
            If a per-step part has another length, or a value is negative or not finite.
        """
        # One (4, H + 1) block, checked at once (every planner call tightens a problem, and
        # part-by-part checks were a tenth of the RRT's call on a 20-polygon map); its rows
        # are the parts.
        block = np.empty((len(Tube._fields), horizon + 1))
        for k, (name, value) in enumerate(zip(Tube._fields, self, strict=True)):
            value = np.asarray(value, dtype=float)
            if value.ndim and value.shape != (horizon + 1,):
                raise ValueError(f"per-step tube {name} need shape ({horizon + 1},), "
                                 f"got {value.shape}")
            block[k] = value
        if not (np.isfinite(block).all() and block.min() >= 0):
            for name, value in zip(Tube._fields, self, strict=True):
                value = np.asarray(value, dtype=float)
                if np.any(~np.isfinite(value)) or np.any(value < 0):
                    raise ValueError(f"tube {name} must be finite and >= 0, got "
                                     f"{value if value.ndim == 0 else 'a bad per-step value'}")
        block.flags.writeable = False
        return Tube(*block)

    def plus(self, other: Tube) -> Tube:
        """The part-wise sum: tightening by ``self`` and then by ``other``."""
        return Tube(*(a + b for a, b in zip(self, other, strict=True)))

    def at(self, steps) -> Tube:
        """The tube of each step in ``steps`` (integer array): parts of the shape of ``steps``.

        Needs a per-step tube (:meth:`per_step`).
        """
        return Tube(*(part[steps] for part in self))

    def radii(self, points, start, steps) -> np.ndarray:
        """The ball radius ``offsets[t] + slopes[t]·||p - start||`` at positions ``(..., 2)``.

        ``steps`` (integers, of shape ``points.shape[:-1]``) index a per-step tube.
        """
        radius = self.offsets[steps]
        if self.is_sloped:
            radius = radius + self.slopes[steps] * np.linalg.norm(points - start, axis=-1)
        return radius

    def ends(self, points, start, steps) -> tuple[np.ndarray, np.ndarray]:
        """The ends ``p - back[t]·δ`` and ``p + front[t]·δ`` of the segment at each position.

        Both ``(..., 2)`` for positions ``(..., 2)``; ``steps`` as in :meth:`radii`.
        """
        delta = points - start
        return (points - self.back[steps][..., None] * delta,
                points + self.front[steps][..., None] * delta)

    def goal_radius(self, goal_radius: float, step: int) -> float:
        """The goal disc's radius contracted by the offset at ``step``: ``r - offsets[t]``."""
        return goal_radius - self.offsets[step]

    def segment_ends(self, step: int) -> list[int]:
        """Which ends of the segment at ``step`` a goal check must test, beyond the plain ball.

        ``[]`` when the tube there is one ball of constant radius (the tightened goal is then
        the disc of radius :meth:`goal_radius`); ``[0]`` (the position itself) for a ball whose
        radius grows with the displacement; ``[0, 1]`` (back and front end) for a capsule.
        """
        if self.back[step] > 0 or self.front[step] > 0:
            return [0, 1]
        return [0] if self.slopes[step] > 0 else []

    def goal_room(self, goal_radius: float, distance: float) -> np.ndarray:
        """Per step, the largest goal clearance any position has after tightening, ``(H + 1,)``.

        ``distance`` is that of the goal's centre from the start. For a ball tube the goal at
        step ``t`` is ``{p : ||p - g|| + k_t·||p - p_init|| <= r - m_t}``; by the triangle
        inequality the left side is at least ``min(k_t, 1)·||g - p_init||`` (attained at ``g``
        or at ``p_init``), so the goal is non-empty exactly where this is >= 0. A capsule's
        goal lies inside the ball's, so for it this is an upper bound (a goal it calls empty is
        empty).
        """
        return goal_radius - self.offsets - np.minimum(self.slopes, 1.0) * distance
