"""The printed summary says how many plans a cell rests on and why a cell may mislead."""

import numpy as np
import pandas as pd

from cct_drake.workflows.summary_text import (
    COMPARE_RATES,
    EXPERIMENT_RATES,
    cell_note,
    summary_text,
)


def _summary(**changes):
    """Four cells of one true system: 40, 22 and 1 plans, and none."""
    table = pd.DataFrame({
        "planner": "rrt", "system": "dubins", "beta": 0.1, "true_system": "beta=0.1",
        "score": "full-state", "alpha": [0.5, 0.4, 0.2, 0.1], "level": [0.5, 0.6, 0.8, 0.9],
        "n_problems": 50, "q": [1.0, 1.1, 1.5, 2.0], "q_tightened": [1.0, 1.1, 1.5, 2.0],
        "n_found": [40, 22, 1, 0], "coverage": [0.6, 0.591, 0.0, np.nan],
        "planner_success_rate": [0.8, 0.44, 0.02, 0.0],
        "certified_success_rate": [0.8, 0.44, 0.02, 0.0],
        "task_completion_rate": [1.0, 0.95, 1.0, np.nan],
        "baseline_task_completion_rate": [0.2, 0.2, 0.0, np.nan],
        "median_planning_time_s": 0.1, "mean_control_effort": 2.0, "fallback_count": 0,
        "chosen_score": "full-state"})
    for key, value in changes.items():
        table[key] = value
    return table


def _lines(text):
    return text.splitlines()


def test_every_cell_gives_its_plans_its_interval_and_why_it_may_mislead():
    text = summary_text(_summary(), ["beta"], EXPERIMENT_RATES)
    header, *rows = _lines(text)
    assert header.split()[:3] == ["beta", "level", "q"]
    assert {"n_found", "coverage_95%", "note"} <= set(header.split())
    assert "q_pilot" not in header and "chosen_score" not in header
    assert "certified_success_rate" not in header  # equal to the planner's: not repeated
    assert "0.45–0.74" in rows[0] and rows[0].rstrip().endswith("0.2")  # 24/40: no note
    assert "below 1-α within its interval" in rows[1]  # 0.591 < 0.6 on 22 plans
    assert "few plans (< 10)" in rows[2]  # a coverage of 0 from one plan says why
    assert "no plans" in rows[3]


def test_a_shortfall_the_interval_does_not_explain_is_named():
    assert cell_note(100, 0.5, 0.9, 0.6) == "coverage below 1-α"
    assert cell_note(100, 0.91, 0.9, 0.95) == ""


def test_compare_names_the_level_as_the_experiment_does():
    header = _lines(summary_text(_summary(), ["planner", "beta"], COMPARE_RATES))[0].split()
    assert header[:4] == ["planner", "beta", "level", "q"] and "alpha" not in header


def test_what_the_methods_chose_is_printed_beside_the_radius():
    matched = _summary(q_tightened=[0.9, 1.0, 1.4, 1.9],
                       certified_success_rate=[0.5, 0.3, 0.0, 0.0])
    header = _lines(summary_text(matched, ["beta"], EXPERIMENT_RATES))[0].split()
    assert header[header.index("q") + 1] == "q_pilot"
    assert header[header.index("planner_success_rate") + 1] == "certified_success_rate"
    auto = _summary(score="auto", chosen_score=["position", "position", "full-state",
                                                "full-state"])
    text = summary_text(auto, ["beta"], EXPERIMENT_RATES)
    header, first, *_ = _lines(text)
    assert header.split()[header.split().index("q") + 1] == "chosen_score"
    assert "position" in first


def test_systems_of_equal_beta_are_told_apart_and_scores_shown():
    two = pd.concat([_summary(), _summary(true_system="gain=0.9", score="position",
                                          chosen_score="position")])
    header = _lines(summary_text(two, ["beta"], EXPERIMENT_RATES))[0].split()
    assert header[:3] == ["beta", "true_system", "score"]


def test_compare_tells_apart_systems_of_equal_beta_for_every_planner():
    cells = [_summary(planner=p, true_system=t) for p in ("rrt", "trajopt")
             for t in ("beta=0.1", "gain=0.9")]
    header = _lines(summary_text(pd.concat(cells), ["planner", "beta"], COMPARE_RATES))[0]
    assert header.split()[:3] == ["planner", "beta", "true_system"]
    one = pd.concat([_summary(planner=p) for p in ("rrt", "trajopt")])
    assert "true_system" not in summary_text(one, ["planner", "beta"], COMPARE_RATES)
