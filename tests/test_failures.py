"""Every failure of the command line is one line on stderr, with exit code 2 (or 130 for
Ctrl-C), raised before any work where it can be, and leaves nothing that blocks a rerun."""

import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_helpers import CONFIGS, QUICK, TINY, config_file, fails

from cct_drake.config import load_config
from cct_drake.workflows.batch.store import ResultStore

TRAIN = CONFIGS / "train_quadrotor_nominal.yaml"


@pytest.mark.parametrize("problems, what", [
    ({"obstacle_radius": [40.0, 41.0]}, "start"),
    ({"workspace": [0, 0, 10, 10], "n_obstacles": 200, "goal_radius": 2.0,
      "min_goal_distance": 5.0}, "start"),
    ({"min_goal_distance": 35.0}, "goal at least 35"),
])
@pytest.mark.parametrize("command", ["experiment", "compare", "calibrate"])
def test_an_unsampleable_distribution_is_refused_before_any_work(tmp_path, problems, what,
                                                                command):
    config = config_file(tmp_path, {**TINY, "problems": problems,
                              "planners": [{"name": "rrt"}]})
    out = tmp_path / ("cal.json" if command == "calibrate" else "run")
    line = fails([command, config, "--out", out, "--quiet"])
    assert re.search(rf"problems: cannot sample a free {what}.* after 10000 tries \(", line)
    assert not out.exists()


def test_a_failed_run_leaves_nothing_that_blocks_a_rerun(tmp_path):
    out = tmp_path / "run"
    config = config_file(tmp_path, TINY)  # no planners list: compare has nothing to compare
    first = fails(["compare", config, "--out", out, "--quiet", "--workers", "1"])
    assert "lists no planners" in first
    assert not out.exists()
    assert fails(["compare", config, "--out", out, "--quiet", "--workers", "1"]) == first


@pytest.mark.parametrize("made_by, resumed_by", [("experiment", "compare"),
                                                 ("compare", "experiment")])
def test_a_directory_is_resumed_only_by_the_command_that_made_it(tmp_path, made_by,
                                                                resumed_by):
    config = config_file(tmp_path, {**TINY, "planners": [{"name": "rrt"}]})
    out = tmp_path / "run"
    with ResultStore(out / "store.sqlite") as store:
        store.bind_run(load_config(config), made_by)
    line = fails([resumed_by, config, "--out", out, "--resume", "--quiet"])
    assert f"holds a run of '{made_by}', not of '{resumed_by}'" in line
    assert sorted(p.name for p in out.iterdir()) == ["store.sqlite", "store.sqlite.lock"]


def test_a_live_run_is_named_with_its_pid(tmp_path):
    config = config_file(tmp_path, TINY)
    out = tmp_path / "run"
    holder = ResultStore(out / "store.sqlite")
    holder.bind_run(load_config(config), "experiment")
    try:
        for extra in ([], ["--resume"]):
            line = fails(["experiment", config, "--out", out, "--quiet", *extra])
            assert f"in use by another running process (pid {os.getpid()})" in line
    finally:
        holder.close()


@pytest.mark.parametrize("args, message", [
    (["calibrate", QUICK, "--out", "{tmp}"], "is a directory; name a file in it"),
    (["train-nominal", TRAIN, "--out", "{tmp}"], "is a directory; name a file in it"),
    (["calibrate", QUICK, "--out", "{file}/cal.json"], "is a file, not a folder"),
    (["train-nominal", TRAIN, "--out", "{file}/m.pt"], "is a file, not a folder"),
    (["solve", QUICK, "--seed", "0", "--alpha", "0.2", "--json", "{file}/s.json"],
     "is a file, not a folder"),
    (["solve", QUICK, "--seed", "0", "--alpha", "0.2", "--plot", "{tmp}"], "is a directory"),
    (["solve", QUICK, "--seed", "0", "--alpha", "0.2", "--animate", "{tmp}"], "is a directory"),
    (["experiment", QUICK, "--out", "{file}"], "is a file, not a result directory"),
    (["compare", QUICK, "--out", "{file}/run"], "is a file, not a folder"),
    (["reproduce", "--out", "{file}"], "is a file, not a result directory"),
])
def test_output_paths_are_checked_before_the_work(tmp_path, args, message):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    args = [str(a).format(tmp=tmp_path, file=blocker) for a in args]
    start = time.perf_counter()
    assert message in fails(args)
    assert time.perf_counter() - start < 5, "the check must come before calibrating/training"


@pytest.mark.parametrize("content", ["[1, 2]", '"scores"', "17"])
def test_a_calibration_that_is_not_an_object_is_one_line(tmp_path, content):
    path = tmp_path / "cal.json"
    path.write_text(content)
    line = fails(["solve", QUICK, "--seed", "0", "--alpha", "0.2", "--calibration", path])
    assert f"--calibration {path}: not a calibration file" in line


def _damage(path: Path, how: str) -> None:
    if how == "empty":
        path.write_bytes(b"")
    elif how == "zeroed":
        path.write_bytes(bytes(path.stat().st_size))
    elif how == "truncated":
        path.write_bytes(path.read_bytes()[:5000])
    else:
        path.write_bytes(b"not a database " * 100)


