"""Nonconformity scores: how far a true trajectory strays from its nominal one.

A score turns a pair of trajectories into per-step deviations ``d_t`` and fixes the *shape* of
the tube that the conformal quantile ``q`` buys: a time profile ``s_t > 0`` and a scale
``ρ_t = a + b·||p̂_t - p̂_0|| > 0`` of the nominal state (``a = 1, b = 0`` unless the score
says otherwise), with tube radius ``r_t = q·s_t·ρ_t``. The score of one trajectory pair is
``R = max_t (d_t / ρ_t) / s_t``, so that

    R <= q   exactly when   d_t <= q·s_t·ρ_t  for every step t.

The calibration score of a problem is the largest ``R`` over its calibration plans (and noise
draws) (paper eq. ``ideal-score``, Rem. ``practical-score``). Since ``s_t`` is shared by the
plans, that is ``max_t e_t / s_t`` with ``e_t`` the largest *normalized* deviation
``d_t / ρ_t`` at step ``t`` over the plans (their *envelope*), which
:meth:`TrajectoryScore.from_deviations` takes. In the plane the tube is the per-step margin
``q·s_t·a + q·s_t·b·||p - p_init||`` of :class:`~cct_drake.problems.PlanningProblem`
(:meth:`TrajectoryScore.tube`).

The scores
----------
``full-state`` (:class:`FullStateScore`, the paper's)
    ``d_t = ||x_t - x̂_t||_2`` over the whole state and ``s_t = 1``: one radius ``q`` at every
    step.
``position`` (:class:`PositionScore`)
    ``d_t`` is the norm over the position coordinates only, ``s_t = 1``. The free and goal
    sets are cylinders ``{x : p(x) ∈ F}`` over planar sets ``F``, so ``p(x_t) ∈ F`` follows
    from ``||p(x_t) - p(x̂_t)|| <= q`` and the disc ``B(p(x̂_t), q) ⊆ F`` -- which is what the
    certificate checks -- whatever the other coordinates do. The guarantee is unchanged and
    ``d_t`` is never larger than the full-state one, so ``q`` is never larger either.
``time-normalized`` (:class:`TimeNormalizedScore`)
    ``d_t`` of a base score (full-state or position) divided by a profile ``σ_t > 0``:
    ``R = max_t d_t / σ_t`` and ``r_t = q·σ_t``. The tube is thin where the deviation is
    small (near the start) and wide where it has had time to grow.
``displacement-normalized`` (:class:`DisplacementNormalizedScore`)
    ``d_t`` of a base score divided by ``ρ_t = floor + ||p̂_t - p̂_0||``, how far the nominal
    trajectory has moved from the start: ``r_t = q·(floor + ||p̂_t - p̂_0||)``. It suits model
    errors that scale with the motion (a speed or gain error: the Dubins slowdown deviates by
    exactly ``β·||p̂_t - p̂_0||``), and the tube is thin wherever the plan stays near the start
    whatever the time. ``ρ_t`` is a fixed function of the nominal trajectory, chosen before any
    score is seen, so the argument below applies unchanged: ``P(d_t <= q_α·ρ_t for all t) >=
    1 - α``.
``displacement-capsule`` (:class:`DisplacementCapsuleScore`)
    The position deviation measured in the frame of the displacement ``δ_t = p̂_t - p̂_0``:
    the tube at step ``t`` is the capsule of radius ``q·c·ρ_t`` around the segment from
    ``p̂_t - q·a·δ_t`` to ``p̂_t + q·b·δ_t``, and ``R`` is the smallest ``q`` whose capsules
    hold the true positions at every step (the gauge of a convex set, so ``R <= q`` exactly
    when every ``p_t`` lies in its capsule). The shape ``(a, b, c)`` is fitted on a split of
    the calibration problems, like a fitted profile: a model error that drags the robot back
    towards its start (the Dubins slowdown: ``p_t - p̂_t = -β·δ_t``) gives a thin capsule that
    reaches back along ``δ_t`` instead of a ball as wide as it is long. Guarantee: ``P(p_t ∈
    capsule_t(q_α) for all t) >= 1 - α``, by the argument below.

Why the time-normalized score keeps the guarantee
--------------------------------------------------
Let ``I_q`` be the calibration problems whose scores give the quantile and ``σ`` a profile
that is a function only of things independent of them: the config (:class:`PowerProfile`,
``σ_t = max((t·Δt)^p, floor)``), or other calibration problems ``I_f`` with ``I_f ∩ I_q = ∅``
(:func:`fit_profile`). The problems are drawn i.i.d., so conditionally on ``σ`` the scores
``R_i, i ∈ I_q``, and the score ``R`` of a fresh test problem are still i.i.d., hence
exchangeable, and the split-conformal argument gives ``P(R <= q_α | σ) >= 1 - α``;
averaging over ``σ``,

    P(||x_t - x̂_t|| <= q_α·σ_t  for all t) >= 1 - α,

jointly over the fit split, the quantile split and the test problem. Had ``σ`` been fitted on
``I_q`` itself, the calibration scores would be computed with a profile adapted to them (the
envelope profile makes every ``R_i <= 1``) while the test score is not, exchangeability fails
and coverage drops below ``1 - α``; :class:`~cct_drake.conformal.calibration.Calibration`
therefore refuses a score whose profile was fitted on any of its own problems.

At ``t = 0`` both trajectories start at ``x_init``, so ``d_0 = 0`` and any ``σ_0 > 0``
satisfies the guarantee at that step; the profiles use their floor there, which keeps
``d_0 / σ_0 = 0`` defined and makes the start's radius ``q·floor`` negligible instead of
eroding the free space around the start.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np

from cct_drake.problems import Tube


class TrajectoryScore(abc.ABC):
    """A nonconformity score over trajectories: deviations and the tube's shape."""

    name: str
    scale_terms: tuple[float, float] = (1.0, 0.0)
    """``(a, b)`` of the state scale ``ρ_t = a + b·||p̂_t - p̂_0||`` (plain scores: ``ρ = 1``)."""

    @abc.abstractmethod
    def deviations(self, nominal_states, true_states) -> np.ndarray:
        """Per-step deviations ``(..., T + 1)`` of trajectories ``(..., T + 1, n)``."""

    @abc.abstractmethod
    def unit_radii(self, n_states: int) -> np.ndarray:
        """The time profile ``s_t > 0`` of ``n_states`` steps, ``(n_states,)``."""

    @property
    def fit_indices(self) -> tuple[int, ...]:
        """Calibration problems the score was fitted on (none unless it has a fitted profile)."""
        return ()

    def scale(self, nominal_states) -> np.ndarray:
        """The state scale ``ρ_t`` along nominal trajectories ``(..., T + 1, n)``."""
        return np.ones(np.shape(nominal_states)[:-1])

    def empty_envelope(self, n_states: int) -> np.ndarray:
        """The envelope of no plans (zeros), shaped like :meth:`normalized_deviations`."""
        return np.zeros(n_states)

    def normalized_deviations(self, nominal_states, true_states) -> np.ndarray:
        """``d_t / ρ_t``, ``(..., T + 1)``: what a problem's envelope collects."""
        return self.deviations(nominal_states, true_states) / self.scale(nominal_states)

    def tube(self, q: float, n_states: int) -> Tube:
        """The tube at quantile ``q`` over ``n_states`` steps, as planar margins: balls of
        radius ``r_t = offsets[t] + slopes[t]·||p̂_t - p̂_0||``."""
        a, b = self.scale_terms
        radii = float(q) * self.unit_radii(n_states)
        return Tube(a * radii, b * radii)

    def from_deviations(self, deviations) -> float:
        """``max_t e_t / s_t`` over normalized deviations ``(..., T + 1)`` (e.g. an envelope)."""
        dev = np.asarray(deviations, dtype=float)
        return float(np.max(dev / self.unit_radii(dev.shape[-1])))

    def score(self, nominal_states, true_states) -> float:
        """The score ``R`` of one or more trajectory pairs ``(..., T + 1, n)``."""
        return self.from_deviations(self.normalized_deviations(nominal_states, true_states))

    def to_dict(self) -> dict:
        return {"name": self.name}


