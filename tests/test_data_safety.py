"""Nothing a user gives is lost, and every failure is one true line (issue 22, "Data loss and
wrong advice"): each test below failed on the code before the fix."""

import errno
import json
import os
import re
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from cli_helpers import CONFIGS, QUICK, TINY, config_file, fails
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.config import load_config
from cct_drake.conformal.quantile import conformal_rank, min_calibration_size
from cct_drake.workflows import build
from cct_drake.workflows.batch.store import NotAStore, Phase, ResultStore

CALIBRATION = CONFIGS.parent / "calibrations" / "dubins_beta=0.1.json"


# ----------------------------------------------------------------- A5: --alpha 1e-30


def _by_search(alpha, delta=None):
    n = 0
    while conformal_rank(n, alpha, delta) > n:
        n += 1
    return n


# delta = 0.01 searches up to n = 4603 (alpha = 0.001), each step a bisection of Beta CDFs:
# about 7 s of CPU, so CI runs it (slow) and the fast tier checks the PAC branch at 0.5, 0.1.
@pytest.mark.parametrize("delta", [None, 0.5, 0.1, pytest.param(0.01, marks=pytest.mark.slow)])
def test_min_calibration_size_in_closed_form_agrees_with_the_rank(delta):
    for alpha in [*(i / 200 for i in range(1, 200)), 1 / 3, 1 / 7, 0.001]:
        assert min_calibration_size(alpha, delta) == _by_search(alpha, delta), alpha


def test_a_tiny_alpha_answers_at_once():
    start = time.perf_counter()
    n = min_calibration_size(1e-30)
    assert time.perf_counter() - start < 0.1
    assert 0.99e30 < n < 1.01e30
    assert min_calibration_size(1e-30, 0.1) > n


def test_solve_at_a_tiny_alpha_is_one_line_in_under_a_second(tmp_path):
    config = config_file(tmp_path, TINY)
    start = time.perf_counter()
    line = fails(["solve", config, "--problem", "0", "--alpha", "1e-30", "--quiet"])
    assert time.perf_counter() - start < 1.0
    assert "--alpha 1e-30: q would be infinite" in line
    assert "(calibration.n_problems); choose --alpha of at least 0.2" in line


# ----------------------------------------------------------------- A6: n_problems: 1e12


@pytest.mark.parametrize("section", ["calibration", "evaluation"])
def test_a_huge_problem_count_is_refused_at_load_with_the_bound(tmp_path, section):
    config = config_file(tmp_path, {section: {"n_problems": 10**12}})
    start = time.perf_counter()
    line = fails(["calibrate", config, "--out", tmp_path / "cal.json", "--quiet"])
    assert time.perf_counter() - start < 5
    assert f"{section}.n_problems: Input should be less than or equal to 100000" in line
    assert not (tmp_path / "cal.json").exists()


# ----------------------------------------------------------------- A3: a full disk


def _store_tasks(path: Path) -> int:
    """How many tasks the store holds (it opens: it is not damaged)."""
    with ResultStore(path) as store:
        return sum(store.counts().values())


def test_a_full_disk_during_a_run_keeps_the_store_and_says_to_resume(tmp_path, monkeypatch):
    """SQLite's own "database or disk is full", made real by capping the store's pages once
    two tasks are stored."""
    config = config_file(tmp_path, TINY)
    out = tmp_path / "run"
    put, stored = Phase.put, []

    def filling(self, item, result):
        put(self, item, result)
        stored.append(item)
        if len(stored) == 2:
            conn = self.store._conn
            (pages,) = conn.execute("PRAGMA page_count").fetchone()
            conn.execute(f"PRAGMA max_page_count = {pages}")

    monkeypatch.setattr(Phase, "put", filling)
    line = fails(["experiment", config, "--out", out, "--quiet", "--workers", "1"])
    store = out / "store.sqlite"
    assert re.fullmatch(rf"error: no space left on /\S* \({re.escape(str(store))}\): free "
                        r"space, then rerun with --resume", line), line
    assert "delete" not in line and "damaged" not in line
    stored = _store_tasks(store)
    assert stored >= 2  # the tasks committed before the disk filled are kept
    monkeypatch.undo()  # space freed: the advice works, and the run ends as a fresh one would
    result = CliRunner().invoke(app, ["experiment", str(config), "--out", str(out), "--quiet",
                                      "--workers", "1", "--resume"])
    assert result.exit_code == 0, result.output
    assert f"resuming {out}: {stored} calibration" in result.stderr
    fresh = tmp_path / "fresh"
    assert CliRunner().invoke(app, ["experiment", str(config), "--out", str(fresh), "--quiet",
                                    "--workers", "1"]).exit_code == 0
    assert (out / "summary.csv").read_text() == (fresh / "summary.csv").read_text()


