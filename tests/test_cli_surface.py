"""What a new user sees first: --version, the list of configs, and help that reads cleanly."""

import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

import cct_drake
from cct_drake.cli import app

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
    assert [line.split()[0] for line in lines] == [p.name for p in shipped]
    for line, path in zip(lines, shipped, strict=True):
        first = path.read_text().splitlines()[0].lstrip("#").strip().rstrip(",;:")
        assert first in line, (line, first)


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
