import math

import numpy as np
import pytest

from cct_drake.conformal import Calibration, FullStateScore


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
    cal.save(path)
    back = Calibration.load(path)
    np.testing.assert_array_equal(back.scores, cal.scores)
    assert back.system == "dubins" and back.metadata == cal.metadata
    assert isinstance(back.score, FullStateScore)
    assert "beta=0.1" in repr(back)


def test_bad_files_are_refused(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format_version": 1}')
    with pytest.raises(ValueError, match="not a calibration file"):
        Calibration.load(bad)
    bad.write_text('{"format_version": 99, "scores": []}')
    with pytest.raises(ValueError, match="unsupported calibration format"):
        Calibration.load(bad)


def test_coverage_check_uses_every_step():
    cal = Calibration(np.linspace(0.1, 1.0, 10), system="dubins")
    nominal = np.zeros((5, 3))
    true = np.zeros((5, 3))
    true[3, 0] = 0.59
    assert cal.covered(nominal, true, 0.5)
    true[3, 0] = 0.61
    assert not cal.covered(nominal, true, 0.5)