def _norm(diff: np.ndarray) -> np.ndarray:
    return np.sqrt(np.sum(diff * diff, axis=-1))


class FullStateScore(TrajectoryScore):
    """The paper's score: ``||x_t - x̂_t||_2`` over the full state, one radius for every step.

    Example
    -------
    >>> import numpy as np
    >>> FullStateScore().score(np.zeros((3, 2)), np.array([[0, 0], [3, 4], [1, 0]]))
    5.0
    """

    name = "full-state"

    def deviations(self, nominal_states, true_states):
        return _norm(np.asarray(true_states, dtype=float) - np.asarray(nominal_states, dtype=float))

    def unit_radii(self, n_states):
        return np.ones(n_states)


class PositionScore(TrajectoryScore):
    """``||p(x_t) - p(x̂_t)||_2`` over the position coordinates only, one radius for every step.

    Parameters
    ----------
    position_indices : tuple of int
        The state coordinates the free and goal sets depend on (``Dynamics.position_indices``).

    Example
    -------
    >>> import numpy as np
    >>> PositionScore((0, 1)).score(np.zeros((2, 3)), np.array([[0, 0, 0], [3, 4, 9]]))
    5.0
    """

    name = "position"

    def __init__(self, position_indices=(0, 1)):
        self.position_indices = tuple(int(i) for i in position_indices)
        if not self.position_indices or len(set(self.position_indices)) != len(
            self.position_indices
        ):
            raise ValueError(f"position_indices must be non-empty and distinct, got "
                             f"{position_indices}")

    def deviations(self, nominal_states, true_states):
        idx = list(self.position_indices)
        diff = np.asarray(true_states, dtype=float)[..., idx] - np.asarray(
            nominal_states, dtype=float
        )[..., idx]
        return _norm(diff)

    def unit_radii(self, n_states):
        return np.ones(n_states)

    def to_dict(self):
        return {"name": self.name, "position_indices": list(self.position_indices)}

    def __repr__(self):
        return f"PositionScore({self.position_indices})"


