"""A calibration certifies plans of the planner it was made for (issue 11): one planner check
(``check_planner``) for the CLI and the Python API, required by ``certify`` for the
deployment-matched method and not for the paper's planner-agnostic ``sup-over-plans``."""

from __future__ import annotations

import numpy as np
import pytest

from cct_drake.config import RRTTrajoptConfig, TrajoptConfig, parse_config
from cct_drake.conformal import (
    Calibration,
    CalibrationMismatch,
    MatchedCalibration,
    MatchedLevel,
    save_calibrations,
)
from cct_drake.planners import RRTOptions, RRTPlanner
from cct_drake.problems import Circle, PlanningProblem, Workspace
from cct_drake.sections import dump_registered
from cct_drake.workflows import build
from cct_drake.workflows.calibration import METHODS, calibration_identity, planner_form
from cct_drake.workflows.calibration.identity import planner_identity
from cct_drake.workflows.evaluate import evaluate_plan, plan_at_level
from cct_drake.workflows.solve import calibration_for_solve

ALPHA = 0.5
CONFIG = {
    "seed": 3,
    "system": {"name": "dubins", "betas": [0.1]},
    "planner": {"name": "rrt", "max_iterations": 2000},
    "calibration": {"n_problems": 10, "method": "deployment-matched"},
    "evaluation": {"n_problems": 2, "alphas": [ALPHA]},
}
STRAIGHT = np.zeros((150, 1))
"""Straight ahead at unit speed for 15 s: from x = 3 to x = 18, inside the goal of OPEN."""
OPEN = PlanningProblem(Workspace(0, 0, 25, 25), (), np.array([3.0, 12.5, 0.0]),
                       Circle((20.0, 12.5), 3.0), horizon=400)
"""No obstacles, the goal straight ahead of the start."""


def _config(**sections):
    return parse_config({**CONFIG, **sections})


def _identity(config, planners=None) -> dict:
    """The identity the calibration workflow records for ``config`` (no planning needed)."""
    nominal = build.nominal_model(config.system)
    system = build.true_systems(config.system)[0]
    return calibration_identity(config, METHODS[config.calibration.method], system,
                                config.calibration.score[0], planners or [config.planner], nominal)


@pytest.fixture(scope="module")
def config():
    return _config()


@pytest.fixture(scope="module")
def nominal(config):
    return build.nominal_model(config.system)


@pytest.fixture(scope="module")
def matched(config):
    """A deployment-matched calibration of the config's RRT: pilot 0.3, ``q`` 0.2."""
    level = MatchedLevel(ALPHA, 0.3, [0.05, 0.1, 0.2, 0.25, 0.4], [5, 6, 7, 8, 9])
    return MatchedCalibration({ALPHA: level}, "dubins", identity=_identity(config))


@pytest.fixture(scope="module")
def sup_over_plans(config):
    """The paper's method, made of the config's RRT plans."""
    paper = _config(calibration={**CONFIG["calibration"], "method": "sup-over-plans"})
    return Calibration([0.05, 0.1, 0.2, 0.25, 0.4], "dubins", identity=_identity(paper))


@pytest.mark.parametrize("section", [
    {"name": "rrt", "max_iterations": 300, "hold_steps": [2, 9]},
    {"name": "trajopt", "max_iterations": 7},
    {"name": "trajopt", "initial_guess": "rrt"},
    {"name": "rrt+trajopt", "rrt": {"goal_bias": 0.2}, "trajopt": {"hold_steps": 5}},
])
def test_a_built_planner_compares_equal_to_the_section_it_was_built_from(section, nominal):
    config = _config(planner=section)
    built = build.make_planner(config.planner, nominal)
    recorded = _identity(config)["planner"][0]  # what a calibration file stores
    assert recorded == dump_registered(config.planner)
    assert planner_identity(built) == planner_identity(recorded)
    assert planner_identity(built) == planner_identity(config.planner)
    assert planner_identity(built.describe()) == planner_identity(recorded)
    cal = MatchedCalibration({ALPHA: MatchedLevel(ALPHA, 0.3, [0.1], [9])}, "dubins",
                             identity=_identity(config))
    cal.check_planner(planner_form(built))
    cal.check_planner(planner_form(config.planner))


