"""The calibration family's declared interface (issue 23 item 3): one abstract base whose shared
answers every method inherits, identities compared as dicts (conformal reads no config), and
one table of methods that the workflow, the config and the file format agree on."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cct_drake.config import CALIBRATION_METHODS
from cct_drake.conformal import (
    BoundCalibration,
    Calibration,
    LevelwiseCalibration,
    MatchedCalibration,
    MatchedLevel,
    PositionScore,
    calibration_from_json,
    calibrations_to_json,
    file_format,
)
from cct_drake.planners import RRTOptions
from cct_drake.workflows.calibration import METHODS, planner_form

SHARED = ("q", "tightening_q", "rank", "n_scores", "tube", "tighten", "infinite_reason",
          "covered", "check_planner", "certify")


def _matched() -> MatchedCalibration:
    return MatchedCalibration({0.5: MatchedLevel(0.5, 0.3, [0.1, 0.2, 0.3], [3, 4, 5]),
                               0.2: MatchedLevel(0.2, math.inf, [0.1], [6])}, "dubins")


def _levelwise() -> LevelwiseCalibration:
    return LevelwiseCalibration({0.5: Calibration([0.2, 0.4, 0.6], "dubins"),
                                 0.2: Calibration(np.linspace(0.1, 1.0, 9), "dubins",
                                                  PositionScore())}, "dubins")


def test_the_base_is_abstract_and_every_method_is_one():
    with pytest.raises(TypeError, match="abstract"):
        BoundCalibration()
    for cls in (Calibration, MatchedCalibration, LevelwiseCalibration):
        assert issubclass(cls, BoundCalibration)


@pytest.mark.parametrize("cls", [Calibration, MatchedCalibration, LevelwiseCalibration])
def test_the_shared_answers_are_written_once(cls):
    overridden = [name for name in SHARED if getattr(cls, name) is not getattr(BoundCalibration,
                                                                                name)]
    assert overridden == (["tightening_q"] if cls is not Calibration else [])


def test_a_levelwise_calibration_answers_as_its_level(open_problem):
    levelwise = _levelwise()
    for alpha, level in levelwise.levels.items():
        assert levelwise.q(alpha) == level.q(alpha)
        assert levelwise.rank(alpha) == level.rank(alpha)
        assert levelwise.n_scores(alpha) == level.n_scores(alpha)
        np.testing.assert_array_equal(levelwise.tube(alpha, 5).offsets,
                                      level.tube(alpha, 5).offsets)
        assert levelwise.score_at(alpha).name == level.score.name
    assert levelwise.score_at(0.2).name == "position"


def test_a_matched_calibration_tightens_by_its_pilot_and_certifies_with_q(open_problem):
    matched = _matched()
    assert matched.tightening_q(0.5) == 0.3 and matched.q(0.5) == 0.2  # rank ceil(4 * 0.5)
    np.testing.assert_allclose(matched.tighten(open_problem, 0.5).tube.offsets, 0.3)
    np.testing.assert_allclose(matched.tube(0.5, 4).offsets, 0.2)
    with pytest.raises(ValueError, match=r"alpha=0\.2: not certifiable at this level \(the "
                                         r"pilot radius is infinite\)"):
        matched.tighten(open_problem, 0.2)


def test_alphas_say_where_a_calibration_holds():
    assert Calibration([0.1], "dubins").alphas is None
    assert _matched().alphas == [0.2, 0.5]
    assert _levelwise().alphas == [0.2, 0.5]


def test_check_planner_takes_a_planner_form_only():
    cal = Calibration([0.1], "dubins", identity={"planner": [{"name": "rrt"}]})
    with pytest.raises(TypeError, match=r"^planner: expected a PlannerForm"):
        cal.check_planner(RRTOptions())
    form = planner_form(RRTOptions())
    assert form.form == form.read(form.form)  # the canonical form reads as itself


def test_every_configured_method_has_a_workflow_and_a_file_class():
    assert sorted(METHODS) == sorted(CALIBRATION_METHODS) == sorted(file_format.METHODS)
    for name, method in METHODS.items():
        assert method.name == name == file_format.METHODS[name].method


@pytest.mark.parametrize("make", [lambda: Calibration([0.1, 0.2], "dubins"), _matched,
                                  _levelwise])
def test_each_method_reads_back_as_its_class(make):
    cal = make()
    back = calibration_from_json(calibrations_to_json([cal]))
    assert type(back) is type(cal) and back.to_dict() == cal.to_dict()


def test_identities_are_versioned_and_an_unversioned_one_reads_as_the_first_version():
    """A calibration made today records the identity version; a file written before versions
    existed (no ``version`` key) checks as version 1, and another version is refused by name."""
    from cct_drake.config import parse_config
    from cct_drake.conformal import CalibrationMismatch
    from cct_drake.conformal.identity import IDENTITY_VERSION
    from cct_drake.workflows import build
    from cct_drake.workflows.calibration import calibration_identity
    from cct_drake.workflows.systems import true_systems

    config = parse_config({"system": {"name": "dubins", "betas": [0.05]}})
    nominal = build.nominal_model(config.system)
    system = true_systems(config.system)[0]
    expected = calibration_identity(config, METHODS[config.calibration.method], system,
                                    config.calibration.score[0], [config.planner], nominal)
    assert expected["version"] == IDENTITY_VERSION == 1

    old = {k: v for k, v in expected.items() if k != "version"}
    Calibration([0.1], "dubins", identity=old).check(expected)  # an earlier file: accepted
    Calibration([0.1], "dubins", identity=expected).check(expected)
    with pytest.raises(CalibrationMismatch, match=r"^calibration mismatch: version: identity "
                                                  r"version 2 in the calibration, 1 expected"):
        Calibration([0.1], "dubins", identity={**expected, "version": 2}).check(expected)
    # a field still differs by name once the versions agree
    other = {**expected, "score": {**expected["score"], "name": "position"}}
    with pytest.raises(CalibrationMismatch, match=r"score\.name"):
        Calibration([0.1], "dubins", identity=other).check(expected)