def test_a_full_disk_while_writing_a_table_names_the_file(tmp_path, monkeypatch):
    from cct_drake.workflows.batch.run_directory import RunDirectory

    def full(self, frame, name):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self.path / name))

    monkeypatch.setattr(RunDirectory, "write_table", full)
    out = tmp_path / "run"
    line = fails(["experiment", config_file(tmp_path, TINY), "--out", out, "--quiet",
                  "--workers", "1"], after_warnings=True)
    assert f"({out / 'results.csv'}): free space, then rerun with --resume" in line
    assert _store_tasks(out / "store.sqlite") > 0


def test_no_message_of_the_package_says_to_delete_a_store_that_is_not_damaged():
    from cct_drake.cli.errors import _message

    full = sqlite3.OperationalError("database or disk is full")
    full.sqlite_errorcode = sqlite3.SQLITE_FULL
    locked = sqlite3.OperationalError("database is locked")
    locked.sqlite_errorcode = sqlite3.SQLITE_BUSY
    assert _message(full, "compare").endswith("free space, then rerun with --resume")
    assert "delete" not in _message(locked, "experiment")
    corrupt = sqlite3.DatabaseError("database disk image is malformed")
    corrupt.sqlite_errorcode = sqlite3.SQLITE_CORRUPT
    assert "damaged" in _message(corrupt, "experiment")


@pytest.fixture
def locked_store(tmp_path, monkeypatch):
    """A store that another connection holds with ``BEGIN EXCLUSIVE``, opened with a short
    busy timeout so that the test does not wait the default 30 s."""
    from cct_drake.workflows.batch import store as store_module

    monkeypatch.setattr(store_module, "BUSY_TIMEOUT", 0.05)
    path = tmp_path / "store.sqlite"
    with ResultStore(path) as opened:
        opened.phase("calibration", "k").put(0, {"scores": [1.0]})
    holder = sqlite3.connect(path, isolation_level=None)
    holder.execute("BEGIN EXCLUSIVE")
    yield path
    holder.rollback()
    holder.close()


def test_a_locked_store_is_in_use_not_damaged(locked_store):
    from cct_drake.workflows.batch.store import StoreBusy, is_damage, is_locked

    with pytest.raises(StoreBusy) as err:
        ResultStore(locked_store)
    assert str(err.value) == (f"{locked_store} is in use by another run (database is locked): "
                              "wait for it or give another store")
    locked = sqlite3.OperationalError("database is locked")
    locked.sqlite_errorcode = sqlite3.SQLITE_BUSY
    corrupt = sqlite3.DatabaseError("database disk image is malformed")
    corrupt.sqlite_errorcode = sqlite3.SQLITE_CORRUPT
    assert is_locked(locked) and not is_damage(locked)
    assert is_damage(corrupt) and not is_locked(corrupt)


def test_calibrate_with_a_locked_store_says_it_is_in_use(tmp_path, locked_store):
    before = locked_store.read_bytes()
    line = fails(["calibrate", config_file(tmp_path, TINY), "--out", tmp_path / "cal.json",
                  "--store", locked_store, "--quiet"])
    assert line == (f"error: --store: {locked_store} is in use by another run (database is "
                    "locked): wait for it or give another store")
    assert "delete" not in line
    assert locked_store.read_bytes() == before


# ----------------------------------------------------------------- A4: the wrong file


