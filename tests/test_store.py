"""The result store, the task runner's record of finished tasks, and progress lines."""

from __future__ import annotations

import io
import math
import sqlite3

import numpy as np
import pytest

from cct_drake.config import parse_config
from cct_drake.workflows.batch.pool import run_tasks
from cct_drake.workflows.batch.progress import Progress
from cct_drake.workflows.batch.store import (
    ResultStore,
    StoreBusy,
    StoreMismatch,
    calibration_key,
    config_hash,
)
from cct_drake.workflows.calibration import calibrate, problem_scores
from cct_drake.workflows.experiment import run_experiment

BASE = {
    "seed": 1,
    "system": {"name": "dubins", "betas": [0.1]},
    "problems": {"horizon": 300},
    "planner": {"name": "rrt", "max_iterations": 300},
    "calibration": {"n_problems": 4, "plans_per_problem": 1},
    "evaluation": {"n_problems": 2, "alphas": [0.5]},
}


def _config(**sections):
    data = {**BASE, **sections}
    return parse_config(data)


def test_rows_read_back_bit_identical_and_visible_to_another_connection(tmp_path):
    values = [0.1, 1 / 3, math.pi * 1e-300, -0.0, math.inf, float(np.float64(2.0) / 7)]
    with ResultStore(tmp_path / "s.sqlite") as store:
        phase = store.phase("test", "k")
        phase.put(3, {"values": values, "ok": True})
        phase.put(0, {"values": [], "ok": False})
        # A committed row is on disk: a separate connection (another process) sees it.
        other = sqlite3.connect(tmp_path / "s.sqlite")
        assert other.execute("SELECT COUNT(*) FROM tasks").fetchone() == (2,)
        other.close()
    with ResultStore(tmp_path / "s.sqlite") as store:
        done = store.phase("test", "k").done()
    assert list(done) == [0, 3]
    back = done[3]["values"]
    assert [v.hex() for v in back] == [v.hex() for v in values]
    assert done[0] == {"values": [], "ok": False}


def test_a_task_is_never_stored_twice(tmp_path):
    with ResultStore(tmp_path / "s.sqlite") as store:
        phase = store.phase("calibration", "k")
        phase.put(1, [1.0])
        with pytest.raises(sqlite3.IntegrityError):
            phase.put(1, [1.0])
        assert len(phase) == 1
        assert len(store.phase("calibration", "other-key")) == 0


def test_run_is_bound_to_its_config(tmp_path):
    config = _config()
    with ResultStore(tmp_path / "s.sqlite") as store:
        assert store.bind_run(config) is False
        assert store.bind_run(config) is True
    changed = _config(planner={"name": "rrt", "max_iterations": 301})
    with ResultStore(tmp_path / "s.sqlite") as store, pytest.raises(StoreMismatch) as err:
        store.bind_run(changed)
    assert "\n" not in str(err.value)
    assert "another config" in str(err.value)


def test_a_run_is_held_by_one_process_at_a_time(tmp_path):
    config = _config()
    first = ResultStore(tmp_path / "s.sqlite")
    first.bind_run(config)
    # A second holder (flock is per open file, so this stands for another process).
    with ResultStore(tmp_path / "s.sqlite") as second, pytest.raises(StoreBusy):
        second.bind_run(config)
    first.close()
    with ResultStore(tmp_path / "s.sqlite") as third:
        assert third.bind_run(config) is True


def test_calibration_key_depends_on_exactly_its_sections():
    config = _config()
    assert calibration_key(config) == calibration_key(
        _config(evaluation={"n_problems": 5, "alphas": [0.2, 0.5]})
    )
    for changed in (
        _config(seed=2),
        _config(system={"name": "dubins", "betas": [0.2]}),
        _config(problems={"horizon": 301}),
        _config(planner={"name": "rrt", "max_iterations": 301}),
        _config(calibration={"n_problems": 4, "plans_per_problem": 2}),
    ):
        assert calibration_key(changed) != calibration_key(config)
    assert config_hash(config) != config_hash(
        _config(evaluation={"n_problems": 5, "alphas": [0.5]})
    )