# ---------------------------------------------------------------------- profiles σ_t


class Profile(abc.ABC):
    """A fixed tube profile ``σ_t > 0`` for :class:`TimeNormalizedScore`."""

    kind: str
    fit_indices: tuple[int, ...] = ()
    """Calibration problems the profile was fitted on (none for a config-fixed one)."""

    @abc.abstractmethod
    def values(self, n_states: int) -> np.ndarray:
        """``σ_0 .. σ_{n_states - 1}``, all positive."""

    @abc.abstractmethod
    def to_dict(self) -> dict:
        """The profile's parameters, enough to rebuild it (:func:`profile_from_dict`)."""


@dataclass(frozen=True)
class PowerProfile(Profile):
    """``σ_t = max((t·Δt)^p, floor)``, a family fixed by the config.

    Attributes
    ----------
    dt : float
        Time step in seconds.
    power : float
        Exponent ``p > 0``; ``p = 1`` suits a deviation growing linearly in time (the Dubins
        slowdown), ``p = 1/2`` a random walk.
    floor : float
        Lower bound of ``σ_t`` (in s^p), which sets ``σ_0``.
    """

    dt: float
    power: float = 1.0
    floor: float = 1e-3
    kind = "power"

    def __post_init__(self):
        if not (self.dt > 0 and self.power > 0 and self.floor > 0):
            raise ValueError("dt, power and floor of a power profile must be positive")

    def values(self, n_states):
        return np.maximum((np.arange(n_states) * self.dt) ** self.power, self.floor)

    def to_dict(self):
        return {"kind": self.kind, "dt": self.dt, "power": self.power, "floor": self.floor}