def _fingerprint(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.parametrize("option, source, looks", [
    ("--cache", CALIBRATION, "a calibration file"),
    ("--store", QUICK, "a YAML config"),
    ("--cache", QUICK, "a YAML config"),
    ("--store", CALIBRATION, "a calibration file"),
])
def test_a_file_that_is_not_a_store_is_named_so_and_left_alone(tmp_path, option, source,
                                                              looks):
    mine = tmp_path / "mine"
    mine.mkdir()
    path = mine / source.name
    shutil.copy(source, path)
    before = _fingerprint(mine)
    config = config_file(tmp_path, TINY)
    if option == "--cache":
        args = ["experiment", config, "--out", tmp_path / "run", "--cache", path]
    else:
        args = ["calibrate", config, "--out", tmp_path / "cal.json", "--store", path]
    line = fails([*args, "--quiet"])
    assert line == (f"error: {option}: {path} is not a result store (it looks like {looks}): "
                    "is this the right path?")
    assert _fingerprint(mine) == before  # no byte changed, no -wal, -shm or .lock beside it
    assert not (tmp_path / "run").exists() and not (tmp_path / "cal.json").exists()


def test_another_programs_sqlite_database_is_not_a_store_and_is_left_alone(tmp_path):
    path = tmp_path / "notes.sqlite"
    with sqlite3.connect(path) as conn:
        conn.execute("CREATE TABLE notes (text TEXT)")
    conn.close()
    before = path.read_bytes()
    with pytest.raises(NotAStore, match="another program's SQLite database"):
        ResultStore(path)
    assert path.read_bytes() == before


# ----------------------------------------------------------------- A8: SIGTERM


def _live_tasks(path: Path) -> int:
    """Tasks in the store of a running command (read-only; 0 while it is being created)."""
    try:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=1) as conn:
            return conn.execute("SELECT COUNT(*) FROM tasks").fetchone()[0]
    except sqlite3.Error:
        return 0


