"""The RRT's options refuse in Python what its config section refuses: a boolean where a
number goes (pydantic alone would read ``True`` as 1)."""

from __future__ import annotations

import pytest

from cct_drake.config import ConfigError, parse_config
from cct_drake.planners import RRTOptions


@pytest.mark.parametrize("key, value", [
    ("time_weight", True), ("time_weight", False), ("max_iterations", True),
    ("goal_bias", False), ("hold_steps", (1, True)),
])
def test_a_boolean_option_is_a_one_line_error_in_python_as_in_a_config(key, value):
    with pytest.raises(ValueError, match=rf"^RRTOptions\.{key}: expected a number or text, "
                                         r"got a boolean$"):
        RRTOptions(**{key: value})
    section = {"name": "rrt", key: list(value) if isinstance(value, tuple) else value}
    with pytest.raises(ConfigError, match=rf"^config: planner\.{key}: expected a number or "
                                          r"text, got a boolean$"):
        parse_config({"seed": 3, "system": {"name": "dubins", "betas": [0.1]},
                      "planner": section})


def test_numbers_are_still_accepted():
    options = RRTOptions(time_weight=8, max_iterations=300, goal_bias=0.0, hold_steps=(2, 9))
    assert options.time_weight == 8.0 and options.hold_steps == (2, 9)
    assert RRTOptions(time_weight=0.5).time_weight == 0.5


def test_every_option_dataclass_refuses_a_boolean_number():
    """The check is the shared ``bounds.check_fields``, not the RRT's own."""
    from cct_drake.dynamics import DubinsParams
    from cct_drake.planners.trajopt_options import TrajoptOptions

    with pytest.raises(ValueError, match=r"^TrajoptOptions\.max_iterations: expected a number"):
        TrajoptOptions(max_iterations=True)
    with pytest.raises(ValueError, match=r"^DubinsParams\.beta: expected a number"):
        DubinsParams(beta=True)
