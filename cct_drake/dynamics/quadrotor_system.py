"""The planar quadrotor case study as a system (paper Sec. V-A (ii)): its section, its nominal
model (the learned network, or the equations) and its true systems, registered as the system
``quadrotor``.

The section is the dynamics parameters (:class:`~cct_drake.dynamics.quadrotor.QuadrotorDynamics`,
all of :class:`~cct_drake.dynamics.QuadrotorParams` but ``stochastic``) with its own keys; a
Drake-simulated true system's options are
:class:`~cct_drake.dynamics.DrakeQuadrotorParams`' fields (read from it with their types,
bounds and defaults). The learned nominal model is read from
a checkpoint (the one shipped in ``cct_drake/data`` trained for the section's dynamics, unless
the section names one), once per process and version of the file.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, fields
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Annotated, ClassVar, Literal

from pydantic import Field, create_model, model_validator

from cct_drake.bounds import PositiveInt
from cct_drake.dynamics.base import Dynamics
from cct_drake.dynamics.drake_quadrotor import DrakeQuadrotor, DrakeQuadrotorParams
from cct_drake.dynamics.learned import LearnedModel
from cct_drake.dynamics.mlp import MLPNetwork
from cct_drake.dynamics.quadrotor import PlanarQuadrotor, QuadrotorDynamics, QuadrotorParams
from cct_drake.dynamics.true_system import (
    Label,
    TrueSystem,
    check_unique_labels,
    label_of,
    or_plugged_in,
    own_true_systems,
)
from cct_drake.files import file_key, file_sha256
from cct_drake.registry import SYSTEMS, SystemKind
from cct_drake.sections import Section, params_fields

logger = logging.getLogger(__name__)

QuadrotorDynamicsConfig = QuadrotorDynamics
"""The training config's ``system`` section is the quadrotor's dynamics parameters."""


_DrakeOptions = create_model("_DrakeOptions", __base__=Section, **params_fields(
    DrakeQuadrotorParams, [f.name for f in fields(DrakeQuadrotorParams)]))


class QuadrotorTrueSystemConfig(_DrakeOptions):
    """One true quadrotor: the package's noisy equations (``simulator: analytic``, the
    paper's) or the vehicle simulated by Drake (``simulator: drake``,
    :mod:`cct_drake.dynamics.drake_quadrotor`, whose options are
    :class:`~cct_drake.dynamics.drake_quadrotor.DrakeQuadrotorParams`' fields, read from it).
    Both take the section's dynamics parameters and disturbance. ``label`` names its rows."""

    label: Label
    simulator: Literal["analytic", "drake"] = "analytic"

    @model_validator(mode="after")
    def _drake_options_for_drake(self):
        if self.simulator == "analytic":
            foreign = sorted(self.model_fields_set & set(_DrakeOptions.model_fields))
            if foreign:
                raise ValueError(f"{foreign[0]}: only a true system with simulator: drake "
                                 "takes this option")
        return self

    def drake_params(self) -> DrakeQuadrotorParams:
        """The simulated vehicle's options (:class:`DrakeQuadrotorParams`)."""
        return DrakeQuadrotorParams(**self.model_dump(include=set(_DrakeOptions.model_fields)))


@dataclass(frozen=True)
class QuadrotorSystemConfig(QuadrotorDynamics):
    """The planar quadrotor case study (paper Sec. V-A (ii)): one stochastic true system.

    The section is the dynamics parameters
    (:class:`~cct_drake.dynamics.quadrotor.QuadrotorDynamics`) with its own keys.
    ``nominal_model`` is the planners' model: a checkpoint path written by
    ``cct-drake train-nominal`` (relative paths are taken from the working directory), the
    checkpoint shipped in ``cct_drake/data`` when omitted, or ``analytic`` for the noiseless
    equations themselves. Each calibration plan is executed ``noise_draws_per_plan`` times on
    the true system (Rem. stochastic-dynamics). ``true_systems`` replaces the paper's one true
    system (labelled ``quadrotor``) by a list (:class:`QuadrotorTrueSystemConfig`: the
    equations, or the vehicle simulated by Drake); simulators plugged in by import path
    (``name: python``, :class:`~cct_drake.dynamics.true_system.PythonTrueSystemConfig`) stand
    beside them, or beside the paper's noisy quadrotor when the list names no other. Omitted,
    it dumps as configs did before (:data:`OMITTED_AT_DEFAULT`).
    """

    name: ClassVar[str] = "quadrotor"
    nominal_model: str | None = None
    noise_draws_per_plan: PositiveInt = 1
    true_systems: Annotated[list[or_plugged_in(QuadrotorTrueSystemConfig)] | None,
                            Field(min_length=1)] = None

    OMITTED_AT_DEFAULT: ClassVar[tuple[str, ...]] = ("true_systems",)

    def __post_init__(self):
        super().__post_init__()
        check_unique_labels([label_of(t) for t in self.true_systems or ()])


def quadrotor_params(system: QuadrotorDynamics, stochastic: bool) -> QuadrotorParams:
    """The dynamics parameters of a quadrotor config section, drawing the disturbance or not."""
    dynamics = {f.name: getattr(system, f.name) for f in fields(QuadrotorDynamics)}
    return QuadrotorParams(**dynamics, stochastic=stochastic)


