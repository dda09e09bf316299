"""The one batch runner: experiment and comparison are views of the same rows."""

from __future__ import annotations

import pandas as pd
import pytest

from cct_drake.config import parse_config
from cct_drake.workflows.compare import run_comparison
from cct_drake.workflows.experiment import run_experiment
from cct_drake.workflows.systems import SystemId, select_by_beta, system_by_id, true_systems

RRT = {"name": "rrt", "max_iterations": 2000}
TINY = {
    "seed": 4,
    # two true systems of equal beta: told apart by their ids, not by beta
    "system": {"name": "dubins", "betas": [0.05],
               "true_systems": [{"beta": 0.05, "turn_gain": 0.98, "label": "gain=0.98"}]},
    "problems": {"workspace": [0.0, 0.0, 25.0, 25.0], "goal_radius": 5.0, "horizon": 500},
    "planner": RRT,
    "calibration": {"n_problems": 10, "plans_per_problem": 2,
                    "score": ["full-state", "position"]},
    "evaluation": {"n_problems": 4, "alphas": [0.6, 0.3], "baseline": False},
    "planners": [RRT],
}
TIMING = ["planning_time_s"]


@pytest.fixture(scope="module")
def runs():
    config = parse_config(TINY)
    one_score = config.updated({"calibration": {"score": "full-state"}})
    return (run_experiment(config, workers=1, progress=False),
            run_comparison(config, workers=1, progress=False),
            run_comparison(one_score, workers=1, progress=False))


def test_systems_are_identified_by_their_ids_not_their_beta():
    systems = true_systems(parse_config(TINY).system)
    assert [s.id for s in systems] == [SystemId("beta=0.05"), SystemId("gain=0.98")]
    assert [s.beta for s in systems] == [0.05, 0.05]
    assert system_by_id(systems, SystemId("gain=0.98")) is systems[1]
    assert select_by_beta(systems, 0.05) is systems[0]  # --beta: the first of that beta
    with pytest.raises(ValueError, match=r"'beta=0\.3' is not one of"):
        system_by_id(systems, "beta=0.3")


@pytest.mark.slow
def test_the_experiment_and_the_comparison_agree_on_every_shared_cell(runs):
    experiment, comparison, _ = runs
    shared = [c for c in comparison.results.columns
              if c in experiment.results.columns and c not in TIMING]
    pd.testing.assert_frame_equal(experiment.results[shared], comparison.results[shared])
    keys = ["true_system", "score", "alpha"]
    measured = ["coverage", "planner_success_rate", "task_completion_rate", "n_found",
                "n_certified", "certified_failure_rate", "q", "q_tightened", "level"]
    pd.testing.assert_frame_equal(experiment.summary[keys + measured],
                                  comparison.summary[keys + measured])


@pytest.mark.slow
def test_the_comparison_runs_every_score_on_every_true_system(runs):
    _, comparison, one_score = runs
    summary = comparison.summary
    assert len(summary) == 2 * 2 * 2  # true systems x scores x alphas, one planner
    assert summary.n_found.min() >= 1  # every cell has plans to compare
    assert set(summary.true_system) == {"beta=0.05", "gain=0.98"}
    assert set(summary.score) == {"full-state", "position"}
    assert (summary.level == (1 - summary.alpha).round(10)).all()
    assert set(comparison.calibrations) == {f"rrt_{label}_{score}"
                                            for label in ("beta=0.05", "gain=0.98")
                                            for score in ("full-state", "position")}
    # Paired: a score's rows are those of a comparison with that score alone.
    rows = comparison.results
    full = rows[rows.score == "full-state"].reset_index(drop=True).drop(columns=TIMING)
    pd.testing.assert_frame_equal(full, one_score.results.drop(columns=TIMING))


def _rows(found, certified, chosen="full-state"):
    """Result rows of one cell on len(found) test problems (the fields summarise_grid reads)."""
    n = len(found)
    return pd.DataFrame({
        "system": "dubins", "beta": 0.05, "score": "auto", "alpha": 0.1, "level": 0.9,
        "problem_id": range(n), "planner": "rrt", "status": "found", "found": found,
        "certified": certified, "covered": found, "task_completed": found, "q": 1.0,
        "planning_time_s": 0.1, "q_tightened": 0.8, "iterations": 1, "n_steps": 10,
        "true_system": "beta=0.05", "control_effort": 1.0, "path_length": 1.0,
        "min_clearance": 1.0, "fell_back": False, "verification_failed": False,
        "chosen_score": chosen})


def test_certified_success_counts_only_plans_the_certificate_accepted():
    from cct_drake.workflows.runner import SUMMARY_FIELDS, summarise_grid

    # 4 problems, 3 plans returned (on the pilot-tightened problem), 1 certified
    summary = summarise_grid(_rows([True, True, True, False], [True, False, False, False],
                                   "time-normalized"))
    row = summary.iloc[0]
    assert row.planner_success_rate == 0.75  # the paper's metric, unchanged
    assert row.certified_success_rate == 0.25
    assert row.chosen_score == "time-normalized"
    assert SUMMARY_FIELDS[-2:] == ["certified_success_rate", "chosen_score"]


def test_chosen_score_is_the_levels_own_for_auto_and_the_score_otherwise():
    import numpy as np

    from cct_drake.conformal import Calibration, LevelwiseCalibration
    from cct_drake.dynamics import Dubins
    from cct_drake.workflows.build import make_score
    from cct_drake.workflows.runner import chosen_score

    def cal(name):
        spec = parse_config({"system": {"name": "dubins", "betas": [0.1]},
                             "calibration": {"score": name}}).calibration.score[0]
        return Calibration(np.arange(1.0, 20.0), "dubins", make_score(spec, Dubins()))

    auto = LevelwiseCalibration({0.5: cal("position"), 0.1: cal("full-state")}, "dubins")
    assert chosen_score(auto, 0.5) == "position" and chosen_score(auto, 0.1) == "full-state"
    assert chosen_score(cal("position"), 0.3) == "position"


@pytest.mark.slow
def test_the_views_end_with_the_new_columns_and_count_them(runs):
    experiment, comparison, _ = runs
    for summary in (experiment.summary, comparison.summary):
        assert list(summary.columns[-2:]) == ["certified_success_rate", "chosen_score"]
        assert (summary.certified_success_rate * summary.n_problems
                == summary.n_certified).all()
        assert (summary.chosen_score == summary.score).all()  # no auto: the score itself
    for results in (experiment.results, comparison.results):
        assert results.columns[-1] == "chosen_score"
        assert (results.chosen_score == results.score).all()