@dataclass(frozen=True, eq=False)
class FittedProfile(Profile):
    """A profile fitted on a split of the calibration problems (:func:`fit_profile`).

    Attributes
    ----------
    sigma : numpy.ndarray, shape (L,)
        ``σ_0 .. σ_{L-1}``; later steps reuse ``σ_{L-1}`` (the profile is non-decreasing,
        so that is its largest value).
    fit_indices : tuple of int
        The calibration problems it was fitted on; they must not give the quantile.
    """

    sigma: np.ndarray
    fit_indices: tuple[int, ...]
    kind = "fitted"

    def __post_init__(self):
        sigma = np.asarray(self.sigma, dtype=float).ravel()
        if sigma.size == 0 or np.any(~np.isfinite(sigma)) or np.any(sigma <= 0):
            raise ValueError("a fitted profile needs finite, positive values")
        object.__setattr__(self, "sigma", sigma)
        object.__setattr__(self, "fit_indices", tuple(int(i) for i in self.fit_indices))
        if not self.fit_indices:
            raise ValueError("a fitted profile must name the problems it was fitted on")

    def values(self, n_states):
        return self.sigma[np.minimum(np.arange(n_states), self.sigma.size - 1)]

    def to_dict(self):
        return {"kind": self.kind, "sigma": self.sigma.tolist(),
                "fit_indices": list(self.fit_indices)}


def fit_profile(fit_deviations, fit_indices, floor: float = 1e-3) -> FittedProfile:
    """The envelope profile of the fit split: ``σ_t = max(max_{s<=t} max_i e_{i,s}, floor)``.

    The running maximum makes ``σ`` non-decreasing, which smooths the few last steps that only
    the longest plans reach and gives a sensible value past them.

    Parameters
    ----------
    fit_deviations : array_like, shape (k, H + 1)
        Per-step deviation envelope of each fit-split problem (max over its plans and noise
        draws; zero after its plans end).
    fit_indices : sequence of int, length k
        Indices of those calibration problems (recorded, so that a calibration can refuse
        to take its quantile on them).
    floor : float
        Lower bound of ``σ_t`` (deviation units); it sets ``σ_0`` since ``e_0 = 0``.
    """
    dev = np.atleast_2d(np.asarray(fit_deviations, dtype=float))
    if len(fit_indices) != dev.shape[0]:
        raise ValueError(f"{len(fit_indices)} fit indices for {dev.shape[0]} deviation rows")
    if not floor > 0:
        raise ValueError(f"the profile floor must be positive, got {floor}")
    return FittedProfile(np.maximum(np.maximum.accumulate(dev.max(axis=0)), floor),
                         tuple(fit_indices))


def profile_from_dict(data: dict) -> Profile:
    """Rebuild a profile saved with :meth:`Profile.to_dict`."""
    kind = data.get("kind")
    if kind == PowerProfile.kind:
        return PowerProfile(float(data["dt"]), float(data["power"]), float(data["floor"]))
    if kind == FittedProfile.kind:
        return FittedProfile(np.asarray(data["sigma"], dtype=float), tuple(data["fit_indices"]))
    raise ValueError(f"unknown profile kind {kind!r}; known: ['fitted', 'power']")


