"""Checking where a command will write, before it does any work.

A command that computes for minutes and then cannot write its result has wasted them, so
every output path is checked first: a file must not be a directory and must be creatable (its
nearest existing folder writable), a result directory must not be a file. An existing file is
overwritten, as by any command-line tool; result directories are guarded by their store (see
:mod:`cct_drake.workflows.store`).
"""

from __future__ import annotations

import os
from pathlib import Path


class OutputError(ValueError):
    """An output path that cannot be written; the message is one line naming the option."""


def _nearest_existing(path: Path) -> Path:
    for parent in path.absolute().parents:
        if parent.exists():
            return parent
    return Path("/")


def _check_creatable(path: Path, option: str) -> None:
    folder = _nearest_existing(path)
    if not folder.is_dir():
        raise OutputError(f"{option} {path}: {folder} is a file, not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"{option} {path}: the folder {folder} is not writable")


def check_output_file(path: Path | None, option: str, example: str = "out.json") -> None:
    """Refuse an output file ``path`` that cannot be written (``None``: no output asked)."""
    if path is None:
        return
    if path.is_dir():
        raise OutputError(f"{option} {path} is a directory; name a file in it, e.g. "
                          f"{path / example}")
    if path.exists():
        if not os.access(path, os.W_OK):
            raise OutputError(f"{option} {path}: the file is not writable")
        return
    _check_creatable(path, option)


def check_output_dir(path: Path, option: str = "--out") -> None:
    """Refuse a result directory ``path`` that is a file or cannot be created."""
    if path.exists():
        if not path.is_dir():
            raise OutputError(f"{option} {path} is a file, not a result directory")
        if not os.access(path, os.W_OK | os.X_OK):
            raise OutputError(f"{option} {path}: the directory is not writable")
        return
    _check_creatable(path, option)