@pytest.mark.slow
def test_sigterm_is_the_ctrl_c_line_with_exit_143_and_keeps_the_store(tmp_path):
    config = config_file(tmp_path, {"calibration": {"n_problems": 400, "plans_per_problem": 2},
                              "evaluation": {"n_problems": 4, "alphas": [0.5]}})
    # The RRT compiled into the on-disk cache first: a process that compiles it prints a
    # "compiling the RRT" notice, which is not the line under test.
    loaded = load_config(config)
    build.make_planner(loaded.planner, build.nominal_model(loaded.system)).warm_up()
    out = tmp_path / "run"
    run = subprocess.Popen([sys.executable, "-m", "cct_drake.cli", "experiment", str(config),
                            "--out", str(out), "--quiet", "--workers", "2"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while _live_tasks(out / "store.sqlite") < 3 and time.monotonic() < deadline:
        time.sleep(0.2)
    run.send_signal(signal.SIGTERM)  # to the command only, as kill PID or a scheduler does
    _, err = run.communicate(timeout=120)
    assert run.returncode == 143, err
    assert re.fullmatch(r"interrupted; (\d+) tasks stored in .*store\.sqlite, rerun with "
                        r"--resume\n", err), err
    stored = int(re.search(r"(\d+) tasks", err).group(1))
    assert stored == _store_tasks(out / "store.sqlite") >= 3  # it opens: consistent
    with ResultStore(out / "store.sqlite") as store:
        assert store.holder() is None  # released: --resume can take it


# ----------------------------------------------------------------- A1: outputs that are inputs


def _mine(tmp_path: Path) -> dict:
    """A config, a calibration file and a store of the user's, in their own folder."""
    mine = tmp_path / "mine"
    mine.mkdir()
    config = config_file(mine, TINY, "c.yaml")
    calibration = mine / "cal.json"
    shutil.copy(CALIBRATION, calibration)
    store = mine / "store.sqlite"
    with ResultStore(store) as opened:
        opened.phase("calibration", "k").put(0, {"scores": [1.0]})
    train = mine / "train.yaml"
    shutil.copy(CONFIGS / "train_quadrotor_nominal.yaml", train)
    return {"mine": mine, "config": config, "cal": calibration, "store": store, "train": train}


SOLVE = ["solve", "{config}", "--problem", "0", "--alpha", "0.5", "--quiet"]


@pytest.mark.parametrize("args, output, role", [
    (["calibrate", "{config}", "--out", "{config}"], "--out {config}", "the config (CONFIG)"),
    (["calibrate", "{config}", "--out", "{store}", "--store", "{store}"], "--out {store}",
     "--store"),
    ([*SOLVE, "--json", "{config}"], "--json {config}", "the config (CONFIG)"),
    ([*SOLVE, "--calibration", "{cal}", "--json", "{cal}"], "--json {cal}", "--calibration"),
    ([*SOLVE, "--plot", "{config}"], "--plot {config}", "the config (CONFIG)"),
    ([*SOLVE, "--animate", "{cal}", "--calibration", "{cal}"], "--animate {cal}",
     "--calibration"),
    ([*SOLVE, "--json", "{mine}/r.json", "--plot", "{mine}/r.json"], "--plot {mine}/r.json",
     "--json"),
    (["train-nominal", "{train}", "--out", "{train}"], "--out {train}",
     "the config (CONFIG)"),
    (["calibrate", "{config}", "--plans", "{mine}", "--executions", "{mine}/r.json", "--out",
      "{mine}/r.json"], "--out {mine}/r.json", "--executions"),
    (["certify", "{config}", "--calibration", "{cal}", "--plan", "{mine}/r.json", "--alpha",
      "0.5", "--json", "{mine}/r.json"], "--json {mine}/r.json", "--plan"),
    (["certify", "{config}", "--calibration", "{cal}", "--plan", "{mine}/r.json", "--alpha",
      "0.5", "--json", "{cal}"], "--json {cal}", "--calibration"),
])
def test_an_output_that_is_an_input_is_refused_naming_both_roles(tmp_path, args, output, role):
    paths = _mine(tmp_path)
    (paths["mine"] / "r.json").write_text("{}")  # a file of the user's, for the last case
    before = _fingerprint(paths["mine"])
    start = time.perf_counter()
    line = fails([a.format(**paths) for a in args])
    assert time.perf_counter() - start < 5, "refused before any work"
    assert line == (f"error: {output.format(**paths)} is also {role}: writing it would "
                    "overwrite that input; name another file")
    assert _fingerprint(paths["mine"]) == before


@pytest.mark.parametrize("name", ["plans.jsonl", "manifest.json", "plans.npz"])
def test_calibrate_out_onto_a_file_of_its_plan_export_is_refused(tmp_path, name):
    paths = _mine(tmp_path)
    export = paths["mine"] / "export"
    export.mkdir()
    for exported in ("plans.jsonl", "manifest.json", "plans.npz"):
        (export / exported).write_text(f"the user's {exported}")
    (paths["mine"] / "r.jsonl").write_text("")
    before = _fingerprint(export)
    line = fails(["calibrate", paths["config"], "--plans", export, "--executions",
                  paths["mine"] / "r.jsonl", "--out", export / name])
    assert line == (f"error: --out {export / name} is also --plans ({name}): writing it would "
                    "overwrite that input; name another file")
    assert _fingerprint(export) == before


def test_export_plans_into_the_folder_of_its_config_under_an_export_name_is_refused(
        tmp_path):
    out = tmp_path / "export"
    out.mkdir()
    config = config_file(out, TINY, "manifest.json")
    before = _fingerprint(out)
    line = fails(["export-plans", config, "--out", out, "--quiet"])
    assert line == (f"error: --out {out} would overwrite the config (CONFIG) {config}: name "
                    "another result directory")
    assert _fingerprint(out) == before


def _map_config(folder: Path, map_name: str) -> Path:
    """A tiny config on the map ``folder / map_name`` (given relative to the config)."""
    config = config_file(folder, TINY, "map.yaml")
    data = yaml.safe_load(config.read_text())
    data["problems"] = {"map": map_name, "n_obstacles": 0, "goal_radius": 1.0,
                        "min_goal_distance": 3.0, "horizon": 200}
    config.write_text(yaml.safe_dump(data))
    return config


def _grid(folder: Path, image: str) -> None:
    """A map_server grid ``grid.yaml`` in ``folder``: 20 x 20 free cells of 1 in ``image``
    (a PNG or a binary PGM)."""
    if image.endswith(".png"):
        from PIL import Image

        Image.new("L", (20, 20), 254).save(folder / image)
    else:
        (folder / image).write_bytes(b"P5 20 20 255\n" + bytes([254]) * 400)
    (folder / "grid.yaml").write_text(yaml.safe_dump({
        "image": image, "resolution": 1.0, "origin": [0.0, 0.0, 0.0], "negate": 0,
        "occupied_thresh": 0.65, "free_thresh": 0.196}))


def _solve(config: Path) -> list[str]:
    return [a.format(config=config) for a in SOLVE]


@pytest.mark.parametrize("image", ["grid.png", "grid.pgm"])
def test_solve_plot_onto_an_occupancy_grids_image_or_yaml_is_refused(tmp_path, image):
    _grid(tmp_path, image)
    config = _map_config(tmp_path, "grid.yaml")
    before = _fingerprint(tmp_path)
    line = fails([*_solve(config), "--plot", tmp_path / image])
    assert line == (f"error: --plot {tmp_path / image} is also the map's image (the image of "
                    "problems.map): writing it would overwrite that input; name another file")
    line = fails([*_solve(config), "--plot", tmp_path / "grid.yaml"])
    assert line == (f"error: --plot {tmp_path / 'grid.yaml'} is also the map (problems.map): "
                    "writing it would overwrite that input; name another file")
    assert _fingerprint(tmp_path) == before


def test_solve_json_onto_a_wkt_map_and_experiment_out_onto_it_are_refused(tmp_path):
    (tmp_path / "room.wkt").write_text("workspace: POLYGON ((0 0, 20 0, 20 20, 0 20, 0 0))\n")
    config = _map_config(tmp_path, "room.wkt")
    before = _fingerprint(tmp_path)
    line = fails([*_solve(config), "--json", tmp_path / "room.wkt"])
    assert line == (f"error: --json {tmp_path / 'room.wkt'} is also the map (problems.map): "
                    "writing it would overwrite that input; name another file")
    line = fails(["experiment", config, "--out", tmp_path / "room.wkt", "--quiet"])
    assert line == (f"error: --out {tmp_path / 'room.wkt'} would overwrite the map "
                    f"(problems.map) {tmp_path / 'room.wkt'}: name another result directory")
    assert _fingerprint(tmp_path) == before


def test_an_output_that_is_an_input_under_another_spelling_is_refused(tmp_path, monkeypatch):
    paths = _mine(tmp_path)
    (paths["mine"] / "link.yaml").symlink_to(paths["config"])
    monkeypatch.chdir(paths["mine"])
    line = fails(["calibrate", "c.yaml", "--out", "./sub/../link.yaml"])
    assert "is also the config (CONFIG)" in line
    assert paths["config"].read_text() == config_file(tmp_path, TINY, "again.yaml").read_text()


@pytest.mark.parametrize("command, extra, role", [
    ("experiment", ["--cache", "{out}/store.sqlite"], "--cache"),
    ("experiment", [], "the config (CONFIG)"),
    ("compare", [], "the config (CONFIG)"),
])
def test_a_result_directory_that_would_overwrite_an_input_is_refused(tmp_path, command, extra,
                                                                     role):
    out = tmp_path / "run"
    out.mkdir()
    config = config_file(out, {**TINY, "planners": [{"name": "rrt"}]}, "config.yaml")
    if extra:
        shutil.copy(_mine(tmp_path)["store"], out / "store.sqlite")
        config = config_file(tmp_path, TINY)
    before = _fingerprint(out)
    line = fails([command, config, "--out", out, "--resume" if extra else "--quiet",
                  *[a.format(out=out) for a in extra]])
    target = out / ("store.sqlite" if extra else "config.yaml")
    assert line == (f"error: --out {out} would overwrite {role} {target}: name another result "
                    "directory")
    assert _fingerprint(out) == before


def test_reproduce_into_its_configs_folder_is_refused(tmp_path):
    configs = tmp_path / "configs"
    configs.mkdir()
    shutil.copy(QUICK, configs / "dubins.yaml")
    line = fails(["reproduce", "--configs", configs, "--out", configs])
    assert f"--out {configs} would overwrite --configs {configs}" in line


def test_resuming_from_the_runs_own_config_copy_is_allowed(tmp_path):
    """The run rewrites its config.yaml with the same resolved config: not an input lost."""
    out = tmp_path / "run"
    args = ["--out", str(out), "--quiet", "--workers", "1"]
    config = config_file(tmp_path, TINY)
    assert CliRunner().invoke(app, ["experiment", str(config), *args]).exit_code == 0
    copy = (out / "config.yaml").read_text()
    again = CliRunner().invoke(app, ["experiment", str(out / "config.yaml"), *args, "--resume"])
    assert again.exit_code == 0, again.output
    assert (out / "config.yaml").read_text() == copy


# ----------------------------------------------------------------- A2: a folder of the user's


@pytest.mark.parametrize("command", ["experiment", "compare", "reproduce"])
def test_a_directory_of_user_files_is_refused_unless_forced(tmp_path, command):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "summary.csv").write_text("my,own\n1,2\n")
    (out / "notes.txt").write_text("keep me")
    config = config_file(tmp_path, {**TINY, "planners": [{"name": "rrt"}]})
    args = (["reproduce", "--configs", tmp_path / "none"] if command == "reproduce"
            else [command, config])
    before = _fingerprint(out)
    if command == "reproduce":
        (tmp_path / "none").mkdir()
        shutil.copy(config, tmp_path / "none" / "dubins.yaml")
    line = fails([*args, "--out", out, "--quiet"])
    assert line == (f"error: --out {out} holds files that are not a run's (notes.txt, "
                    "summary.csv): name a new or empty directory, or pass --force to write "
                    "the run's files among them")
    assert _fingerprint(out) == before


def test_force_writes_a_run_among_the_users_files(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    result = CliRunner().invoke(app, ["experiment", str(config_file(tmp_path, TINY)), "--out",
                                      str(out), "--quiet", "--workers", "1", "--force"])
    assert result.exit_code == 0, result.output
    assert (out / "notes.txt").read_text() == "keep me"
    assert (out / "summary.csv").exists() and (out / "store.sqlite").exists()


def test_an_empty_directory_and_a_runs_own_are_accepted(tmp_path):
    from cct_drake.cli.checks import check_run_dir

    empty = tmp_path / "empty"
    empty.mkdir()
    check_run_dir(empty, {}, force=False)
    run = tmp_path / "run"
    run.mkdir()
    (run / "store.sqlite").write_bytes(b"")
    (run / "summary.csv").write_text("")
    check_run_dir(run, {}, force=False)
    case = tmp_path / "reproduction" / "dubins"
    case.mkdir(parents=True)
    (case / "store.sqlite").write_bytes(b"")
    (case.parent / "report.md").write_text("")
    check_run_dir(case.parent, {}, force=False, runs=("*/store.sqlite",))


# ----------------------------------------------------------------- A7: OMPL not installed


@pytest.mark.parametrize("command", ["solve", "compare", "calibrate", "experiment",
                                     "solve --planner"])
def test_an_ompl_planner_without_ompl_is_one_line_with_the_install_command(
        tmp_path, monkeypatch, command):
    monkeypatch.setitem(sys.modules, "ompl", None)  # as if it were not installed
    if command == "compare":
        changes = {"planners": [{"name": "rrt"}, {"name": "ompl-kpiece"}]}
    elif command == "solve --planner":
        changes = {"planners": [{"name": "ompl-est"}]}
    else:
        changes = {"planner": {"name": "ompl-rrt"}}
    config = config_file(tmp_path, {**TINY, **changes})
    out = tmp_path / ("cal.json" if command == "calibrate" else "run")
    args = {"solve": ["solve", config, "--problem", "0", "--alpha", "0.5"],
            "solve --planner": ["solve", config, "--problem", "0", "--alpha", "0.5",
                                "--planner", "ompl-est"]}.get(command,
                                                              [command, config, "--out", out])
    start = time.perf_counter()
    line = fails([*args, "--quiet"])
    assert time.perf_counter() - start < 5, "refused before any work"
    name = {"compare": "ompl-kpiece", "solve --planner": "ompl-est"}.get(command, "ompl-rrt")
    assert line == (f"error: planner {name} needs the optional 'ompl' package, which is not "
                    "installed: pip install \"cct_drake[ompl]\" (from a checkout: pip install "
                    "-e \".[ompl]\")")
    assert not out.exists()


# ----------------------------------------------------------------- A9: resume, another config


@pytest.mark.parametrize("change, difference", [
    ({"calibration": {"n_problems": 3}},
     "calibration.n_problems: 4 in the stored run, 3 now"),
    ({"evaluation": {"alphas": [0.5, 0.2]}},
     "evaluation.alphas: [0.5] in the stored run, [0.5, 0.2] now"),
    ({"seed": 7}, "seed: 0 in the stored run, 7 now"),
])
def test_resume_with_another_config_names_the_first_key_that_differs(tmp_path, change,
                                                                     difference):
    from cct_drake.config import load_config

    first = config_file(tmp_path, {**TINY, "seed": 0})
    out = tmp_path / "run"
    with ResultStore(out / "store.sqlite") as store:
        store.bind_run(load_config(first), "experiment")
    changed = yaml.safe_load(first.read_text())
    for section, values in change.items():
        if isinstance(values, dict):
            changed[section].update(values)
        else:
            changed[section] = values
    second = tmp_path / "second.yaml"
    second.write_text(yaml.safe_dump(changed))
    line = fails(["experiment", second, "--out", out, "--resume", "--quiet"])
    assert line == (f"error: --resume: {out / 'store.sqlite'} holds a run of another config: "
                    f"{difference}; resume with the original config and checkpoint, or use "
                    "a new --out")


def test_resume_with_the_same_config_of_another_version_says_so(tmp_path, monkeypatch):
    from cct_drake.config import load_config

    config = config_file(tmp_path, TINY)
    out = tmp_path / "run"
    with ResultStore(out / "store.sqlite") as store:
        store.bind_run(load_config(config), "experiment")
    monkeypatch.setattr("cct_drake.__version__", "0.0.0-other")
    line = fails(["experiment", config, "--out", out, "--resume", "--quiet"])
    assert "the same keys, but another nominal model checkpoint or package version" in line


# ----------------------------------------------------------------- A10: quadrotor --beta

QUADROTOR = CONFIGS / "quadrotor_quick.yaml"


def test_quadrotor_beta_says_its_true_systems_go_by_label_and_lists_them():
    start = time.perf_counter()
    line = fails(["solve", QUADROTOR, "--problem", "0", "--alpha", "0.5", "--beta", "0.1"])
    assert time.perf_counter() - start < 5
    assert line == ("error: --beta 0.1: the config's true systems have no beta; they are named "
                    "by label (quadrotor): choose one with --true-system LABEL")


def test_an_unknown_true_system_label_lists_the_known_ones():
    line = fails(["solve", QUADROTOR, "--problem", "0", "--alpha", "0.5", "--true-system",
                  "beta=0.1"])
    assert line == "error: --true-system: true system 'beta=0.1' is not one of ['quadrotor']"
    both = fails(["solve", QUICK, "--problem", "0", "--alpha", "0.5", "--true-system",
                  "beta=0.1", "--beta", "0.1"])
    assert "--beta and --true-system both choose the true system" in both


def test_a_dubins_beta_that_is_not_there_names_the_labels_too():
    line = fails(["solve", QUICK, "--problem", "0", "--alpha", "0.5", "--beta", "0.33"])
    assert line == ("error: --beta 0.33 is not one of the config's betas [0.05, 0.1, 0.15, "
                    "0.2] (true systems by label: beta=0.05, beta=0.1, beta=0.15, beta=0.2; "
                    "--true-system LABEL chooses any)")


def test_true_system_chooses_the_system_solve_executes(tmp_path):
    config = config_file(tmp_path, TINY)
    result = CliRunner().invoke(app, ["solve", str(config), "--problem", "0", "--alpha", "0.5",
                                      "--true-system", "beta=0.15", "--quiet", "--workers",
                                      "1", "--json", str(tmp_path / "s.json")])
    assert result.exit_code == 0, result.output
    assert "(beta=0.15), alpha=0.5" in result.stdout
    assert json.loads((tmp_path / "s.json").read_text())["beta"] == 0.15


def test_true_system_chooses_among_a_calibration_files_systems(tmp_path):
    from cct_drake.conformal import load_calibrations
    from cct_drake.workflows.solve import _chosen_system

    entries = load_calibrations(CALIBRATION)
    assert [c.label for c in _chosen_system(entries, None, entries[0].label)] == [
        entries[0].label]
    unknown = re.escape("--true-system quadrotor: the file holds beta=0.1")
    with pytest.raises(ValueError, match=unknown):
        _chosen_system(entries, None, "quadrotor")
    with pytest.raises(ValueError, match=re.escape("--beta 0.3 is not one of the file's betas")):
        _chosen_system(entries, 0.3, None)

