import math

import numpy as np
import pytest

from cct_drake.conformal import (
    Calibration,
    CalibrationMismatch,
    FullStateScore,
    LevelwiseCalibration,
    load_calibration,
    load_calibrations,
    save_calibrations,
)
from cct_drake.conformal.file_format import FORMAT
from cct_drake.conformal.identity import identity_mismatch
from cct_drake.dynamics import Dubins, DubinsParams


def test_quantile_radii_and_tightening(open_problem):
    cal = Calibration(np.linspace(0.1, 1.0, 10), system="dubins")
    assert cal.q(0.5) == pytest.approx(0.6)  # rank ceil(11 * 0.5) = 6
    tube = cal.tube(0.5, 4)
    np.testing.assert_allclose(tube.offsets, 0.6)
    assert not np.any(tube.slopes) and tube.back == tube.front == 0.0
    tight = cal.tighten(open_problem, 0.5)
    np.testing.assert_allclose(tight.tube.offsets, 0.6)
    # Tightening starts from the original problem, whatever margins it carried.
    np.testing.assert_allclose(cal.tighten(open_problem.tightened(2.0), 0.5).tube.offsets, 0.6)


def test_infinite_q_is_a_clear_error(open_problem):
    cal = Calibration(np.ones(5), system="dubins")
    assert math.isinf(cal.q(0.1))
    with pytest.raises(ValueError, match=r"q is infinite at alpha=0\.1"):
        cal.tighten(open_problem, 0.1)


def test_json_round_trip(tmp_path):
    cal = Calibration(np.array([0.3, 0.1, 0.2]), system="dubins",
                      metadata={"seed": 4, "true_system": {"beta": 0.1}})
    path = tmp_path / "cal.json"
    save_calibrations(path, [cal])
    back = load_calibration(path)
    np.testing.assert_array_equal(back.scores, cal.scores)
    assert back.system == "dubins" and back.metadata == cal.metadata
    assert isinstance(back.score, FullStateScore)
    assert "beta=0.1" in repr(back)


def test_bad_files_are_refused(tmp_path):
    bad = tmp_path / "bad.json"
    for text, message in [
        ('{"format_version": 1}', "predates identity checks"),
        ('{"format": "something/9", "calibrations": []}', "unsupported calibration format"),
        ('{"format": "cct_drake.calibrations/2", "calibrations": []}', "no calibrations"),
        ('{"format": "cct_drake.calibrations/2", "calibrations": [{"scores": []}]}',
         "not a calibration file"),
        ("[1, 2]", "expected a JSON object"),
        ("{not json", "not JSON"),
    ]:
        bad.write_text(text)
        with pytest.raises(ValueError, match=message):
            load_calibration(bad)


def test_one_file_holds_several_calibrations(tmp_path):
    a = Calibration([0.1, 0.2], "dubins", metadata={"label": "beta=0.05"})
    b = Calibration([0.3, float("inf")], "dubins", metadata={"label": "beta=0.1"})
    path = tmp_path / "cal.json"
    save_calibrations(path, [a, b])
    back = load_calibrations(path)
    assert [c.label for c in back] == ["beta=0.05", "beta=0.1"]
    assert back[1].scores[1] == math.inf  # an unplanned problem's score survives JSON
    with pytest.raises(ValueError, match="holds 2 calibrations"):
        load_calibration(path)


def test_infinite_scores_give_an_infinite_radius_where_the_quantile_reaches_them():
    # two problems without a plan (unplanned: infinite) among five
    cal = Calibration([0.1, 0.2, 0.3, math.inf, math.inf], "dubins")
    assert cal.q(0.5) == pytest.approx(0.3)  # rank ceil(6 * 0.5) = 3
    assert math.isinf(cal.q(0.4))  # rank 4 lands on an infinite score
    assert "not certifiable at this level" in cal.infinite_reason(0.4)
    with pytest.raises(ValueError, match="non-negative"):
        Calibration([math.nan], "dubins")


def test_identity_mismatch_names_the_first_differing_field(car):
    identity = {"true_system": {"name": "dubins", "beta": 0.2}, "nominal_model": car.identity()}
    cal = Calibration([0.1, 0.2], "dubins", identity=identity)
    cal.check({"true_system": {"name": "dubins", "beta": 0.2}})
    with pytest.raises(CalibrationMismatch, match=r"true_system\.beta: 0\.2 in the "
                       r"calibration, 0\.05 expected"):
        cal.check({"true_system": {"name": "dubins", "beta": 0.05}})
    faster = Dubins(DubinsParams(speed=2.0))
    with pytest.raises(CalibrationMismatch, match=r"nominal_model\.speed"):
        cal.certify(np.zeros((3, 1)), _open(), faster, 0.5)
    assert identity_mismatch(identity, {"nominal_model": car.identity()}) is None


def _open():
    from cct_drake.problems import Circle, PlanningProblem, Workspace

    return PlanningProblem(Workspace(0, 0, 25, 25), (), np.array([3.0, 12.5, 0.0]),
                           Circle((20.0, 12.5), 3.0), horizon=400)


def test_coverage_check_uses_every_step():
    cal = Calibration(np.linspace(0.1, 1.0, 10), system="dubins")
    nominal = np.zeros((5, 3))
    true = np.zeros((5, 3))
    true[3, 0] = 0.59
    assert cal.covered(nominal, true, 0.5)
    true[3, 0] = 0.61
    assert not cal.covered(nominal, true, 0.5)


@pytest.mark.parametrize("field, value, message", [
    ("identity", [1], "identity: expected a JSON object, got a list"),
    ("identity", "x", "identity: expected a JSON object, got a string"),
    ("metadata", None, "metadata: expected a JSON object, got null"),
    ("score", "full-state", "score: expected a JSON object, got a string"),
    ("pac_delta", "x", "pac_delta: expected a number or null, got a string"),
    ("pac_delta", True, "pac_delta: expected a number or null, got a boolean"),
])
@pytest.mark.parametrize("levelwise", [False, True])
def test_a_field_of_the_wrong_type_is_one_line_naming_it(tmp_path, field, value, message,
                                                         levelwise):
    """A valid file with one field's JSON type changed: a ``ValueError`` naming the field
    (the CLI's exit 2), not an AttributeError on loading or a TypeError in ``q``."""
    import json

    cal = Calibration([0.1, 0.2, 0.3], "dubins", identity={"true_system": {"beta": 0.1}},
                      metadata={"label": "beta=0.1"})
    entry = cal.to_dict()
    if levelwise:
        entry = LevelwiseCalibration({0.5: cal}, "dubins", "auto", cal.metadata,
                                     cal.identity).to_dict()
        target = entry if field in ("identity", "metadata") else entry["levels"][0]
        message = message if target is entry else f"levels: {message}"
    else:
        target = entry
    target[field] = value
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"format": FORMAT, "calibrations": [entry]}))
    with pytest.raises(ValueError) as err:
        load_calibration(path).q(0.5)
    assert str(err.value) == message