def quadrotor_true_systems(system: QuadrotorSystemConfig) -> list[TrueSystem]:
    """The noisy quadrotor (paper Sec. V-A (ii)), or the ``true_systems`` of its own listed:
    the equations or the vehicle simulated by Drake."""
    params = quadrotor_params(system, stochastic=True)
    draws = system.noise_draws_per_plan
    own = own_true_systems(system)
    if not own:
        return [TrueSystem("quadrotor", PlanarQuadrotor(params), draws)]
    return [TrueSystem(spec.label, DrakeQuadrotor(params, spec.drake_params())
                       if spec.simulator == "drake" else PlanarQuadrotor(params), draws)
            for spec in own]


def quadrotor_from_identity(params: dict) -> Dynamics:
    """The true quadrotor of a calibration's identity (the equations, or Drake's vehicle)."""
    params = dict(params)
    if params.pop("simulator", None) != "drake":
        return PlanarQuadrotor(QuadrotorParams(**params))
    drake = {k: params.pop(k) for k in DrakeQuadrotorParams.__dataclass_fields__ if k in params}
    return DrakeQuadrotor(QuadrotorParams(**params), DrakeQuadrotorParams(**drake))


def quadrotor_nominal(system: QuadrotorSystemConfig) -> Dynamics:
    """The planners' model: the learned network of ``nominal_model`` (the shipped one trained
    for the section's dynamics when omitted), or the noiseless equations (``analytic``)."""
    analytic = PlanarQuadrotor(quadrotor_params(system, stochastic=False))
    if system.nominal_model == "analytic":
        return analytic
    path = system.nominal_model or str(shipped_quadrotor_model(system))
    try:
        network = load_network(path)
    except OSError as err:
        raise ValueError(f"system.nominal_model: cannot read {path} ({err.strerror})") from None
    _check_trained_for(network, system)
    return LearnedModel(network, analytic, source=path, checkpoint_sha256=file_sha256(path))


SHIPPED_QUADROTOR_MODEL = Path(str(resources.files("cct_drake") / "data" / "quadrotor_mlp.pt"))
"""The learned quadrotor model for Δt = 0.01 s, trained by
``experiments/configs/train_quadrotor_nominal_dt0.01.yaml``."""

SHIPPED_QUADROTOR_MODELS = (
    SHIPPED_QUADROTOR_MODEL,
    SHIPPED_QUADROTOR_MODEL.with_name("quadrotor_mlp_dt0.001.pt"),
)
"""Every shipped learned quadrotor model; a config that names none gets the one trained for
its dynamics (:func:`shipped_quadrotor_model`). The Δt = 0.001 s model is trained by
``experiments/configs/train_quadrotor_nominal.yaml`` (the paper-faithful setting)."""


def shipped_quadrotor_model(system: QuadrotorDynamics) -> Path:
    """The shipped checkpoint trained for the dynamics of ``system``.

    Raises
    ------
    ValueError
        No shipped model was trained for them: one line naming, per checkpoint, the first
        field that differs (or why it cannot be read).
    """
    reasons = []
    for path in SHIPPED_QUADROTOR_MODELS:
        try:
            mismatch = _trained_mismatch(load_network(str(path), announce=False), system)
        except OSError as err:
            mismatch = f"cannot read it ({err.strerror})"
        if mismatch is None:
            return path
        reasons.append(f"{path.name}: {mismatch}")
    raise ValueError(f"no shipped nominal model fits ({'; '.join(reasons)}); set "
                     "system.nominal_model or train one with cct-drake train-nominal")


def load_network(path: str, announce: bool = True) -> MLPNetwork:
    """The network of a checkpoint, read once per process and version of the file (every task
    builds the model); ``announce`` logs its path once (the model a run plans with)."""
    key = file_key(path)
    if announce:
        _announce(*key)
    return _load_network(*key)


@lru_cache(maxsize=8)
def _announce(path: str, mtime_ns: int, size: int) -> None:
    logger.info("loading the learned nominal model %s", path)


@lru_cache(maxsize=8)
def _load_network(path: str, mtime_ns: int, size: int) -> MLPNetwork:
    return MLPNetwork.load(path)


def _trained_mismatch(network: MLPNetwork, system: QuadrotorDynamics) -> str | None:
    """The first dynamics field the network was trained with another value of, or None.

    The noise does not enter the noiseless training data; everything else shapes it.
    """
    trained = network.metadata.get("system", {})
    for key in (f.name for f in fields(QuadrotorDynamics)):
        if key in ("noise_std", "noise_clip") or key not in trained:
            continue
        if abs(trained[key] - getattr(system, key)) > 1e-12:
            return f"system.{key} trained with {trained[key]:g}, the config has " \
                   f"{getattr(system, key):g}"
    return None


def _check_trained_for(network: MLPNetwork, system: QuadrotorDynamics) -> None:
    mismatch = _trained_mismatch(network, system)
    if mismatch is not None:
        raise ValueError(f"{mismatch}: the nominal model does not fit; retrain with "
                         "cct-drake train-nominal")


SYSTEMS.register(SystemKind(QuadrotorSystemConfig, quadrotor_nominal, quadrotor_true_systems,
                            quadrotor_from_identity))
