"""Range-constrained field types, shared by the option dataclasses and the configs.

An option dataclass (:class:`~cct_drake.planners.RRTOptions`,
:class:`~cct_drake.dynamics.DubinsParams`, ...) declares its fields with these types, so that a
config section that *is* the dataclass refuses an out-of-range value with a message naming the
key (pydantic reads the bounds from the annotation; constructing the dataclass directly in
Python ignores them, and its own ``__post_init__`` checks what must always hold).
:data:`STRICT` is the pydantic config of every such dataclass: unknown keys are errors,
numbers are finite.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, ConfigDict, Field

STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)
"""``__pydantic_config__`` of an option dataclass used as a config section."""

Probability = Annotated[float, Field(gt=0.0, lt=1.0)]
UnitInterval = Annotated[float, Field(ge=0.0, le=1.0)]
Fraction = Annotated[float, Field(ge=0.0, lt=1.0)]
PositiveFloat = Annotated[float, Field(gt=0.0)]
NonNegativeFloat = Annotated[float, Field(ge=0.0)]
PositiveInt = Annotated[int, Field(ge=1)]
NonNegativeInt = Annotated[int, Field(ge=0)]


def _ordered(pair):
    if pair[0] > pair[1]:
        raise ValueError("must be [min, max] with min <= max")
    return pair


PositiveFloatRange = Annotated[tuple[PositiveFloat, PositiveFloat], AfterValidator(_ordered)]
PositiveIntRange = Annotated[tuple[PositiveInt, PositiveInt], AfterValidator(_ordered)]