class TimeNormalizedScore(TrajectoryScore):
    """``R = max_t d_t / σ_t`` for a base deviation ``d_t`` and a fixed profile ``σ_t``.

    Parameters
    ----------
    profile : Profile
        ``σ_t``, fixed independently of the problems whose scores give the quantile.
    base : TrajectoryScore
        The deviation measured (full-state or position); its own profile is ignored.

    Example
    -------
    >>> import numpy as np
    >>> score = TimeNormalizedScore(PowerProfile(dt=0.5, power=1.0))
    >>> true = np.array([[0.0, 0.0], [0.1, 0.0], [0.3, 0.0]])
    >>> round(score.score(np.zeros((3, 2)), true), 6)  # max(0.1 / 0.5, 0.3 / 1.0)
    0.3
    >>> tube = score.tube(0.3, 3)
    >>> tube.offsets.round(6).tolist(), tube.slopes.tolist()
    ([0.0003, 0.15, 0.3], [0.0, 0.0, 0.0])
    """

    name = "time-normalized"

    def __init__(self, profile: Profile, base: TrajectoryScore | None = None):
        self.profile = profile
        self.base = base if base is not None else FullStateScore()
        if isinstance(self.base, TimeNormalizedScore):
            raise ValueError("the base of a time-normalized score must not be time-normalized")
        self.scale_terms = self.base.scale_terms

    @property
    def fit_indices(self):
        return self.profile.fit_indices

    def deviations(self, nominal_states, true_states):
        return self.base.deviations(nominal_states, true_states)

    def scale(self, nominal_states):
        return self.base.scale(nominal_states)

    def unit_radii(self, n_states):
        return self.profile.values(n_states)

    def to_dict(self):
        return {"name": self.name, "base": self.base.to_dict(), "profile": self.profile.to_dict()}

    def __repr__(self):
        return f"TimeNormalizedScore({self.profile.kind}, base={self.base.name!r})"


class DisplacementNormalizedScore(TrajectoryScore):
    """``R = max_t d_t / (floor + ||p̂_t - p̂_0||)``: deviation per unit of distance travelled.

    Parameters
    ----------
    base : TrajectoryScore
        The plain deviation measured (full-state or position).
    position_indices : tuple of int
        The nominal state's position coordinates (``Dynamics.position_indices``).
    floor : float
        Added to the displacement (workspace units) so that ``ρ_t > 0``; it is the tube's
        radius per unit ``q`` at the start, where ``d_0 = 0``.

    Example
    -------
    >>> import numpy as np
    >>> score = DisplacementNormalizedScore(PositionScore(), floor=1.0)
    >>> nominal = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]])
    >>> round(score.score(nominal, 0.9 * nominal), 12)  # max(0.1 / 2, 0.3 / 4)
    0.075
    >>> tube = score.tube(0.5, 3)  # r_t = 0.5 + 0.5 ||p_t - p_0||
    >>> tube.offsets.tolist(), tube.slopes.tolist()
    ([0.5, 0.5, 0.5], [0.5, 0.5, 0.5])
    """

    name = "displacement-normalized"

    def __init__(self, base: TrajectoryScore | None = None, position_indices=(0, 1),
                 floor: float = 1e-3):
        self.base = base if base is not None else FullStateScore()
        if type(self.base) not in (FullStateScore, PositionScore):
            raise ValueError("the base of a displacement-normalized score must be a plain score")
        self.position_indices = tuple(int(i) for i in position_indices)
        if len(self.position_indices) != 2:
            raise ValueError(f"need two position indices, got {position_indices}")
        if not floor > 0:
            raise ValueError(f"the displacement floor must be positive, got {floor}")
        self.floor = float(floor)
        self.scale_terms = (self.floor, 1.0)

    def deviations(self, nominal_states, true_states):
        return self.base.deviations(nominal_states, true_states)

    def scale(self, nominal_states):
        pos = np.asarray(nominal_states, dtype=float)[..., list(self.position_indices)]
        return self.floor + _norm(pos - pos[..., :1, :])

    def unit_radii(self, n_states):
        return np.ones(n_states)

    def to_dict(self):
        return {"name": self.name, "base": self.base.to_dict(),
                "position_indices": list(self.position_indices), "floor": self.floor}

    def __repr__(self):
        return f"DisplacementNormalizedScore(base={self.base.name!r}, floor={self.floor})"


