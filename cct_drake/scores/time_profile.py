"""Time profiles: the shape ``R = max_t e_t / σ_t``, with tube radius ``r_t = q·σ_t·ρ_t``.

The tube is thin where the deviation is small (near the start) and wide where it has had time
to grow. A profile is fixed by the config (:class:`PowerProfile`) or fitted on a split of the
calibration problems (:func:`fit_profile`).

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
from typing import ClassVar, Literal

import numpy as np
from pydantic import model_serializer, model_validator

from cct_drake.bounds import PositiveFloat, Probability
from cct_drake.registry import SCORES, Kind
from cct_drake.scores.base import (
    Norm,
    Score,
    ScoreConfig,
    positive_floor,
    score_class,
    score_from_dict,
)
from cct_drake.scores.full_state import FullStateScore
from cct_drake.scores.sup import Sup


class Profile(Sup, abc.ABC):
    """A tube profile ``σ_t > 0``: the :class:`~cct_drake.scores.sup.Sup` shape with
    ``s_t = σ_t``."""

    kind: str
    fit_indices: tuple[int, ...] = ()
    """Calibration problems the profile was fitted on (none for a config-fixed one)."""

    @abc.abstractmethod
    def values(self, n_states: int) -> np.ndarray:
        """``σ_0 .. σ_{n_states - 1}``, all positive."""

    @abc.abstractmethod
    def to_dict(self) -> dict:
        """The profile's parameters, enough to rebuild it (:func:`profile_from_dict`)."""

    def unit_radii(self, n_states: int) -> np.ndarray:
        """``s_t = σ_t``, ``(n_states,)``."""
        return self.values(n_states)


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
    floor = positive_floor(floor)
    return FittedProfile(np.maximum(np.maximum.accumulate(dev.max(axis=0)), floor),
                         tuple(fit_indices))


def profile_from_dict(data: dict) -> Profile:
    """Rebuild a profile saved with :meth:`Profile.to_dict`."""
    kind = data.get("kind")
    if kind == PowerProfile.kind:
        return PowerProfile(float(data["dt"]), float(data["power"]), float(data["floor"]))
    if kind == FittedProfile.kind:
        return FittedProfile(np.asarray(data["sigma"], dtype=float), tuple(data["fit_indices"]))
    known = sorted([FittedProfile.kind, PowerProfile.kind])
    raise ValueError(f"unknown profile kind {kind!r}; known: {known}")


class TimeNormalizedScore(Score):
    """``R = max_t d_t / σ_t`` for a base deviation ``d_t`` and a fixed profile ``σ_t``.

    Parameters
    ----------
    profile : Profile
        ``σ_t``, fixed independently of the problems whose scores give the quantile.
    base : Score
        The score whose measure is used (full-state, position or displacement-normalized: a
        plain maximum over the steps); its shape is replaced by the profile.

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

    def __init__(self, profile: Profile, base: Score | None = None):
        self.base = base if base is not None else FullStateScore()
        if type(self.base.shape) is not Sup:
            raise ValueError("the base of a time-normalized score must be a plain maximum over "
                             f"the steps (not time-normalized or a capsule), got {self.base!r}")
        super().__init__(self.base.measure, profile)

    @property
    def profile(self) -> Profile:
        """``σ_t`` (the score's shape)."""
        return self.shape

    def to_dict(self):
        return {"name": self.name, "base": self.base.to_dict(), "profile": self.profile.to_dict()}

    @classmethod
    def from_dict(cls, data):
        return cls(profile_from_dict(data["profile"]), score_from_dict(data["base"]))

    @classmethod
    def from_spec(cls, spec, dynamics, fit_envelopes=None, fit_indices=()):
        """The profile is ``spec.profile``: ``fitted`` on ``fit_envelopes`` or ``power``."""
        base = score_class(spec.norm).from_spec(spec, dynamics)
        if spec.profile == FittedProfile.kind:
            return cls(fit_profile(fit_envelopes, fit_indices, spec.floor), base)
        return cls(PowerProfile(dynamics.dt, spec.power, spec.floor), base)

    @classmethod
    def measure_for(cls, spec, dynamics):
        return score_class(spec.norm).measure_for(spec, dynamics)

    def __repr__(self):
        return f"TimeNormalizedScore({self.profile.kind}, base={self.base.name!r})"


class TimeNormalizedScoreConfig(ScoreConfig):
    """The deviation of ``norm`` divided by a time profile, ``power`` or ``fitted``."""

    name: ClassVar[str] = "time-normalized"
    norm: Norm = "full-state"
    profile: Literal["power", "fitted"] = "fitted"
    power: PositiveFloat = 1.0
    fit_fraction: Probability = 0.3
    floor: PositiveFloat = 1e-3

    @property
    def fitted(self) -> bool:
        return self.profile == "fitted"

    @model_validator(mode="after")
    def _profile_options(self):
        other = "power" if self.fitted else "fit_fraction"
        if other in self.model_fields_set:
            owner = "power" if other == "power" else "fitted"
            raise ValueError(f"{other}: only the {owner} profile takes this option")
        return self

    @model_serializer(mode="wrap")
    def _dump_profile_options(self, handler):
        # Only the chosen profile's option is dumped, so that a dumped config validates again.
        data = handler(self)
        data.pop("power" if self.fitted else "fit_fraction")
        return data


SCORES.register(Kind(TimeNormalizedScoreConfig, TimeNormalizedScore))
