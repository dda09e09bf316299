"""What every config section shares: strictness, and the sections chosen by ``name``.

A config section is either a pydantic model (:class:`Section`) or an option dataclass of the
package used as it is (its fields typed with :mod:`cct_drake.bounds`, ``__pydantic_config__``
:data:`~cct_drake.bounds.STRICT`). A section chosen by its ``name`` key among registered kinds
(a system, a planner, a score) is typed :func:`registered`: it is read into the config class
registered under that name (:mod:`cct_drake.registry`), so a kind registered after this
module was imported (a plug-in, a test) is accepted like a built-in one.

This module sits on the ground floor beside the registries, outside :mod:`cct_drake.config`:
the modules that define a kind (a system, a score, a planner) define its section with it, and
the config package reads them, so they must not import the config package.
"""

from __future__ import annotations

import dataclasses
import typing
from functools import cache
from typing import Annotated, Any

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    PlainValidator,
    TypeAdapter,
    ValidationError,
    WrapSerializer,
    model_validator,
)
from pydantic_core import InitErrorDetails, PydanticCustomError

from cct_drake.bounds import BOOLEAN, flag_fields, holds_bool, omit_defaults
from cct_drake.registry import Registry


def boolean_key(data: dict, flags: frozenset[str]) -> str | None:
    """The first key of ``data`` that is not in ``flags`` but holds a boolean (pydantic would
    read ``n_obstacles: true`` as 1), or None."""
    return next((k for k, v in data.items() if k not in flags and holds_bool(v)), None)


class Section(BaseModel):
    """Base of every pydantic config section: unknown keys are errors, values are immutable.

    Numbers must be finite (YAML's ``.inf`` and ``.nan`` are refused) and a boolean is only
    a value of a boolean key.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _booleans_only_for_flags(cls, data):
        if isinstance(data, dict):
            key = boolean_key({k: v for k, v in data.items() if k in cls.model_fields},
                              _flags(cls))
            if key is not None:
                raise ValueError(f"{key}: {BOOLEAN}")
        return data


@cache
def _fields(cls: type) -> frozenset[str]:
    """The keys of a config class (a pydantic model or a dataclass)."""
    if dataclasses.is_dataclass(cls):
        return frozenset(f.name for f in dataclasses.fields(cls))
    return frozenset(cls.model_fields)


@cache
def _flags(cls: type) -> frozenset[str]:
    """The boolean keys of a config class."""
    if dataclasses.is_dataclass(cls):
        return flag_fields(cls)
    return frozenset(k for k, f in cls.model_fields.items() if f.annotation in (bool, bool | None))


@cache
def _adapter(cls: type) -> TypeAdapter:
    return TypeAdapter(cls)


def _invalid(key: str | None, message: str, value) -> ValidationError:
    """A validation error at ``key`` (the section itself when None) with ``message``."""
    error = PydanticCustomError("config", message)
    loc = () if key is None else (key,)
    return ValidationError.from_exception_data(
        "config", [InitErrorDetails(type=error, loc=loc, input=value)])


def _article(word: str) -> str:
    return "an" if word[0] in "aeiou" else "a"


def _owners(registry: Registry, key: str) -> str | None:
    """Which registered kinds take ``key``, as a phrase, or None if none does."""
    names = [n for n in registry.names() if key in _fields(registry.get(n).config)]
    if not names:
        return None
    listed = names[0] if len(names) == 1 else f"{', '.join(names[:-1])} or {names[-1]}"
    return f"{_article(listed)} {listed} {registry.kind}"


def validate_registered(value, registry: Registry, default: str | None = None,
                        only: str | None = None):
    """Read a section mapping into the config class registered under its ``name``.

    Parameters
    ----------
    value : dict or config instance
    registry : Registry
    default : str, optional
        The kind a section without ``name`` is (planners: ``rrt``, as configs written before
        there were several planners).
    only : str, optional
        The one kind this section may be (``rrt+trajopt``'s ``rrt``).
    """
    if not isinstance(value, dict):
        if any(isinstance(value, registry.get(n).config) for n in registry.names()):
            return value
        raise _invalid(None, f"expected a {registry.kind} section (a mapping)", value)
    name = value.get("name", default)
    if name is None:
        # a missing key is not in the input, so the error names it in its message
        raise _invalid(None, f"name missing: one of {registry.names()}", value)
    if only is not None and name != only:
        raise _invalid("name", f"must be {only!r}, got {name!r}", name)
    if not isinstance(name, str) or name not in registry:
        raise _invalid("name", f"unknown {registry.kind} {name!r}; known: {registry.names()}",
                       name)
    cls = registry.get(name).config
    data = {k: v for k, v in value.items() if k != "name"}
    for key in data:
        if key not in _fields(cls):
            owner = _owners(registry, key)
            if owner is not None:
                raise _invalid(key, f"only {owner} takes this option", data[key])
    key = boolean_key({k: v for k, v in data.items() if k in _fields(cls)}, _flags(cls))
    if key is not None:
        raise _invalid(key, BOOLEAN, data[key])
    return _adapter(cls).validate_python(data)


def dump_registered(value, mode: str = "json") -> dict:
    """A registered section as its mapping: ``name`` first, then its own keys (without the
    options an option dataclass omits at their default, :func:`~cct_drake.bounds.omit_defaults`)."""
    data = _adapter(type(value)).dump_python(value, mode=mode)
    if dataclasses.is_dataclass(value):
        data = omit_defaults(value, data)
    return {"name": value.name, **data}


def registered(registry: Registry, default: str | None = None, only: str | None = None):
    """The field type of a section chosen by ``name`` among ``registry``'s kinds."""
    return Annotated[
        Any,
        PlainValidator(lambda v: validate_registered(v, registry, default, only)),
        WrapSerializer(lambda v, handler, info: dump_registered(v, info.mode)),
    ]


def booleans_refused(cls: type):
    """``cls``, an option dataclass, as the type of a nested section that refuses a boolean in
    a key that does not take one, as a :class:`Section` does (pydantic alone would read
    ``turn_gain: true`` as 1)."""

    def refuse(data):
        if isinstance(data, dict):
            key = boolean_key({k: v for k, v in data.items() if k in _fields(cls)}, _flags(cls))
            if key is not None:
                raise ValueError(f"{key}: {BOOLEAN}")
        return data

    return Annotated[cls, BeforeValidator(refuse)]


def params_fields(params: type, names) -> dict:
    """``{name: (type, default)}`` of the fields ``names`` of the dataclass ``params``, read
    from it (types with their bounds), to define a config section by (``create_model``)."""
    hints = typing.get_type_hints(params, include_extras=True)
    defaults = {f.name: f.default for f in dataclasses.fields(params)}
    return {name: (hints[name], defaults[name]) for name in names}
