"""A planner's calibration identity (``Planner.identity``) is its config section's
(``section_identity``): every planner the package builds, from every form it is given in,
compares equal, key order included, as calibrations record and compare it."""

from __future__ import annotations

import json

import pytest

from cct_drake.config import RRTTrajoptConfig, TrajoptConfig, parse_config
from cct_drake.config.planners import mapping_identity, section_identity, with_omitted_defaults
from cct_drake.planners import RRTOptions, RRTPlanner, SeededPlanner, TrajoptPlanner
from cct_drake.planners import ompl as ompl_planners
from cct_drake.sections import dump_registered
from cct_drake.workflows import build
from cct_drake.workflows.calibration.identity import planner_identity

SYSTEM = {"name": "dubins", "betas": [0.1]}
SECTIONS = [
    {"name": "rrt", "max_iterations": 300, "hold_steps": [2, 9], "time_weight": 2.0},
    {"name": "rrt"},
    {"name": "trajopt", "max_iterations": 7},
    {"name": "trajopt", "initial_guess": "rrt", "hold_steps": 5},
    {"name": "rrt+trajopt", "rrt": {"goal_bias": 0.2, "time_weight": 4.0},
     "trajopt": {"hold_steps": 5}},
    {"name": "ompl-rrt", "max_iterations": 100, "hold_steps": [1, 5]},
    {"name": "ompl-kpiece"},
    {"name": "ompl-est", "max_iterations": 50},
]
"""A section of every planner the package builds (both guesses of ``trajopt``)."""


def _section(data: dict):
    return parse_config({"seed": 3, "system": SYSTEM, "planner": data}).planner


@pytest.fixture(scope="module")
def nominal():
    return build.nominal_model(parse_config({"seed": 3, "system": SYSTEM}).system)


def test_the_sections_cover_every_built_in_planner():
    built_in = {RRTOptions, TrajoptConfig, RRTTrajoptConfig, *ompl_planners.CONFIGS}
    assert {type(_section(s)) for s in SECTIONS} == built_in
    assert {s.get("initial_guess") for s in SECTIONS if s["name"] == "trajopt"} == {
        None, "rrt"}


@pytest.mark.parametrize("data", SECTIONS, ids=lambda s: json.dumps(s))
def test_a_built_planner_has_its_sections_identity(data, nominal):
    section = _section(data)
    built = build.make_planner(section, nominal)
    expected = json.dumps(planner_identity(section))
    assert json.dumps(planner_identity(built)) == expected
    assert json.dumps(built.identity()) == expected
    assert json.dumps(section_identity(section)) == expected
    # the stored forms: a calibration's record (the section's mapping) and a describe()
    assert json.dumps(planner_identity(dump_registered(section))) == expected
    assert json.dumps(planner_identity(built.describe())) == expected
    assert next(iter(planner_identity(built))) == "name"


def test_identities_are_the_sections_mappings_in_the_recorded_form(nominal):
    rrt = RRTPlanner(nominal, RRTOptions(max_iterations=300))
    assert rrt.identity() == {"name": "rrt", "max_iterations": 300, "goal_bias": 0.05,
                              "hold_steps": [1, 20], "goal_check": "motion-end"}
    assert RRTPlanner(nominal, RRTOptions(time_weight=2.0)).identity()["time_weight"] == 2.0
    trajopt = TrajoptPlanner(nominal)
    assert trajopt.identity() == {**trajopt.describe(), "initial_guess": "straight-line"}
    assert list(trajopt.identity())[-1] == "initial_guess"
    seeded = SeededPlanner(rrt, trajopt).identity()
    assert seeded == {"name": "rrt+trajopt", "rrt": rrt.identity(),
                      "trajopt": {k: v for k, v in trajopt.describe().items() if k != "name"}}
    assert "initial_guess" not in trajopt.describe()  # describe() stays what users see


def test_trajopt_seeded_by_an_rrt_is_rrt_plus_trajopt_with_the_default_rrt(nominal):
    section = TrajoptConfig(initial_guess="rrt", hold_steps=5)
    assert section.seeded() == RRTTrajoptConfig(rrt=RRTOptions(),
                                                trajopt=TrajoptConfig(hold_steps=5).options())
    assert TrajoptConfig().seeded() is None
    built = build.make_planner(section, nominal)
    assert isinstance(built, SeededPlanner) and built.name == "rrt+trajopt"
    assert built.guess_planner.options == RRTOptions()
    assert built.optimizer.options == section.options()
    assert isinstance(build.make_planner(TrajoptConfig(), nominal), TrajoptPlanner)
    # a stored trajopt mapping with the RRT guess reads the same, its options as they are
    stored = {**dump_registered(section), "legacy_option": 1}
    assert mapping_identity(stored) == {
        **section_identity(section),
        "trajopt": {**section_identity(section)["trajopt"], "legacy_option": 1}}


def test_omitted_defaults_are_written_out_for_comparison_only():
    legacy = {"name": "rrt", "max_iterations": 2000}
    assert with_omitted_defaults(legacy) == {**legacy, "time_weight": 0.0, "metric": "model"}
    assert legacy == {"name": "rrt", "max_iterations": 2000}  # not changed in place
    assert "time_weight" not in planner_identity(RRTOptions())  # identities keep the omission
    assert "metric" not in planner_identity(RRTOptions())
    seeded = with_omitted_defaults({"name": "rrt+trajopt", "rrt": legacy, "trajopt": {}})
    assert seeded["rrt"]["time_weight"] == 0.0 and seeded["trajopt"] == {}
    unknown = {"name": "not-a-planner", "time_weight": None}
    assert with_omitted_defaults(unknown) == unknown