@dataclass(frozen=True)
class CapsuleComponents:
    """What a problem's envelope collects for :class:`DisplacementCapsuleScore`.

    The components do not depend on the capsule's shape, so they can be gathered before the
    shape is fitted on them (:func:`fit_capsule`).

    Attributes
    ----------
    position_indices : tuple of int
    floor : float
        Added to the displacement (workspace units), so that ``ρ > 0`` at the start.
    """

    position_indices: tuple[int, int] = (0, 1)
    floor: float = 1e-3

    def __post_init__(self):
        object.__setattr__(self, "position_indices", tuple(int(i) for i in self.position_indices))
        if not self.floor > 0:
            raise ValueError(f"the displacement floor must be positive, got {self.floor}")

    def normalized_deviations(self, nominal_states, true_states) -> np.ndarray:
        """Per-step ``(back, front, perp, 1 - w)`` of position deviations, ``(..., 4, T + 1)``.

        With ``δ = p̂_t - p̂_0``, ``d = ||δ||``, ``ρ = floor + d`` and ``e = p_t - p̂_t``:
        ``back`` and ``front`` are the parts of ``e`` along ``-δ`` and ``+δ``, ``perp`` the
        length of its part across ``δ``, all divided by ``ρ``; ``w = d / ρ``. A capsule's gauge
        grows with the first three and with ``1 - w``, so the component-wise maximum over plans
        bounds every plan's gauge from above.
        """
        idx = list(self.position_indices)
        p_nom = np.asarray(nominal_states, dtype=float)[..., idx]
        err = np.asarray(true_states, dtype=float)[..., idx] - p_nom
        delta = p_nom - p_nom[..., :1, :]
        d = _norm(delta)
        rho = self.floor + d
        unit = np.where(d[..., None] > 0, delta / np.where(d > 0, d, 1.0)[..., None], 0.0)
        along = np.sum(err * unit, axis=-1)
        across = _norm(err - along[..., None] * unit)
        return np.stack([np.maximum(-along, 0.0) / rho, np.maximum(along, 0.0) / rho,
                         across / rho, self.floor / rho], axis=-2)

    def empty_envelope(self, n_states: int) -> np.ndarray:
        """The envelope of no plans, ``(4, n_states)``."""
        return np.zeros((4, n_states))


def _capsule_gauge(reach, perp, w, extent, width, iterations: int = 60):
    """Least ``q`` with ``max(reach - q·extent·w, 0)² + perp² <= (q·width)²`` (bisection)."""
    reach, perp, w = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (reach, perp, w)))
    lo = np.zeros(reach.shape)
    hi = np.hypot(reach, perp) / width  # the ball alone holds the point at this q
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        inside = np.maximum(reach - mid * extent * w, 0.0) ** 2 + perp**2 <= (mid * width) ** 2
        hi = np.where(inside, mid, hi)
        lo = np.where(inside, lo, mid)
    return hi


class DisplacementCapsuleScore(TrajectoryScore):
    """Deviation measured against a capsule along the displacement from the start.

    Parameters
    ----------
    back, front, width : float
        The capsule's shape at ``q = 1``: it reaches ``back·δ_t`` towards the start and
        ``front·δ_t`` away from it, with radius ``width·(floor + ||δ_t||)``; ``width > 0``.
    fit_indices : tuple of int
        The calibration problems the shape was fitted on (:func:`fit_capsule`).
    position_indices : tuple of int
    floor : float
        Added to the displacement in the capsule's radius (workspace units).

    Example
    -------
    >>> import numpy as np
    >>> score = DisplacementCapsuleScore(0.2, 0.0, 0.01, fit_indices=(0,))
    >>> nominal = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]])
    >>> # dragged back by 0.2 of the way: the reach and the radius share it, 0.2 / (0.2 + 0.01)
    >>> round(score.score(nominal, 0.8 * nominal), 3)
    0.952
    >>> score.tube(1.0, 3).back.tolist()
    [0.2, 0.2, 0.2]
    """

    name = "displacement-capsule"

    def __init__(self, back: float, front: float, width: float, fit_indices=(),
                 position_indices=(0, 1), floor: float = 1e-3):
        self.back, self.front, self.width = float(back), float(front), float(width)
        if not (self.back >= 0 and self.front >= 0 and self.width > 0):
            raise ValueError("a capsule needs back, front >= 0 and width > 0, got "
                             f"{(back, front, width)}")
        self.components = CapsuleComponents(position_indices, floor)
        self._fit_indices = tuple(int(i) for i in fit_indices)

    @property
    def fit_indices(self):
        return self._fit_indices

    @property
    def position_indices(self) -> tuple[int, int]:
        return self.components.position_indices

    @property
    def floor(self) -> float:
        return self.components.floor

    def deviations(self, nominal_states, true_states):
        return PositionScore(self.position_indices).deviations(nominal_states, true_states)

    def empty_envelope(self, n_states):
        return self.components.empty_envelope(n_states)

    def normalized_deviations(self, nominal_states, true_states):
        """The capsule components ``(..., 4, T + 1)`` (:class:`CapsuleComponents`)."""
        return self.components.normalized_deviations(nominal_states, true_states)

    def unit_radii(self, n_states):
        return np.ones(n_states)

    def from_deviations(self, deviations):
        comp = np.asarray(deviations, dtype=float)
        back, front, perp = comp[..., 0, :], comp[..., 1, :], comp[..., 2, :]
        w = 1.0 - comp[..., 3, :]
        gauge = np.maximum(_capsule_gauge(back, perp, w, self.back, self.width),
                           _capsule_gauge(front, perp, w, self.front, self.width))
        return float(np.max(gauge))

    def tube(self, q, n_states):
        q = float(q)
        ones = np.ones(n_states)
        return Tube(q * self.width * self.floor * ones, q * self.width * ones,
                    q * self.back * ones, q * self.front * ones)

    def to_dict(self):
        return {"name": self.name, "back": self.back, "front": self.front, "width": self.width,
                "fit_indices": list(self.fit_indices),
                "position_indices": list(self.position_indices), "floor": self.floor}

    def __repr__(self):
        return (f"DisplacementCapsuleScore(back={self.back:.4g}, front={self.front:.4g}, "
                f"width={self.width:.4g})")


