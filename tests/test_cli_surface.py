"""What a new user sees first: --version, the list of configs, and help that reads cleanly."""

import re
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

import cct_drake
from cct_drake.cli import app
from cct_drake.cli.checks import PLANNER_NAMES
from cct_drake.cli.configs import TRACKER_REFERENCE
from cct_drake.cli.solve import BETA_DEFAULT

CONFIGS = Path(__file__).resolve().parents[1] / "experiments" / "configs"
COMMANDS = ["calibrate", "solve", "experiment", "compare", "reproduce", "train-nominal",
            "configs"]


def _run(*args, width: int = 500):
    result = CliRunner().invoke(app, list(args), env={"COLUMNS": str(width)},
                                prog_name="cct-drake")
    assert result.exit_code == 0, result.output
    return result.stdout


def test_version():
    assert _run("--version").strip() == f"cct-drake {cct_drake.__version__}"


def test_configs_lists_every_shipped_config_with_its_first_comment_line():
    lines = _run("configs").strip().splitlines()
    shipped = sorted(CONFIGS.glob("*.yaml"))
    assert [Path(line.split()[0]).name for line in lines] == [p.name for p in shipped]
    for line, path in zip(lines, shipped, strict=True):
        first = path.read_text().splitlines()[0].lstrip("#").strip().rstrip(",;:")
        first = TRACKER_REFERENCE.sub("", first)
        assert first in line, (line, first)


@pytest.mark.parametrize("where", ["checkout", "elsewhere"])
def test_configs_prints_paths_a_command_can_use_and_no_tracker_numbers(tmp_path, monkeypatch,
                                                                       where):
    monkeypatch.chdir(CONFIGS.parents[1] if where == "checkout" else tmp_path)
    lines = _run("configs").strip().splitlines()
    paths = [Path(line.split()[0]) for line in lines]
    assert all(p.is_file() and p.suffix == ".yaml" for p in paths)  # usable from here as is
    if where == "checkout":
        assert paths[0].parts[:2] == ("experiments", "configs")
    else:
        assert all(p.is_absolute() for p in paths)
    assert not re.search(r"issue \d|#\d", "\n".join(lines)), lines
    assert any("compare_ompl.yaml" in line and "OMPL's control planners beside ours: rrt" in line
               for line in lines)


def test_without_the_shipped_configs_configs_and_reproduce_say_how_to_get_them(tmp_path,
                                                                               monkeypatch):
    import cct_drake.cli.configs as checks

    monkeypatch.setattr(checks, "CHECKOUT_CONFIGS", tmp_path / "no-checkout")
    monkeypatch.setattr(checks, "installed_configs", lambda: tmp_path / "not-installed")
    for args in (["configs"], ["reproduce", "--out", str(tmp_path / "run")]):
        result = CliRunner().invoke(app, args)
        assert result.exit_code == 2, result.output
        assert result.stderr.strip() == (
            f"error: the shipped configs are not installed (neither {tmp_path / 'no-checkout'} "
            f"nor {tmp_path / 'not-installed'} exists): name a folder of configs, or install "
            "from a clone with pip install -e .")
    assert not (tmp_path / "run").exists()


def test_an_installed_copy_of_the_configs_is_found_when_there_is_no_checkout(tmp_path,
                                                                             monkeypatch):
    import cct_drake.cli.configs as checks

    installed = tmp_path / "share" / "cct_drake" / "configs"
    installed.mkdir(parents=True)
    (installed / "dubins.yaml").write_text("# The paper's Dubins setting.\n")
    monkeypatch.setattr(checks, "CHECKOUT_CONFIGS", tmp_path / "no-checkout")
    monkeypatch.setattr(checks.sys, "prefix", str(tmp_path))
    assert checks.shipped_configs() == installed
    assert _run("configs").split() == [str(installed / "dubins.yaml"), "The", "paper's",
                                       "Dubins", "setting."]


def test_the_package_ships_its_configs_as_data_files():
    """pyproject.toml installs experiments/configs/*.yaml where installed_configs looks."""
    import tomllib

    from cct_drake.cli.configs import installed_configs

    project = tomllib.loads((CONFIGS.parents[1] / "pyproject.toml").read_text())
    data = project["tool"]["setuptools"]["data-files"]
    relative = installed_configs().relative_to(sys.prefix)
    assert data == {str(relative): ["experiments/configs/*.yaml"]}


def test_configs_of_an_empty_folder_is_an_error(tmp_path):
    result = CliRunner().invoke(app, ["configs", str(tmp_path)])
    assert result.exit_code == 2
    assert "no .yaml configs" in result.stderr


