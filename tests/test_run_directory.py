"""A run directory: what it writes, and what a failed start leaves behind."""

from __future__ import annotations

import json

import pandas as pd
import pytest
import yaml

from cct_drake.config import parse_config
from cct_drake.workflows.batch.run_directory import (
    STORE_NAME,
    RunDirectory,
    RunDirectoryError,
    provenance,
)

CONFIG = parse_config({"seed": 7, "system": {"name": "dubins", "betas": [0.1]}})


def test_a_run_that_fails_before_its_first_task_leaves_nothing(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(RuntimeError, match="boom"), RunDirectory(out, CONFIG, "experiment"
                                                                 ).running(resume=False):
        raise RuntimeError("boom")
    assert not out.exists()


def test_a_kept_run_needs_resume_and_the_same_config_and_command(tmp_path):
    run = RunDirectory(tmp_path, CONFIG, "experiment")
    with run.running(resume=False) as store:
        store.phase("test", "k").put(0, [{"x": 1}])
    with pytest.raises(RunDirectoryError, match="pass --resume"), run.running(resume=False):
        pass
    said = []
    with run.running(resume=True, say=said.append) as store:
        assert store.phase("test", "k").done() == {0: [{"x": 1}]}
    assert said == [f"resuming {tmp_path}: 0 calibration and 1 test problems already finished"]
    other = RunDirectory(tmp_path, CONFIG.updated({"seed": 8}), "experiment")
    with pytest.raises(RunDirectoryError, match="--resume"), other.running(resume=True):
        pass
    assert (tmp_path / STORE_NAME).is_file()


def test_the_record_holds_the_resolved_config_and_the_provenance(tmp_path):
    run = RunDirectory(tmp_path, CONFIG, "compare")
    run.write_table(pd.DataFrame({"a": [1, 2]}), "t.csv")
    run.write_record({}, provenance(CONFIG, "compare", 0.0, workers=1))
    assert pd.read_csv(tmp_path / "t.csv").a.tolist() == [1, 2]
    assert parse_config(yaml.safe_load((tmp_path / "config.yaml").read_text())) == CONFIG
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["command"] == "compare" and record["seed"] == 7 and record["workers"] == 1
