"""Range-constrained field types, shared by the option dataclasses and the configs.

An option dataclass (:class:`~cct_drake.planners.RRTOptions`,
:class:`~cct_drake.dynamics.DubinsParams`, ...) declares its fields with these types, so that a
config section that *is* the dataclass refuses an out-of-range value with a message naming the
key (pydantic reads the bounds from the annotation), and its ``__post_init__`` calls
:func:`check_fields`, which checks the same annotations when the dataclass is built directly
in Python: each bound is written once, on its field.
:data:`STRICT` is the pydantic config of every such dataclass: unknown keys are errors,
numbers are finite.
"""

from __future__ import annotations

import dataclasses
import typing
import warnings
from functools import cache
from typing import Annotated

from pydantic import AfterValidator, ConfigDict, Field, TypeAdapter, ValidationError
from pydantic.warnings import UnsupportedFieldAttributeWarning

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


BOOLEAN = "expected a number or text, got a boolean"
"""Why a boolean is refused where a number goes (pydantic alone would read ``True`` as 1)."""


def holds_bool(value) -> bool:
    """Whether ``value`` is a boolean or a list or tuple holding one."""
    if isinstance(value, bool):
        return True
    return isinstance(value, list | tuple) and any(holds_bool(v) for v in value)


@cache
def flag_fields(cls: type) -> frozenset[str]:
    """The fields of the dataclass ``cls`` that take a boolean (annotated ``bool``)."""
    hints = typing.get_type_hints(cls)
    return frozenset(f.name for f in dataclasses.fields(cls)
                     if hints[f.name] in (bool, bool | None))


@cache
def _field_adapters(cls: type) -> tuple[tuple[str, TypeAdapter], ...]:
    hints = typing.get_type_hints(cls, include_extras=True)
    with warnings.catch_warnings():
        # A field's key aliases (e.g. ``validation_alias``) mean nothing for its value alone.
        warnings.simplefilter("ignore", UnsupportedFieldAttributeWarning)
        return tuple((f.name, TypeAdapter(hints[f.name])) for f in dataclasses.fields(cls))


def check_fields(obj) -> None:
    """Check every field of the dataclass ``obj`` against its annotated type and bounds.

    A boolean is refused in a field that does not take one, as a config section refuses it.

    Raises
    ------
    ValueError
        One line naming the class and the field, e.g. ``DubinsParams.beta: Input should be
        less than 1``.
    """
    for name, adapter in _field_adapters(type(obj)):
        if name not in flag_fields(type(obj)) and holds_bool(getattr(obj, name)):
            raise ValueError(f"{type(obj).__name__}.{name}: {BOOLEAN}")
        try:
            adapter.validate_python(getattr(obj, name))
        except ValidationError as err:
            message = err.errors()[0]["msg"]
            raise ValueError(f"{type(obj).__name__}.{name}: {message}") from None


def omit_defaults(options, data: dict | None = None) -> dict:
    """``data`` (default: ``dataclasses.asdict(options)``) without the fields the option
    dataclass lists in ``OMITTED_AT_DEFAULT`` whose value is their default.

    An option added after calibrations and result stores were made is listed there, so that
    a configuration that leaves it at its default dumps (and hashes) as it did before.
    """
    data = dataclasses.asdict(options) if data is None else dict(data)
    defaults = {f.name: f.default for f in dataclasses.fields(options)}
    for name in getattr(type(options), "OMITTED_AT_DEFAULT", ()):
        if getattr(options, name) == defaults[name]:
            data.pop(name, None)
    return data
