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
