"""Planner sections: the planners' own option dataclasses, chosen by ``name``.

``rrt`` is :class:`~cct_drake.planners.RRTOptions` itself; ``trajopt`` is
:class:`~cct_drake.planners.TrajoptOptions` plus where its initial guess comes from;
``rrt+trajopt`` holds one of each. A planner section without ``name`` is the RRT (configs
written before there were several planners). Further planners are registered in
:data:`cct_drake.registry.PLANNERS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Annotated, ClassVar, Literal

from pydantic import AliasChoices, Field

from cct_drake.bounds import STRICT
from cct_drake.config.base import registered
from cct_drake.planners.rrt import RRTOptions
from cct_drake.planners.trajopt_options import TrajoptOptions
from cct_drake.registry import PLANNERS

RRTConfig = RRTOptions
"""The ``rrt`` section is the RRT's options (the name is kept for callers)."""



@dataclass(frozen=True)
class TrajoptConfig(TrajoptOptions):
    """Trajectory optimization from a straight-line initial guess, or from an RRT plan
    (``initial_guess: rrt``, which is ``rrt+trajopt`` with the default RRT). ``seed`` is the
    key's former spelling, still read (a config's ``seed`` is its random seed)."""

    __pydantic_config__: ClassVar = STRICT
    name: ClassVar[str] = "trajopt"

    initial_guess: Annotated[
        Literal["straight-line", "rrt"],
        Field(validation_alias=AliasChoices("initial_guess", "seed")),
    ] = "straight-line"

    def options(self) -> TrajoptOptions:
        """The optimizer's options (everything but ``initial_guess``)."""
        return TrajoptOptions(**{f.name: getattr(self, f.name) for f in fields(TrajoptOptions)})


RRTSection = registered(PLANNERS, default="rrt", only="rrt")
"""The ``rrt`` of ``rrt+trajopt``: an ``rrt`` planner section (``name`` may be omitted)."""


@dataclass(frozen=True)
class RRTTrajoptConfig:
    """The RRT's plan on the (tightened) problem, optimised by trajopt; RRT plan on failure."""

    __pydantic_config__: ClassVar = STRICT
    name: ClassVar[str] = "rrt+trajopt"

    rrt: RRTSection = field(default_factory=RRTOptions)
    trajopt: TrajoptOptions = field(default_factory=TrajoptOptions)


PlannerConfig = registered(PLANNERS, default="rrt")
"""A planner section: the config class registered under its ``name`` (default ``rrt``)."""
