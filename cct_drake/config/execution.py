"""The ``execution`` section: the tracking law every plan is executed under.

``execution: {controller: open-loop}`` (the default, the paper's) executes the planned
controls as they are; ``execution: {controller: lqr, state_weights: [...], ...}`` tracks the
plan with time-varying LQR feedback (:mod:`cct_drake.controllers.lqr`). The section is read
into the options class registered under its ``controller`` in
:data:`cct_drake.registry.CONTROLLERS`, as a planner section is by its ``name``; it dumps as
``{controller: <name>, **options}``. Calibration and deployment both use it, and a
calibration records it (:func:`cct_drake.workflows.calibration.identity.calibration_identity`).
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import PlainValidator, WrapSerializer

from cct_drake.registry import CONTROLLERS
from cct_drake.sections import dump_registered, validate_registered

OPEN_LOOP = "open-loop"
"""The default controller's name: the paper's open-loop execution."""


def _validate(value):
    if not isinstance(value, dict):
        return validate_registered(value, CONTROLLERS)
    if "name" in value:
        raise ValueError("name: the execution section names its law with 'controller'")
    data = dict(value)
    name = data.pop("controller", OPEN_LOOP)
    if not isinstance(name, str) or name not in CONTROLLERS:
        raise ValueError(f"controller: unknown controller {name!r}; known: "
                         f"{CONTROLLERS.names()}")
    return validate_registered({"name": name, **data}, CONTROLLERS)


def _dump(value, handler, info) -> dict:
    data = dump_registered(value, info.mode)
    name = data.pop("name")
    return {"controller": name, **{k: v for k, v in data.items() if v is not None}}


ExecutionSection = Annotated[Any, PlainValidator(_validate), WrapSerializer(_dump)]
"""The field type of the ``execution`` section."""


def default_execution():
    """The open-loop options (the section's default)."""
    return CONTROLLERS.get(OPEN_LOOP).config()


def is_open_loop(execution) -> bool:
    """Whether the section is the paper's open-loop execution."""
    return execution.name == OPEN_LOOP