@pytest.mark.parametrize("command", COMMANDS)
def test_help_renders_cleanly(command):
    text = _run(command, "--help")
    assert "{" not in text and "``" not in text, text  # no {config_path}, no raw RST
    assert "[default: /" not in text  # no absolute path to truncate
    callbacks = {c.name or c.callback.__name__: c.callback for c in app.registered_commands}
    doc = callbacks[command].__doc__
    for paragraph in doc.strip().split("\n\n"):
        sentence = " ".join(paragraph.split())
        # On a wide terminal every paragraph is one line: no break inside a sentence.
        assert sentence in re.sub(r"[ \t]+", " ", text), sentence


def test_required_arguments_are_named_as_in_the_help():
    assert "Usage: cct-drake calibrate [OPTIONS] CONFIG" in _run("calibrate", "--help")
    assert "Usage: cct-drake solve [OPTIONS] CONFIG" in _run("solve", "--help")


def test_solve_names_the_problem_index_problem_and_keeps_seed_as_its_alias():
    text = re.sub(r"\s+", " ", _run("solve", "--help"))
    assert "--problem" in text and "--seed" in text
    assert "--seed is its former name, kept as an alias" in text


@pytest.mark.parametrize("command", COMMANDS)
def test_h_is_help_and_no_flag_shows_a_type(command):
    text = _run(command, "-h")
    assert text == _run(command, "--help")
    assert "<bool>" not in text
    assert re.search(r"--help\s+-h\s+Show this message", text)


def test_the_top_level_help_takes_h_and_shows_no_bool():
    text = _run("-h")
    assert "Usage: cct-drake" in text and "<bool>" not in text and "--version" in text


@pytest.mark.parametrize("command", ["calibrate", "solve", "export-plans"])
def test_planner_help_names_every_registered_planner_with_the_ompl_ones(command):
    from cct_drake.registry import PLANNERS

    text = " ".join(_run(command, "--help").split())
    assert f"The planner: {PLANNER_NAMES};" in text
    named = re.findall(r"[a-z+-]+", PLANNER_NAMES.split(" (")[0].replace(" or ", ", "))
    builtin = [name for name in PLANNERS.names()  # an installed plug-in's planners are not listed
               if PLANNERS.get(name).config.__module__.startswith("cct_drake.")]
    assert sorted(named) == sorted(builtin)
    assert {"ompl-rrt", "ompl-kpiece", "ompl-est"} <= set(named)


def test_beta_default_is_described_the_same_in_the_help_and_the_cli_docs():
    help_text = " ".join(_run("solve", "--help").split())
    docs = " ".join((CONFIGS.parents[1] / "docs" / "cli.md").read_text().split())
    assert f"(default: {BETA_DEFAULT})" in help_text
    assert f"(default: {BETA_DEFAULT})" in docs


def test_torch_is_an_extra_that_only_training_needs():
    import tomllib

    project = tomllib.loads((CONFIGS.parents[1] / "pyproject.toml").read_text())["project"]
    assert not any(dep.startswith("torch") for dep in project["dependencies"])
    assert "torch>=2.13" in project["optional-dependencies"]["train"]
    assert "torch>=2.13" in project["optional-dependencies"]["dev"]  # the training tests


def test_the_learned_quadrotor_model_plans_without_torch(monkeypatch):
    import numpy as np

    from cct_drake.config import load_config
    from cct_drake.workflows import build

    monkeypatch.setitem(sys.modules, "torch", None)  # as if it were not installed
    config = load_config(CONFIGS / "quadrotor_quick.yaml")
    nominal = build.nominal_model(config.system)
    problem = build.sample_problem(config, "test", 0)
    controls = np.full((20, nominal.control_dim), 0.5)
    start = nominal.initial_state(problem.start, np.random.default_rng(0))
    states = nominal.rollout(start, controls)
    assert states.shape == (21, nominal.state_dim) and np.isfinite(states).all()


def test_train_nominal_without_torch_is_one_line_with_the_install_command(tmp_path,
                                                                          monkeypatch):
    monkeypatch.setitem(sys.modules, "torch", None)
    out = tmp_path / "model.pt"
    config = CONFIGS / "train_quadrotor_nominal.yaml"
    result = CliRunner().invoke(app, ["train-nominal", str(config), "--out", str(out),
                                      "--quiet"])
    assert result.exit_code == 2, result.output
    assert result.stderr.strip() == (
        "error: train-nominal needs torch, which is not installed (planning and certifying do "
        "not): pip install \"cct_drake[train]\" --extra-index-url "
        "https://download.pytorch.org/whl/cpu (from a checkout: pip install -e \".[train]\" "
        "with the same index)")
    assert not out.exists()