def test_trajopt_seeded_by_the_default_rrt_is_rrt_plus_trajopt():
    assert planner_identity(TrajoptConfig(initial_guess="rrt")) == planner_identity(
        RRTTrajoptConfig())
    assert planner_identity(TrajoptConfig()) != planner_identity(RRTTrajoptConfig())
    other_rrt = RRTTrajoptConfig(rrt=RRTOptions(max_iterations=500))
    assert planner_identity(TrajoptConfig(initial_guess="rrt")) != planner_identity(other_rrt)


def test_deployment_matched_certify_needs_the_planner(matched, nominal):
    with pytest.raises(CalibrationMismatch) as err:
        matched.certify(STRAIGHT, OPEN, nominal, ALPHA)
    message = str(err.value)
    assert "\n" not in message
    assert "deployment-matched calibration certifies only plans of its planner" in message
    assert "planner=" in message


@pytest.mark.parametrize("other, field", [
    (RRTOptions(max_iterations=100), r"planner\.max_iterations: 2000 in the calibration, 100 "
                                     r"expected"),
    (RRTOptions(goal_check="every-step"), r"planner\.goal_check: 'motion-end' in the "
                                          r"calibration, 'every-step' expected"),
    (TrajoptConfig(), r"planner: the calibration plans came from \['rrt'\], the plan is made "
                      r"by 'trajopt'"),
    (RRTTrajoptConfig(), r"the plan is made by 'rrt\+trajopt'"),
])
def test_deployment_matched_certify_refuses_another_planner(matched, nominal, other, field):
    with pytest.raises(CalibrationMismatch, match=field) as err:
        matched.certify(STRAIGHT, OPEN, nominal, ALPHA, planner=planner_form(other))
    message = str(err.value)
    assert "\n" not in message and message.startswith("calibration mismatch: ")
    assert message.endswith("calibrate with the planner you deploy (cct-drake calibrate "
                            "--planner)")


def test_deployment_matched_certify_accepts_its_own_planner(matched, config, nominal):
    built = RRTPlanner(nominal, config.planner)
    for planner in (built, config.planner, built.describe(), dump_registered(config.planner)):
        certificate = matched.certify(STRAIGHT, OPEN, nominal, ALPHA, planner=planner_form(planner))
        assert certificate.certified, certificate.reason
        np.testing.assert_allclose(certificate.radii, matched.q(ALPHA))  # q, not the pilot
    assert not matched.certify(STRAIGHT[:50], OPEN, nominal, ALPHA,
                               planner=planner_form(built)).certified


def test_sup_over_plans_certifies_any_planner_and_check_planner_stays_strict(
        sup_over_plans, nominal):
    alone = sup_over_plans.certify(STRAIGHT, OPEN, nominal, ALPHA)
    assert alone.certified
    for planner in (TrajoptConfig(), RRTOptions(max_iterations=5)):
        given = sup_over_plans.certify(STRAIGHT, OPEN, nominal, ALPHA,
                                       planner=planner_form(planner))
        assert given.certified and given.free_margin == alone.free_margin
    with pytest.raises(CalibrationMismatch, match=r"made by 'trajopt'"):
        sup_over_plans.check_planner(planner_form(TrajoptConfig()))


def test_a_mixed_calibration_accepts_each_of_its_planners(config):
    planners = [config.planner, TrajoptConfig()]
    cal = Calibration([0.1, 0.2], "dubins", identity=_identity(config, planners))
    for planner in planners:
        cal.check_planner(planner_form(planner))
    with pytest.raises(CalibrationMismatch, match=r"came from \['rrt', 'trajopt'\]"):
        cal.check_planner(planner_form(RRTTrajoptConfig()))


def test_a_recorded_option_the_planner_lacks_is_named(config):
    legacy = {**dump_registered(config.planner), "legacy_option": 3}
    cal = Calibration([0.1], "dubins", identity={**_identity(config), "planner": [legacy]})
    with pytest.raises(CalibrationMismatch,
                       match=r"planner\.legacy_option: 3 in the calibration, not expected"):
        cal.check_planner(planner_form(config.planner))
    no_planner = {k: v for k, v in _identity(config).items() if k != "planner"}
    with pytest.raises(CalibrationMismatch, match=r"planner: not recorded in the calibration"):
        Calibration([0.1], "dubins", identity=no_planner).check_planner(
            planner_form(config.planner))


LEGACY_RRT = {"name": "rrt", "max_iterations": 2000, "goal_bias": 0.05, "hold_steps": [1, 20],
              "goal_check": "motion-end"}
