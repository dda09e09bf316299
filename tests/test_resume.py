"""kill -9 a running ``cct-drake experiment``, resume it, and get the uninterrupted tables.

The run is killed (SIGKILL to its whole process group, pool workers included) once the store
holds a few finished calibration problems, resumed and killed again in the test phase, then
resumed to the end. Its ``results.csv`` must equal an uninterrupted run's in every column but
``planning_time_s`` (a wall-clock measurement that differs between any two runs), and its
``summary.csv`` must equal it exactly.
"""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time

import pandas as pd
import pytest
import yaml

from cct_drake.config import load_config
from cct_drake.workflows.experiment import run_experiment

pytestmark = pytest.mark.slow

CONFIG = {
    "seed": 5,
    "system": {"name": "dubins", "betas": [0.1, 0.2]},
    "problems": {"horizon": 400},
    "planner": {"name": "rrt", "max_iterations": 1500},
    "calibration": {"n_problems": 16, "plans_per_problem": 2},
    "evaluation": {"n_problems": 10, "alphas": [0.6, 0.3]},
}
CLI = [sys.executable, "-m", "cct_drake.cli", "experiment"]
TIMING = ["planning_time_s"]


def _env():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    return {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}


def _write(path, data):
    path.write_text(yaml.safe_dump(data))
    return path


def _finished(store, phase) -> int:
    if not store.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=5) as conn:
            return conn.execute("SELECT COUNT(*) FROM tasks WHERE phase = ?",
                                (phase,)).fetchone()[0]
    except sqlite3.OperationalError:  # tables not created yet
        return 0


def _run_and_kill(args, store, phase, at_least, timeout=300.0):
    """Start the CLI, SIGKILL its process group once ``phase`` has ``at_least`` stored tasks."""
    proc = subprocess.Popen(args, env=_env(), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + timeout
    try:
        while _finished(store, phase) < at_least:
            assert proc.poll() is None, f"run ended before the kill: {proc.stderr.read()}"
            assert time.monotonic() < deadline, "the run made no progress"
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
        proc.stderr.close()
    return proc.returncode


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """Results and summary of the config run in one go (in-process, one worker)."""
    path = _write(tmp_path_factory.mktemp("ref") / "config.yaml", CONFIG)
    result = run_experiment(load_config(path), workers=1, progress=False)
    return result


def test_resume_after_kill_9_gives_the_uninterrupted_tables(tmp_path, uninterrupted):
    config = _write(tmp_path / "config.yaml", CONFIG)
    out = tmp_path / "run"
    store = out / "store.sqlite"
    args = [*CLI, str(config), "--out", str(out), "--workers", "2"]

    assert _run_and_kill(args, store, "calibration", 3) == -signal.SIGKILL
    n_cal = _finished(store, "calibration")
    assert 3 <= n_cal < CONFIG["calibration"]["n_problems"]
    assert not (out / "results.csv").exists()

    # Resumed and killed again, now among the test problems.
    resume = [*args, "--resume"]
    assert _run_and_kill(resume, store, "test", 2) == -signal.SIGKILL
    assert _finished(store, "calibration") == CONFIG["calibration"]["n_problems"]
    assert _finished(store, "test") < CONFIG["evaluation"]["n_problems"]

    done = subprocess.run(resume, env=_env(), capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "resuming" in done.stderr
    assert _finished(store, "test") == CONFIG["evaluation"]["n_problems"]

    results = pd.read_csv(out / "results.csv")
    summary = pd.read_csv(out / "summary.csv")
    reference = tmp_path / "reference"
    reference.mkdir()
    uninterrupted.results.to_csv(reference / "results.csv", index=False)
    uninterrupted.summary.to_csv(reference / "summary.csv", index=False)
    expected = pd.read_csv(reference / "results.csv")
    assert len(results) == len(expected)  # none lost, none duplicated
    pd.testing.assert_frame_equal(results.drop(columns=TIMING), expected.drop(columns=TIMING))
    pd.testing.assert_frame_equal(summary, pd.read_csv(reference / "summary.csv"))
    assert results.found.any()  # the comparison covers certified, executed plans too


def test_resume_refuses_a_changed_config(tmp_path):
    small = {**CONFIG, "calibration": {"n_problems": 2, "plans_per_problem": 1},
             "evaluation": {"n_problems": 1, "alphas": [0.5]}}
    config = _write(tmp_path / "config.yaml", small)
    out = tmp_path / "run"
    first = subprocess.run([*CLI, str(config), "--out", str(out), "--quiet", "--workers", "1"],
                           env=_env(), capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stderr

    again = subprocess.run([*CLI, str(config), "--out", str(out), "--quiet"],
                           env=_env(), capture_output=True, text=True, timeout=600)
    assert again.returncode == 2
    assert again.stderr.strip().splitlines() == [again.stderr.strip()]
    assert "--resume" in again.stderr

    changed = _write(tmp_path / "changed.yaml", {**small, "seed": 6})
    refused = subprocess.run([*CLI, str(changed), "--out", str(out), "--resume", "--quiet"],
                             env=_env(), capture_output=True, text=True, timeout=600)
    assert refused.returncode == 2
    message = refused.stderr.strip()
    assert "\n" not in message
    assert message.startswith("error: --resume:") and "another config" in message
