"""A score added from outside the package: the example plug-in's taxicab score, one module
with the measure, the score, its config section and their one registration line
(tests/test_extending.py reads it from a YAML config).

That module is the whole of what a new score needs; the test runs it through the public
calibration API (quantile, tube, tightening, planning, certificate, JSON) exactly as a shipped
score.
"""


import numpy as np
import pytest
from installed_plugin import taxicab

from cct_drake.conformal import (
    Calibration,
    PositionScore,
    calibration_from_json,
    calibrations_to_json,
    score_class,
    score_from_dict,
)
from cct_drake.dynamics import Dubins, DubinsParams
from cct_drake.planners import RRTOptions, RRTPlanner
from cct_drake.registry import SCORES, Kind

# The score is the example plug-in's (tests/plugin_pkg/cct_drake_example_plugin/taxicab.py:
# the measure, the score, its config section and their one registration line).
TaxicabScore = taxicab.TaxicabScore


# ------------------------------------------------------------------ using it
def test_a_registered_score_calibrates_tightens_and_certifies(paper_distribution):
    nominal = Dubins()
    true = Dubins(DubinsParams(beta=0.03))
    planner = RRTPlanner(nominal, RRTOptions(max_iterations=3000))
    score, euclid = TaxicabScore(nominal.position_indices), PositionScore(nominal.position_indices)

    def draw(index):
        rng = np.random.default_rng(index)
        problem = paper_distribution.sample(rng, nominal.initial_state, nominal.position_indices)
        return problem, rng

    cal_scores, position_scores = [], []
    for index in range(30):
        problem, rng = draw(index)
        plan = planner.plan(problem, rng)
        if plan.found:
            pair = (nominal.rollout(problem.x_init, plan.controls),
                    true.rollout(problem.x_init, plan.controls))
            cal_scores.append(score.score(*pair))
            position_scores.append(euclid.score(*pair))
    assert len(cal_scores) >= 20
    # The 1- and 2-norms of a planar vector: ||v||_2 <= ||v||_1 <= sqrt(2) ||v||_2.
    cal_scores, position_scores = np.array(cal_scores), np.array(position_scores)
    assert np.all(cal_scores >= position_scores)
    assert np.all(cal_scores <= np.sqrt(2) * position_scores * (1 + 1e-12))
    assert np.any(cal_scores > position_scores * 1.01)  # plans do not run along the axes

    cal = Calibration(cal_scores, "dubins", score)
    alpha = 0.3
    q = cal.q(alpha)
    assert np.isfinite(q) and q == np.sort(cal_scores)[cal.rank(alpha) - 1]
    back = calibration_from_json(calibrations_to_json([cal]))
    assert type(back.score) is TaxicabScore and back.q(alpha) == q
    np.testing.assert_array_equal(back.tube(alpha, 5).offsets, np.full(5, q))

    certified = 0
    for index in range(100, 112):
        problem, rng = draw(index)
        plan = planner.plan(cal.tighten(problem, alpha), rng)
        if not plan.found:
            continue
        assert cal.certify(plan.controls, problem, nominal, alpha).certified
        certified += 1
        nominal_states = nominal.rollout(problem.x_init, plan.controls)
        true_states = true.rollout(problem.x_init, plan.controls)
        if cal.covered(nominal_states, true_states, alpha):
            # covered under the taxicab score: every true position lies in its ball
            gap = np.linalg.norm(true_states[:, :2] - nominal_states[:, :2], axis=-1)
            assert np.all(gap <= q + 1e-12)
    assert certified >= 4


def test_the_registry_finds_refuses_and_names():
    assert score_class("test-taxicab") is TaxicabScore
    assert type(score_from_dict({"name": "test-taxicab", "position_indices": [0, 1]})) is (
        TaxicabScore)
    with pytest.raises(ValueError, match=r"unknown score 'bogus'; known: \[.*'test-taxicab'"):
        score_class("bogus")
    assert SCORES.get("test-taxicab") == Kind(taxicab.TaxicabScoreConfig, TaxicabScore)
    with pytest.raises(ValueError, match="score 'test-taxicab' is already registered"):
        SCORES.register(Kind(taxicab.TaxicabScoreConfig, type("Other", (TaxicabScore,), {})))
    with pytest.raises(ValueError, match=r"unknown score 'auto'"):  # a choice, no class
        score_class("auto")


def test_the_config_score_reads_the_models_position_coordinates():
    """``score: test-taxicab`` measures the nominal model's position coordinates
    (``dynamics.position_indices``), as the shipped position score does; without its own
    ``from_spec`` it took the base class's and measured ``(0, 1)`` whatever the model."""

    class Model:
        position_indices = (2, 4)

    spec = taxicab.TaxicabScoreConfig()
    assert TaxicabScore.from_spec(spec, Model()).measure.position_indices == (2, 4)
    assert PositionScore.from_spec(spec, Model()).measure.position_indices == (2, 4)