"""An RRT as calibrations recorded it before ``planner.time_weight`` existed (the shipped
files' form): an option omitted at its default (``OMITTED_AT_DEFAULT``) has no key."""


def _recorded(*planners) -> Calibration:
    return Calibration([0.1], "dubins", identity={"planner": list(planners)})


@pytest.mark.parametrize("recorded, deployed", [
    (LEGACY_RRT, {**LEGACY_RRT, "time_weight": 0.0}),
    (LEGACY_RRT, RRTOptions(time_weight=0)),
    ({**LEGACY_RRT, "time_weight": 0.0}, RRTOptions()),
    ({**dump_registered(RRTTrajoptConfig()), "rrt": LEGACY_RRT},
     TrajoptConfig(initial_guess="rrt")),
])
def test_an_option_left_out_at_its_default_compares_as_its_default(recorded, deployed):
    _recorded(recorded).check_planner(planner_form(deployed))


@pytest.mark.parametrize("recorded, deployed, field", [
    (LEGACY_RRT, RRTOptions(time_weight=8.0), r"planner\.time_weight: 0\.0 in the calibration, "
                                              r"8\.0 expected"),
    ({**dump_registered(RRTTrajoptConfig()), "rrt": LEGACY_RRT},
     RRTTrajoptConfig(rrt=RRTOptions(time_weight=2.0)),
     r"planner\.rrt\.time_weight: 0\.0 in the calibration, 2\.0 expected"),
    ({**LEGACY_RRT, "time_weight": 8.0}, RRTOptions(), r"planner\.time_weight: 8\.0 in the "
                                                       r"calibration, 0\.0 expected"),
])
def test_a_mismatch_of_an_omitted_option_names_its_default(recorded, deployed, field):
    with pytest.raises(CalibrationMismatch, match=rf"^calibration mismatch: {field}; "):
        _recorded(recorded).check_planner(planner_form(deployed))


def test_bad_planner_arguments_are_one_line_errors(matched):
    with pytest.raises(TypeError, match=r"^planner: expected a planner, a planner config "
                                        r"section or its mapping, got int$"):
        matched.check_planner(planner_form(42))
    with pytest.raises(ValueError, match=r"^planner: a planner's mapping needs its name"):
        matched.check_planner(planner_form({"max_iterations": 5}))


def test_the_workflow_passes_its_planner_to_the_certificate(matched, config, nominal):
    true_car = build.true_systems(config.system)[0].dynamics
    own = RRTPlanner(nominal, config.planner)
    outcome = plan_at_level(own, OPEN, nominal, true_car, matched, ALPHA,
                            np.random.default_rng(0), np.random.default_rng(1))
    assert outcome.plan.found and outcome.evaluation.certificate.certified
    assert outcome.q_tightened == 0.3 and outcome.q == matched.q(ALPHA)
    other = RRTPlanner(nominal, RRTOptions(max_iterations=1500))
    with pytest.raises(CalibrationMismatch, match=r"planner\.max_iterations"):
        plan_at_level(other, OPEN, nominal, true_car, matched, ALPHA,
                      np.random.default_rng(0), np.random.default_rng(1))
    with pytest.raises(CalibrationMismatch, match=r"certifies only plans of its planner"):
        evaluate_plan(outcome.plan, OPEN, nominal, true_car, matched, ALPHA)


def test_solve_checks_the_file_with_the_same_planner_check(config, matched, tmp_path):
    path = tmp_path / "cal.json"
    seeded = _config(planner={"name": "rrt+trajopt"})
    save_calibrations(path, [MatchedCalibration(matched.levels, "dubins",
                                                identity=_identity(seeded))])
    as_trajopt = _config(planner={"name": "trajopt", "initial_guess": "rrt"})
    cal, _ = calibration_for_solve(path, as_trajopt, as_trajopt.planner, None)
    assert cal.method == "deployment-matched"
    fewer = _config(planner={"name": "rrt+trajopt", "rrt": {"max_iterations": 900}})
    with pytest.raises(CalibrationMismatch, match=r"^calibration mismatch: planner\.rrt\."
                                                  r"max_iterations: 2000 in the calibration, "
                                                  r"900 expected; calibrate with the planner"):
        calibration_for_solve(path, fewer, fewer.planner, None)
