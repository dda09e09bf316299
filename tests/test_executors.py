"""Executors: the same results tables with 1 or 2 local workers and on a Dask cluster."""

from __future__ import annotations

import json

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.config import parse_config
from cct_drake.workflows.batch.executors import DaskExecutor, LocalExecutor, make_executor
from cct_drake.workflows.experiment import run_experiment

CONFIG = parse_config({
    "seed": 2,
    "system": {"name": "dubins", "betas": [0.1, 0.2]},
    "problems": {"horizon": 400},
    "calibration": {"n_problems": 10, "plans_per_problem": 2},
    "evaluation": {"n_problems": 6, "alphas": [0.6, 0.3]},
})
TIMING = ["planning_time_s"]  # wall-clock, differs between any two runs


def _fail_on_three(i):
    if i == 3:
        raise RuntimeError("task 3 failed")
    return i


def test_local_executor_yields_every_position_once():
    with LocalExecutor(2) as ex:
        got = dict(ex.map_unordered(abs, [-4, 3, -2, 1, 0]))
    assert got == {0: 4, 1: 3, 2: 2, 3: 1, 4: 0}


def test_a_failing_task_is_raised():
    with pytest.raises(RuntimeError, match="task 3 failed"):
        list(LocalExecutor(2).map_unordered(_fail_on_three, list(range(6))))


def test_executor_choice_is_checked():
    with pytest.raises(ValueError, match="--address"):
        make_executor("dask")
    with pytest.raises(ValueError, match="--executor must be one of"):
        make_executor("ray")
    with pytest.raises(ValueError, match="only used with --executor dask"):
        make_executor("local", address="tcp://127.0.0.1:1")
    with pytest.raises(ValueError, match="at least 1"):
        LocalExecutor(0)


@pytest.fixture(scope="module")
def one_worker():
    return run_experiment(CONFIG, workers=1, progress=False)


def _assert_same(result, reference):
    pd.testing.assert_frame_equal(result.results.drop(columns=TIMING),
                                  reference.results.drop(columns=TIMING))
    pd.testing.assert_frame_equal(result.summary, reference.summary)
    for label, cal in reference.calibrations.items():
        assert result.calibrations[label].scores.tolist() == cal.scores.tolist()


@pytest.mark.slow
def test_two_workers_give_the_one_worker_tables(one_worker):
    assert one_worker.results.found.any()
    _assert_same(run_experiment(CONFIG, workers=2, progress=False), one_worker)


@pytest.mark.slow
def test_dask_cluster_gives_the_local_tables(one_worker, tmp_path):
    import distributed  # the optional extra [distributed]; CI installs it

    config_path = tmp_path / "config.yaml"
    config_path.write_text(yaml.safe_dump(CONFIG.model_dump(mode="json")))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        client.wait_for_workers(2, timeout=60)
        with DaskExecutor(client=client) as ex:
            result = run_experiment(CONFIG, progress=False, executor=ex)
        # The same cluster reached from the command line by its address.
        cli = CliRunner().invoke(app, [
            "experiment", str(config_path), "--out", str(tmp_path / "run"), "--quiet",
            "--executor", "dask", "--address", cluster.scheduler_address,
        ])
    _assert_same(result, one_worker)
    assert cli.exit_code == 0, cli.output
    run = json.loads((tmp_path / "run" / "run.json").read_text())
    assert run["executor"] == "dask"
    pd.testing.assert_frame_equal(
        pd.read_csv(tmp_path / "run" / "results.csv").drop(columns=TIMING),
        _via_csv(one_worker.results, tmp_path / "reference.csv").drop(columns=TIMING),
    )


def _via_csv(frame, path):
    frame.to_csv(path, index=False)
    return pd.read_csv(path)