def _filled_store(path: Path) -> None:
    with ResultStore(path) as store:
        phase = store.phase("calibration", "k")
        for i in range(200):
            phase.put(i, {"scores": [float(i)] * 50})


@pytest.mark.parametrize("how", ["empty", "zeroed", "truncated", "garbage"])
@pytest.mark.parametrize("option", ["--out", "--cache", "--store"])
def test_a_damaged_store_is_one_line_that_says_how_to_start_over(tmp_path, how, option):
    config = config_file(tmp_path, TINY)
    store = tmp_path / "run" / "store.sqlite"
    _filled_store(store)
    _damage(store, how)
    if option == "--out":
        args = ["experiment", config, "--out", store.parent, "--resume"]
    elif option == "--cache":
        args = ["experiment", config, "--out", tmp_path / "other", "--cache", store]
    else:
        args = ["calibrate", config, "--out", tmp_path / "cal.json", "--store", store]
    line = fails([*args, "--quiet"])
    if how == "garbage":  # no SQLite file at all: perhaps the wrong path, never "delete it"
        assert f"{option}: {store} is not a result store (it looks like a text file)" in line
        assert "delete" not in line
    else:
        assert f"{option}: {store} is damaged" in line
        assert "delete it" in line and "to start over" in line
    assert not (tmp_path / "other").exists()


@pytest.mark.parametrize("text, message", [
    ("system: {name: dubins, betas: [0.05], dt: .inf}", "system.dt: Input should be a finite"),
    ("system: {name: dubins, betas: [.nan]}", "finite"),
    ("seed: 1\nseed: 2\nsystem: {name: dubins, betas: [0.05]}", "duplicate key 'seed' (line 2)"),
    ("system: {name: dubins, betas: [0.05], betas: [0.1]}", "duplicate key 'betas'"),
    ("system: {name: dubins, betas: [0.05]}\nproblems: {n_obstacles: true}",
     "n_obstacles: expected a number or text, got a boolean"),
    ("system: {name: dubins, betas: [true]}", "betas: expected a number or text"),
    ("system: {name: dubins, betas: [0.05], true_systems: [{turn_gain: true}]}",
     "system.true_systems.0: turn_gain: expected a number or text"),
    ("system: {name: dubins, betas: [0.05]}\nevaluation: {baseline: false}", None),
])
def test_configs_refuse_infinite_numbers_duplicate_keys_and_booleans_for_numbers(
        tmp_path, text, message):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    if message is None:
        assert load_config(path).evaluation.baseline is False
        return
    assert message in fails(["calibrate", path, "--out", tmp_path / "cal.json"])


@pytest.mark.parametrize("args, message", [
    (["calibrate"], "Missing argument 'CONFIG'."),
    (["bogus"], "No such command 'bogus'."),
    (["calibrate", QUICK, "--out", "x.json", "--bogus"], "No such option: --bogus"),
    (["solve", QUICK, "--problem", "-1", "--alpha", "0.2"], "Invalid value for '--problem'"),
    (["experiment", QUICK, "--out", "d", "--executor", "ray"], "--executor must be one of"),
    (["solve", QUICK, "--seed", "0", "--alpha", "0.2", "--calibration", "missing.json"],
     "cannot read (No such file or directory)"),
])
def test_usage_errors_are_one_line(args, message):
    assert message in fails(args)


def _stored_tasks(path: Path) -> int:
    try:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=1) as conn:
            return conn.execute("SELECT COUNT(*) FROM tasks").fetchone()[0]
    except sqlite3.Error:
        return 0


@pytest.mark.slow
def test_ctrl_c_is_one_line_exit_130_and_the_store_resumes(tmp_path):
    config = config_file(tmp_path, {"calibration": {"n_problems": 400, "plans_per_problem": 2},
                              "evaluation": {"n_problems": 4, "alphas": [0.5]}})
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "cct_drake.cli", "experiment", str(config), "--out", str(out),
           "--quiet", "--workers", "2"]
    # Ctrl-C as a shell delivers it: a test runner's worker may ignore SIGINT, and an ignored
    # signal stays ignored in its children (then Python installs no KeyboardInterrupt).
    run = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           start_new_session=True,
                           preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while _stored_tasks(out / "store.sqlite") < 3 and time.monotonic() < deadline:
        time.sleep(0.2)
    os.killpg(run.pid, signal.SIGINT)  # the terminal's Ctrl-C reaches the whole group
    _, err = run.communicate(timeout=120)
    assert run.returncode == 130, err
    assert re.fullmatch(r"interrupted; (\d+) tasks stored in .*store\.sqlite, rerun with "
                        r"--resume\n", err), err
    stored = int(re.search(r"(\d+) tasks", err).group(1))
    assert stored == _stored_tasks(out / "store.sqlite") >= 3
    with ResultStore(out / "store.sqlite") as store:  # consistent: opens, and is not held
        assert store.holder() is None
        assert store.counts() == {"calibration": stored}
