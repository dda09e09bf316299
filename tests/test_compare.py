"""The planner comparison, end to end on a tiny config."""

from __future__ import annotations

import json
import shutil
import time

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.config import parse_config
from cct_drake.workflows.batch.store import ResultStore
from cct_drake.workflows.compare import COMPARE_COLUMNS, comparison_calibrations

TINY = {
    "seed": 3,
    "system": {"name": "dubins", "betas": [0.1]},
    "calibration": {"n_problems": 6, "plans_per_problem": 2},
    "evaluation": {"n_problems": 3, "alphas": [0.5], "baseline": False},
    "planners": [{"name": "rrt"}, {"name": "trajopt"}, {"name": "rrt+trajopt"}],
}


def test_mixed_calibration_takes_the_sup_over_both_planners(tmp_path):
    def scores(names, store):
        config = parse_config({**TINY, "comparison": {"calibration_planners": names}})
        calibrations = comparison_calibrations(config, workers=1, progress=False, store=store)
        key = ("beta=0.1", "full-state")
        assert calibrations["rrt", *key] is calibrations["trajopt", *key]  # one shared set
        return calibrations["rrt", *key].scores

    # one store: each planner's calibration problems are planned once, then read back
    with ResultStore(tmp_path / "store.sqlite") as store:
        rrt, opt = scores(["rrt"], store), scores(["rrt+trajopt"], store)
        mixed = scores(["rrt", "rrt+trajopt"], store)
    np.testing.assert_array_equal(mixed, np.maximum(rrt, opt))


def test_a_fitted_score_calibrates_on_its_quantile_split_from_one_planner_only():
    fitted = {**TINY["calibration"], "score": {"name": "time-normalized", "fit_fraction": 0.5}}
    # the rrt alone: the calibrations of the other compared planners are not looked at here
    config = parse_config({**TINY, "calibration": fitted, "planners": [{"name": "rrt"}]})
    calibrations = comparison_calibrations(config, workers=1, progress=False)
    cal = calibrations["rrt", "beta=0.1", "time-normalized"]
    assert cal.problem_indices.tolist() == [3, 4, 5] and cal.score.fit_indices == (0, 1, 2)
    both = parse_config({**TINY, "calibration": fitted,
                         "comparison": {"calibration_planners": ["rrt", "rrt+trajopt"]}})
    with pytest.raises(ValueError, match="needs a single calibration planner"):
        comparison_calibrations(both, workers=1, progress=False)


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    """One ``cct-drake compare`` of the tiny config, shared by the tests that read its output:
    the config file, the run directory, the CLI's result and the time just before the call."""
    config = tmp_path_factory.mktemp("compare") / "tiny.yaml"
    config.write_text(yaml.safe_dump(TINY))
    out = config.parent / "out"
    before = time.time()
    res = CliRunner().invoke(app, ["compare", str(config), "--out", str(out), "--quiet",
                                   "--workers", "1"])
    assert res.exit_code == 0, res.output
    return config, out, res, before


def test_compare_command_end_to_end(compared):
    _, out, res, before = compared
    # run.json records the same provenance as an experiment's, stamped when the run began.
    run = json.loads((out / "run.json").read_text())
    assert run["command"] == "compare" and run["executor"] == "local"
    assert run["workers"] == 1 and run["resumed"] is False
    started = time.mktime(time.strptime(run["started"], "%Y-%m-%dT%H:%M:%S%z"))
    # stamped as the run began: within seconds of the call (imports take a few on a busy
    # machine), not at the end
    assert before - 1.0 <= started <= before + 10.0
    for planner in ("rrt", "trajopt", "rrt+trajopt"):  # each calibrated with its own plans
        assert (out / f"calibration_{planner}_beta=0.1.json").is_file()
    table = pd.read_csv(out / "compare.csv")
    assert list(table.columns) == COMPARE_COLUMNS
    assert sorted(table.planner) == ["rrt", "rrt+trajopt", "trajopt"]
    assert (table.n_problems == 3).all()
    assert table.planner_success_rate.between(0, 1).all()
    assert (out / "compare.png").stat().st_size > 0
    assert table.certified_failure_rate.between(0, 1).all()
    check = pd.read_csv(out / "coverage_check.csv")
    assert set(check.calibration_planners) == {"own plans"}
    assert "calibrated on its own plans" in res.output
    # the printed table names the level as the experiment does, and says why 3 plans mislead
    header = next(line for line in res.output.splitlines() if line.lstrip().startswith("planner"))
    assert {"level", "n_found", "coverage_95%", "note"} <= set(header.split())
    assert "alpha" not in header.split()
    assert "few plans (< 10)" in res.output or "no plans" in res.output
    assert list(table.columns[-2:]) == ["certified_success_rate", "chosen_score"]


def test_compare_without_planners_is_a_usage_error(tmp_path):
    config = tmp_path / "none.yaml"
    config.write_text(yaml.safe_dump({k: v for k, v in TINY.items() if k != "planners"}))
    res = CliRunner().invoke(app, ["compare", str(config), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "planners" in res.output


def test_compare_resumes_from_its_store(compared, tmp_path):
    """A finished comparison resumed runs nothing again and writes the same table."""
    config, finished, _, _ = compared
    out = tmp_path / "out"  # a copy of the finished run, so that the shared one stays as it was
    shutil.copytree(finished, out)
    args = ["compare", str(config), "--out", str(out), "--quiet", "--workers", "1"]
    first = pd.read_csv(out / "results.csv")
    again = CliRunner().invoke(app, args)
    assert again.exit_code == 2 and "--resume" in again.output
    resumed = CliRunner().invoke(app, [*args, "--resume"])
    assert resumed.exit_code == 0, resumed.output
    second = pd.read_csv(out / "results.csv")
    pd.testing.assert_frame_equal(first, second)  # stored rows, timings included