class ListRecord:
    """A task record in memory."""

    def __init__(self, done=None):
        self.rows = dict(done or {})
        self.puts = []

    def done(self):
        return dict(self.rows)

    def put(self, item, result):
        self.puts.append(item)
        self.rows[item] = result


def test_run_tasks_runs_only_missing_tasks_and_keeps_order():
    calls = []

    def square(i):
        calls.append(i)
        return i * i

    record = ListRecord({1: 1, 4: 16})
    out = run_tasks(square, range(6), workers=1, progress=False, record=record)
    assert out == [0, 1, 4, 9, 16, 25]
    assert calls == [0, 2, 3, 5]
    assert record.puts == [0, 2, 3, 5]
    with pytest.raises(ValueError, match="not in this batch"):
        run_tasks(square, range(3), workers=1, progress=False, record=ListRecord({7: 49}))


def test_run_tasks_in_a_pool_stores_every_task_once():
    record = ListRecord({2: 4})
    out = run_tasks(abs, [-3, 2, -1, 5, -8], workers=2, progress=False, record=record)
    assert out == [3, 4, 1, 5, 8]  # 2 came from the record (4), not from abs
    assert sorted(record.puts) == [-8, -3, -1, 5]


def test_progress_writes_periodic_lines_when_not_a_terminal():
    now = [0.0]
    stream = io.StringIO()
    bar = Progress(10, "calibration", initial=2, stream=stream, interval=10.0,
                   clock=lambda: now[0])
    for _ in range(4):
        now[0] += 4.0
        bar.update()  # at t = 4, 8, 12, 16: a line at 12 only
    bar.close()
    lines = stream.getvalue().splitlines()
    assert lines[0] == "calibration: 5/10 (50%), 0.25 tasks/s, elapsed 00:12, ETA 00:20"
    assert lines[1] == "calibration: 6/10 (60%), 0.25 tasks/s, elapsed 00:16, ETA 00:16"
    assert len(lines) == 2


def test_disabled_progress_writes_nothing():
    stream = io.StringIO()
    with Progress(3, stream=stream, enabled=False, interval=0.0) as bar:
        bar.update(3)
    assert stream.getvalue() == ""


def test_calibration_is_reused_from_the_store_and_recomputed_after_a_change(tmp_path,
                                                                         monkeypatch):
    config = _config()
    with ResultStore(tmp_path / "s.sqlite") as store:
        first = calibrate(config, workers=1, progress=False, store=store)

        def must_not_run(config, index):
            raise AssertionError("a stored calibration problem was recomputed")

        monkeypatch.setattr(problem_scores, "score_problem", must_not_run)
        again = calibrate(config, workers=1, progress=False, store=store)
        assert np.array_equal(again["beta=0.1"].scores, first["beta=0.1"].scores)
        assert again["beta=0.1"].metadata == first["beta=0.1"].metadata
        changed = _config(planner={"name": "rrt", "max_iterations": 301})
        with pytest.raises(AssertionError, match="recomputed"):
            calibrate(changed, workers=1, progress=False, store=store)


def test_a_shared_calibration_cache_serves_experiments_that_differ_in_evaluation(
        tmp_path, monkeypatch):
    cache = ResultStore(tmp_path / "cache.sqlite")
    first = run_experiment(_config(), workers=1, progress=False,
                           store=ResultStore(tmp_path / "run1.sqlite"), calibration_store=cache)

    def must_not_run(config, index):
        raise AssertionError("a cached calibration problem was recomputed")

    monkeypatch.setattr(problem_scores, "score_problem", must_not_run)
    other = _config(evaluation={"n_problems": 3, "alphas": [0.5, 0.4]})
    run2 = ResultStore(tmp_path / "run2.sqlite")
    second = run_experiment(other, workers=1, progress=False, store=run2,
                            calibration_store=cache)
    assert second.calibrations["beta=0.1"].scores.tolist() == \
        first.calibrations["beta=0.1"].scores.tolist()
    assert run2.counts() == {"test": 3}  # the run's own store holds only its test problems
    assert cache.counts() == {"calibration": 4}
