"""``cct-drake configs``: where the shipped configs are, and how the command lists them.

A checkout (and an editable install, which runs from one) has them in
``experiments/configs``; a non-editable install (``pip install .``) puts a copy under the
environment's prefix (``data-files`` in ``pyproject.toml``). A config is listed as a path a
command takes from the working directory, with the first line of its comment, without the
project's tracker numbers.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path
from typing import Annotated

import typer

from cct_drake.cli.errors import UsageError, reports_bad_input

CHECKOUT_CONFIGS = Path(__file__).resolve().parents[2] / "experiments" / "configs"
"""The configs of a source checkout (an editable install runs from one)."""


def installed_configs() -> Path:
    """Where a non-editable install puts the shipped configs (``data-files`` of
    ``pyproject.toml``, under the environment's prefix)."""
    return Path(sys.prefix) / "share" / "cct_drake" / "configs"


def shipped_configs() -> Path:
    """The folder of the shipped configs: the checkout's ``experiments/configs``, else the
    installed copy; one line saying how to get them when neither exists."""
    for folder in (CHECKOUT_CONFIGS, installed_configs()):
        if folder.is_dir():
            return folder
    raise UsageError(f"the shipped configs are not installed (neither {CHECKOUT_CONFIGS} nor "
                     f"{installed_configs()} exists): name a folder of configs, or install "
                     "from a clone with pip install -e .")


def shown_path(path: Path) -> str:
    """``path`` as a command can be given it from here: relative to the working directory
    when it lies below it, else absolute."""
    path = Path(os.path.abspath(path))
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


TRACKER_REFERENCE = re.compile(r"\s*\((?:issue|#)\s*\d+\)|\s+(?:of|in|from) issue \d+")
"""A mention of the project's issue tracker in a config's comment: "(issue 3)", "of issue 7"."""


def describe(path: Path) -> str:
    """The first comment line of a config, without tracker numbers, marked as continued when
    its sentence is."""
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            text = TRACKER_REFERENCE.sub("", line.lstrip("#").strip())
            return text if text.endswith((".", ")")) else f"{text.rstrip(',;:')} …"
        if line.strip():
            break
    return "(no description)"


@reports_bad_input
def configs(
    folder: Annotated[
        Path | None, typer.Argument(help="Folder of YAML configs.",
                                    show_default="the shipped configs")
    ] = None,
):
    """List the configs in FOLDER, each as a path a command takes (relative to the working
    directory when below it), with its one-line description (the first comment line)."""
    folder = folder or shipped_configs()
    paths = sorted(folder.glob("*.yaml"))
    if not paths:
        raise UsageError(f"{folder}: no .yaml configs there")
    shown = [shown_path(path) for path in paths]
    width = max(map(len, shown))
    for text, path in zip(shown, paths, strict=True):
        typer.echo(f"{text:<{width}}  {describe(path)}")
