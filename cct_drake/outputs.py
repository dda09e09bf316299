"""Checking where a command will write, before it does any work.

A command that computes for minutes and then cannot write its result has wasted them, so
every output path is checked first: a file must not be a directory and must be creatable (its
nearest existing folder writable), a result directory must not be a file. An existing file is
overwritten, as by any command-line tool, except one of the command's own inputs (its config,
calibration, checkpoint, store or cache: ``inputs``), which is refused naming both roles of
the path. A result directory must not hold an input under a name the run writes
(:func:`check_output_dir`'s ``writes``), and must be new, empty or a run's own (its store,
``runs``) unless forced: a folder of the user's files is not silently written into. A run's
own directory is guarded by its store (:mod:`cct_drake.workflows.batch.store`).
"""

from __future__ import annotations

import fnmatch
import os
from collections.abc import Iterable, Mapping
from pathlib import Path

Inputs = Mapping[str, "Path | None"]
"""A command's input files by role (``"the config"``, ``"--calibration"``); None: not given."""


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


def _absolute(path) -> Path:
    """``path`` made absolute and normalised (no ``..``), without following links."""
    return Path(os.path.abspath(path))


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def _refuse_inputs(path: Path, option: str, inputs: Inputs) -> None:
    """Refuse an output file that is one of the command's ``inputs`` (the same file, also
    through a link or another spelling of the path)."""
    for role, given in inputs.items():
        if given is not None and (_same_file(_absolute(path), _absolute(given))
                                  or _absolute(path) == _absolute(given)):
            raise OutputError(f"{option} {path} is also {role}: writing it would overwrite "
                              "that input; name another file")


def check_output_file(path: Path | None, option: str, example: str = "out.json",
                      inputs: Inputs | None = None) -> None:
    """Refuse an output file ``path`` that cannot be written (``None``: no output asked), or
    that is one of ``inputs`` (role -> path: the files the command reads)."""
    if path is None:
        return
    _refuse_inputs(path, option, inputs or {})
    if path.is_dir():
        raise OutputError(f"{option} {path} is a directory; name a file in it, e.g. "
                          f"{path / example}")
    if path.exists():
        if not os.access(path, os.W_OK):
            raise OutputError(f"{option} {path}: the file is not writable")
        return
    _check_creatable(path, option)


def check_output_dir(path: Path, option: str = "--out", inputs: Inputs | None = None,
                     writes: Iterable[str] = (), runs: Iterable[str] = (),
                     force: bool = False) -> None:
    """Refuse a result directory ``path`` that is a file or cannot be created; that is, or
    holds as a file the run writes (a name matching a pattern of ``writes``, at any depth),
    one of ``inputs`` (role -> path); or that holds files but is not a run's own (none of the
    ``runs`` patterns, e.g. ``store.sqlite``, matches inside it) unless ``force``."""
    root, writes = _absolute(path), tuple(writes)
    for role, given in (inputs or {}).items():
        if given is None:
            continue
        given = _absolute(given)
        inside = given == root or root in given.parents
        if inside and (given == root or any(fnmatch.fnmatch(given.name, p) for p in writes)):
            raise OutputError(f"{option} {path} would overwrite {role} {given}: name another "
                              "result directory")
    if path.exists():
        if not path.is_dir():
            raise OutputError(f"{option} {path} is a file, not a result directory")
        if not os.access(path, os.W_OK | os.X_OK):
            raise OutputError(f"{option} {path}: the directory is not writable")
        _refuse_foreign(path, option, tuple(runs), force)
        return
    _check_creatable(path, option)


def _refuse_foreign(path: Path, option: str, runs: tuple[str, ...], force: bool) -> None:
    """Refuse a non-empty directory that holds no run (files of the user's), unless
    ``force``: the run would replace any of them that bear its file names."""
    entries = sorted(p.name for p in path.iterdir())
    if force or not entries or not runs or any(next(path.glob(p), None) for p in runs):
        return
    shown = ", ".join(entries[:3]) + (", ..." if len(entries) > 3 else "")
    raise OutputError(f"{option} {path} holds files that are not a run's ({shown}): name a "
                      "new or empty directory, or pass --force to write the run's files "
                      "among them")