def fit_capsule(fit_components, fit_indices, position_indices=(0, 1), floor: float = 1e-3,
                min_width: float = 0.01) -> DisplacementCapsuleScore:
    """The capsule that just holds the fit split's deviations: ``back``, ``front`` and
    ``width`` are the largest back, front and across components over its problems and steps
    (the width at least ``min_width`` times the longer reach, so the tube is never flat).

    Parameters
    ----------
    fit_components : array_like, shape (k, 4, H + 1)
        Component envelopes (:class:`CapsuleComponents`, maxima over each problem's plans)
        of the fit-split problems.
    fit_indices : sequence of int, length k
    """
    comp = np.asarray(fit_components, dtype=float)
    if comp.ndim != 3 or comp.shape[1] != 4 or len(fit_indices) != comp.shape[0]:
        raise ValueError(f"need ({len(fit_indices)}, 4, H + 1) capsule components, got "
                         f"{comp.shape}")
    back, front, perp = (float(comp[:, i].max()) for i in range(3))
    width = max(perp, min_width * max(back, front), 1e-12)
    return DisplacementCapsuleScore(back, front, width, tuple(fit_indices), position_indices,
                                    floor)


def score_from_dict(data: dict) -> TrajectoryScore:
    """Rebuild a score saved with :meth:`TrajectoryScore.to_dict`."""
    name = data.get("name")
    if name == FullStateScore.name:
        return FullStateScore()
    if name == PositionScore.name:
        return PositionScore(tuple(data["position_indices"]))
    if name == TimeNormalizedScore.name:
        return TimeNormalizedScore(profile_from_dict(data["profile"]),
                                   score_from_dict(data["base"]))
    if name == DisplacementNormalizedScore.name:
        return DisplacementNormalizedScore(score_from_dict(data["base"]),
                                           tuple(data["position_indices"]), float(data["floor"]))
    if name == DisplacementCapsuleScore.name:
        return DisplacementCapsuleScore(data["back"], data["front"], data["width"],
                                        tuple(data["fit_indices"]),
                                        tuple(data["position_indices"]), data["floor"])
    known = [FullStateScore.name, PositionScore.name, TimeNormalizedScore.name,
             DisplacementNormalizedScore.name, DisplacementCapsuleScore.name]
    raise ValueError(f"unknown score {name!r}; known: {sorted(known)}")
