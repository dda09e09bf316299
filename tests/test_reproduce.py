"""``cct-drake reproduce``: claims judged from known summaries, and an end-to-end run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.config import load_config
from cct_drake.workflows.reproduction import (
    dubins_claims,
    paper_rows,
    paper_setting,
    quadrotor_claims,
)

CONFIGS = Path(__file__).resolve().parents[1] / "experiments" / "configs"
LEVELS = [0.3, 0.6, 0.9]


def _summary(betas, coverage, success, completion, baseline):
    rows = []
    for b, beta in enumerate(betas):
        for k, level in enumerate(LEVELS):
            rows.append({"system": "x", "beta": beta, "alpha": round(1 - level, 10),
                         "level": level, "coverage": coverage[b][k],
                         "planner_success_rate": success[b][k],
                         "task_completion_rate": completion[b][k],
                         "baseline_task_completion_rate": baseline[b][k]})
    return pd.DataFrame(rows)


def test_reproduce_runs_the_shipped_quadrotor_config_with_its_first_score_only():
    config = load_config(CONFIGS / "quadrotor.yaml")
    assert [s.name for s in config.calibration.score] == ["full-state", "time-normalized"]
    paper = paper_setting(config)
    assert [s.name for s in paper.calibration.score] == ["full-state"]
    unchanged = paper.model_dump(mode="json")
    unchanged["calibration"]["score"] = config.model_dump(mode="json")["calibration"]["score"]
    assert unchanged == config.model_dump(mode="json")


def test_dubins_claims_hold_on_a_summary_that_shows_them():
    s = _summary([0.05, 0.2], coverage=[[0.5, 0.7, 0.95], [0.8, 0.9, 1.0]],
                 success=[[0.9, 0.85, 0.8], [0.8, 0.7, 0.6]],
                 completion=[[0.5, 0.7, 0.95], [0.8, 0.9, 1.0]],
                 baseline=[[0.4, 0.4, 0.4], [0.2, 0.2, 0.2]])
    assert [c.holds for c in dubins_claims(s)] == [True, True, True, True, True]


def test_dubins_claims_fail_where_the_numbers_contradict_them():
    s = _summary([0.05, 0.2], coverage=[[0.2, 0.7, 0.95], [0.3, 0.6, 0.9]],
                 success=[[0.5, 0.85, 0.8], [0.8, 0.7, 0.6]],
                 completion=[[0.5, 0.7, 0.85], [0.8, 0.9, 1.0]],
                 baseline=[[0.6, 0.4, 0.4], [0.2, 0.2, 0.2]])
    claims = dubins_claims(s)
    # coverage 0.2 < 0.3; gap shrinks with beta; success rises for beta 0.05;
    # completion 0.85 < 0.9; baseline 0.6 beats 0.5.
    assert [c.holds for c in claims] == [False, False, False, False, False]
    assert "min(coverage - (1-α)) = -0.10" in claims[0].measured


def test_quadrotor_claims_and_the_papers_numbers():
    s = _summary([float("nan")], coverage=[[0.6, 0.8, 0.95]], success=[[0.9, 0.85, 0.8]],
                 completion=[[0.8, 0.9, 1.0]], baseline=[[0.55, 0.55, 0.55]])
    claims = quadrotor_claims(s)
    assert [c.holds for c in claims] == [True, True, True, True, True]
    assert claims[-1].measured.startswith("0.80 at 0.3, 1.00 at 0.9; baseline mean 0.55")
    far = s.assign(baseline_task_completion_rate=0.3)
    assert quadrotor_claims(far)[-1].holds is False


def test_claims_read_the_first_score_of_a_multi_score_summary():
    good = _summary([0.1], coverage=[[0.5, 0.7, 0.95]], success=[[0.9, 0.85, 0.8]],
                    completion=[[0.5, 0.7, 0.95]], baseline=[[0.4, 0.4, 0.4]])
    bad = good.assign(coverage=0.0)
    both = pd.concat([good.assign(score="full-state"), bad.assign(score="position")])
    assert paper_rows(both).equals(good.assign(score="full-state"))
    assert dubins_claims(paper_rows(both))[0].holds is True


def _dubins_only(tmp_path, seed, betas, n_calibration, n_test, alphas):
    """A configs folder holding a tiny dubins.yaml and no quadrotor.yaml."""
    configs = tmp_path / "configs"
    configs.mkdir()
    (configs / "dubins.yaml").write_text(yaml.safe_dump({
        "seed": seed,
        "system": {"name": "dubins", "betas": betas},
        "problems": {"horizon": 400},
        "calibration": {"n_problems": n_calibration, "plans_per_problem": 1},
        "evaluation": {"n_problems": n_test, "alphas": alphas},
    }))
    return configs


@pytest.mark.slow
def test_reproduce_runs_the_configs_present_and_skips_the_rest(tmp_path):
    configs = _dubins_only(tmp_path, seed=1, betas=[0.1, 0.2], n_calibration=4, n_test=3,
                           alphas=[0.7, 0.5])
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["reproduce", "--out", str(out), "--configs", str(configs),
                                      "--quiet", "--workers", "1"])
    assert result.exit_code == 0, result.output
    assert "quadrotor" in result.output and "skipped" in result.output
    for name in ("summary.csv", "figure.png", "figure.pdf", "report.md",
                 "dubins/results.csv", "dubins/store.sqlite"):
        assert (out / name).exists(), name
    summary = pd.read_csv(out / "summary.csv")
    pd.testing.assert_frame_equal(summary, pd.read_csv(out / "dubins" / "summary.csv"))
    report = (out / "report.md").read_text()
    assert "quadrotor**: not run" in report
    claims_section = report.split("## dubins: summary")[0]
    assert claims_section.count("| dubins |") == len(dubins_claims(summary))

    empty = tmp_path / "empty"
    empty.mkdir()
    refused = CliRunner().invoke(app, ["reproduce", "--out", str(out), "--configs", str(empty)])
    assert refused.exit_code == 2


@pytest.mark.slow
def test_reproduce_with_draws_reports_the_mean_and_spread_over_calibration_draws(tmp_path):
    configs = _dubins_only(tmp_path, seed=4, betas=[0.1], n_calibration=6, n_test=4,
                           alphas=[0.5])
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["reproduce", "--out", str(out), "--configs", str(configs),
                                      "--quiet", "--workers", "1", "--draws", "3"])
    assert result.exit_code == 0, result.output
    per_draw = [pd.read_csv(out / "dubins" / f"draw_{k}" / "summary.csv") for k in range(3)]
    assert len({frame.q.iloc[0] for frame in per_draw}) > 1  # independent calibrations
    mean = pd.read_csv(out / "summary.csv")
    assert mean.q.iloc[0] == pytest.approx(np.mean([f.q.iloc[0] for f in per_draw]))
    assert mean.n_found.iloc[0] == sum(f.n_found.iloc[0] for f in per_draw)
    spread = pd.read_csv(out / "summary_draws.csv")
    assert spread.draws.iloc[0] == 3
    assert spread.q_std.iloc[0] == pytest.approx(np.std([f.q.iloc[0] for f in per_draw], ddof=1))
    assert "Across calibration draws" in (out / "report.md").read_text()


def test_the_reproduction_figure_names_the_score_method_and_calibration_size():
    import matplotlib

    matplotlib.use("Agg")
    from cct_drake.workflows.captions import config_caption
    from cct_drake.workflows.reproduction import CASE_STUDIES, reproduction_figure

    name = CASE_STUDIES[0][0]
    summary = _summary([0.05], coverage=[[0.5, 0.7, 0.95]], success=[[0.9, 0.85, 0.8]],
                       completion=[[0.5, 0.7, 0.95]], baseline=[[0.4, 0.4, 0.4]])
    caption = config_caption(load_config(CONFIGS / "dubins.yaml"))
    fig = reproduction_figure({name: summary.assign(score="full-state")}, {name: caption})
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert any(t.startswith(name) and "full-state score" in t and
               "sup-over-plans, 100 calibration problems" in t for t in titles), titles
