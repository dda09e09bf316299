"""A plug-in module that is not installed, for ``cct-drake --plugin tests/local_plugin.py``:
the planner ``slow-line``, the example plug-in's straight line at a quarter of the top speed
by default (tests/test_plugins.py)."""

from dataclasses import dataclass
from typing import Annotated, ClassVar

from cct_drake_example_plugin.straight_line import StraightLineOptions, StraightLinePlanner
from pydantic import Field

from cct_drake.registry import PLANNERS, Kind


@dataclass(frozen=True)
class SlowLineOptions(StraightLineOptions):
    """The ``planner: slow-line`` section."""

    name: ClassVar[str] = "slow-line"
    speed_fraction: Annotated[float, Field(gt=0.0, le=1.0)] = 0.25


class SlowLinePlanner(StraightLinePlanner):
    """The straight line, under its own name."""

    name = "slow-line"


PLANNERS.register(Kind(SlowLineOptions, SlowLinePlanner))  # build(dynamics, options)
