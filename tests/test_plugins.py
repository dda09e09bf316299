"""Plug-ins are found: the installed example plug-in (tests/plugin_pkg) through its entry
points, a module that is not installed through ``cct-drake --plugin``, each usable from a
config and the command line; a plug-in that cannot be imported is one line."""

import json
import subprocess
import sys
from importlib.metadata import EntryPoint
from pathlib import Path

import pandas as pd
import pytest
from installed_plugin import integrator  # noqa: F401 (fails with the install command)
from typer.testing import CliRunner

from cct_drake import plugins
from cct_drake.cli import app
from cct_drake.registry import Registry

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
CCT_DRAKE = str(Path(sys.executable).with_name("cct-drake"))
PLUGIN_MODULES = ["cct_drake_example_plugin.integrator", "cct_drake_example_plugin.straight_line",
                  "cct_drake_example_plugin.taxicab"]

CONFIG = """
seed: 3
system: {name: single-integrator, dt: 0.1, max_speed: 2.0, gains: [0.9, 0.8]}
problems: {n_obstacles: 0, goal_radius: 4.0, horizon: 400}
planner: {name: straight-line, speed_fraction: 0.5}
calibration: {n_problems: 20, plans_per_problem: 1, score: test-taxicab}
evaluation: {n_problems: 4, alphas: [0.2], baseline: false}
"""

WHAT_IS_IMPORTED = f"""
import json, sys
from cct_drake.config import load_config
plugins = {PLUGIN_MODULES!r}
load_config({str(ROOT / "experiments" / "configs" / "dubins.yaml")!r})
before = [m for m in plugins if m in sys.modules]
config = load_config(sys.argv[1])
after = [m for m in plugins if m in sys.modules]
print(json.dumps({{"before": before, "after": after, "score": config.calibration.score[0].name}}))
"""


def _cct_drake(*args, cwd=ROOT):
    """``cct-drake ARGS`` in a new process (which finds the plug-in only by its entry points)."""
    return subprocess.run([CCT_DRAKE, *map(str, args)], cwd=cwd, capture_output=True, text=True)


@pytest.fixture
def config_path(tmp_path):
    path = tmp_path / "integrator.yaml"
    path.write_text(CONFIG)
    return path


def test_the_entry_points_are_imported_for_a_kind_the_builtins_lack(config_path):
    """A config of built-in kinds imports no plug-in; one naming the plug-in's kinds imports
    every entry point of the group, in a process that never imports the plug-in itself."""
    run = subprocess.run([sys.executable, "-c", WHAT_IS_IMPORTED, str(config_path)],
                         capture_output=True, text=True, check=True)
    seen = json.loads(run.stdout)
    assert seen == {"before": [], "after": PLUGIN_MODULES, "score": "test-taxicab"}


@pytest.mark.slow
def test_solve_and_experiment_run_the_plugins_kinds_from_the_command_line(config_path,
                                                                          tmp_path):
    report = tmp_path / "solve.json"
    run = _cct_drake("solve", config_path, "--problem", 3, "--alpha", 0.2, "--json", report,
                     "--quiet")
    assert run.returncode == 0, run.stderr
    solved = json.loads(report.read_text())
    assert solved["planner"] == "straight-line" and solved["system"] == "single-integrator"
    assert solved["found"] and solved["certified"]

    out = tmp_path / "run"
    run = _cct_drake("experiment", config_path, "--out", out, "--quiet", "--workers", 1)
    assert run.returncode == 0, run.stderr
    summary = pd.read_csv(out / "summary.csv")
    assert sorted(summary["true_system"]) == ["gain=0.8", "gain=0.9"]
    assert (summary["n_problems"] == 4).all()
    # the calibration file of the plug-in's score and system reads back in a new process
    stored = out / "calibration_gain=0.8.json"
    assert json.loads(stored.read_text())["calibrations"][0]["score"]["name"] == "test-taxicab"
    run = _cct_drake("solve", config_path, "--problem", 3, "--alpha", 0.2, "--calibration",
                     stored, "--json", tmp_path / "solve_stored.json", "--quiet")
    assert run.returncode == 0, run.stderr
    assert "(gain=0.8)" in run.stdout


@pytest.mark.slow
def test_the_plugin_option_imports_a_module_that_is_not_installed(config_path, tmp_path):
    slow = config_path.with_name("slow.yaml")
    slow.write_text(CONFIG.replace("name: straight-line, speed_fraction: 0.5",
                                   "name: slow-line"))
    report = tmp_path / "solve.json"
    args = ("solve", slow, "--problem", 3, "--alpha", 0.2, "--json", report, "--quiet")
    unknown = _cct_drake(*args)
    assert unknown.returncode == 2
    assert "unknown planner 'slow-line'" in unknown.stderr
    run = _cct_drake("--plugin", "tests/local_plugin.py", *args)
    assert run.returncode == 0, run.stderr
    assert json.loads(report.read_text())["planner"] == "slow-line"


@pytest.mark.parametrize("module, reason", [
    ("no_such_plugin", "no_such_plugin: cannot be imported: No module named 'no_such_plugin'"),
    ("tests/no_such_plugin.py", "tests/no_such_plugin.py: no such file"),
    ("tests/data/json.py", "a module named 'json' is imported already"),
])
def test_a_plugin_that_cannot_be_imported_is_one_line(module, reason, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tests" / "data").mkdir(parents=True)
    (tmp_path / "tests" / "data" / "json.py").write_text("raise AssertionError('imported')\n")
    result = CliRunner().invoke(app, ["--plugin", module, "configs"])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and reason in lines[0] and "--plugin" in lines[0]


def test_a_broken_entry_point_is_one_error_naming_it(monkeypatch):
    broken = EntryPoint("broken", "no_such_plugin_module", plugins.ENTRY_POINT_GROUP)
    monkeypatch.setattr(plugins, "entry_points", lambda group: [broken])
    monkeypatch.setattr(plugins, "_installed_loaded", False)
    registry = Registry("planner")
    with pytest.raises(plugins.PluginError, match=r"^plug-in 'broken' \(no_such_plugin_module, "
                       r"entry point of an installed package\) cannot be imported: No module "
                       r"named 'no_such_plugin_module'$"):
        registry.get("anything")
    assert registry.names() == []  # the group is imported once per process


def test_a_builtin_look_up_imports_no_plugin(monkeypatch):
    calls = []
    monkeypatch.setattr(plugins, "load_installed", lambda: calls.append(1))
    registry = Registry("planner")
    registry.register(type("K", (), {"name": "here"})())
    assert "here" in registry and registry.get("here").name == "here" and calls == []
    assert "elsewhere" not in registry and calls == [1]
