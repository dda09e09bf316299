"""How the command line fails: one line on stderr and an exit code, never a traceback.

Bad input (a config error, an unknown option value, an unreadable calibration, an output path
that cannot be written, a damaged store, a full disk) ends with ``error: ...`` and exit code 2;
an interruption with one line saying what the run kept and exit code 130 for Ctrl-C (SIGINT),
143 (128 + 15, what a shell reports) for SIGTERM (``kill PID``, a scheduler's stop), which
:func:`catch_sigterm` turns into the same interruption.
"""

from __future__ import annotations

import errno
import os
import signal
import sqlite3
import sys
from functools import wraps
from pathlib import Path

import typer
from typer.core import TyperCommand, TyperGroup


class OneLineErrors(TyperGroup):
    """The command group, with usage errors (a missing option, an unknown command) reported
    in one line and exit code 2 instead of a framed box."""

    def main(self, *args, standalone_mode: bool = True, **kwargs):
        try:
            code = super().main(*args, standalone_mode=False, **kwargs)
        except typer.Abort:
            typer.echo("interrupted", err=True)
            code = _interrupt_code()
        except typer.TyperException as err:  # click's usage and parameter errors
            message, ctx = _one_line(err.format_message()), getattr(err, "ctx", None)
            hint = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
            if message:  # empty when the help was shown for a call without arguments
                typer.echo(f"error: {message}{hint}", err=True)
            code = getattr(err, "exit_code", 2)
        if not standalone_mode:
            return code
        sys.exit(code if isinstance(code, int) else 0)

    def get_params(self, ctx) -> list:
        return _untyped_flags(super().get_params(ctx))


class PlainUsage(TyperCommand):
    """A command whose usage line names its arguments as the help text does (``CONFIG``,
    not typer's ``{CONFIG}``), and whose help shows no type beside a flag (``--quiet``, not
    ``--quiet <bool>``)."""

    def collect_usage_pieces(self, ctx) -> list[str]:
        return [piece.strip("{}") for piece in super().collect_usage_pieces(ctx)]

    def get_params(self, ctx) -> list:
        return _untyped_flags(super().get_params(ctx))


def _untyped_flags(params: list) -> list:
    """``params`` with an empty type column for each flag (typer shows ``<bool>`` there)."""
    for param in params:
        if getattr(param, "is_flag", False) and param.metavar is None:
            param.metavar = ""  # what typer's help shows in the type column
    return params


HELP_OPTIONS = {"help_option_names": ["-h", "--help"]}
"""Context settings of the command line: ``-h`` is ``--help``, on every command."""


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


class UsageError(Exception):
    """Bad input from the command line: reported in one line, exit code 2."""


INTERRUPTED_EXIT = 130
"""Exit code of a run stopped by Ctrl-C (SIGINT)."""
TERMINATED_EXIT = 143
"""Exit code of a run stopped by SIGTERM: 128 + 15, as a shell reports a process it ended."""

_terminated = False


def _on_sigterm(signum, frame) -> None:
    global _terminated
    _terminated = True
    raise KeyboardInterrupt


def catch_sigterm() -> None:
    """Make SIGTERM stop a command as Ctrl-C does: the run keeps what it stored and says so
    in one line; the exit code is :data:`TERMINATED_EXIT`."""
    signal.signal(signal.SIGTERM, _on_sigterm)


def _interrupt_code() -> int:
    return TERMINATED_EXIT if _terminated else INTERRUPTED_EXIT


def _fail(message: str, code: int = 2) -> None:
    """One line on stderr (an ``error:`` unless it reports an interruption) and exit."""
    if code == INTERRUPTED_EXIT:
        code = _interrupt_code()
        typer.echo(_one_line(message), err=True)
    else:
        typer.echo(f"error: {_one_line(message)}", err=True)
    raise typer.Exit(code)


RERUN = {"experiment": "rerun with --resume", "compare": "rerun with --resume",
         "reproduce": "rerun with --resume",
         "calibrate": "rerun (with the same --store, the finished problems are kept)"}
"""How each command continues after a full disk (its finished tasks are in its store)."""


def _mount_point(path: Path) -> Path:
    """The mount point of the filesystem that holds ``path`` (or would)."""
    path = Path(os.path.abspath(path))
    while not path.exists():
        path = path.parent
    device = path.stat().st_dev
    while path != path.parent and path.parent.stat().st_dev == device:
        path = path.parent
    return path


def no_space(path, command: str) -> str:
    """The one line of a full disk: where, and how to continue without losing the run."""
    where = Path(path) if path else Path.cwd()
    rerun = RERUN.get(command, "rerun")
    shown = f" ({path})" if path else ""
    return f"no space left on {_mount_point(where)}{shown}: free space, then {rerun}"


def _message(err: BaseException, command: str = "") -> str:
    """An error's text for a user: no exception class, no errno.

    Only a store SQLite finds corrupt is called damaged, with the advice to delete it
    (:func:`~cct_drake.workflows.batch.store.is_damage`); a locked one is in use by another
    run, a full disk says to free space and resume, any other SQLite error is reported as it
    is.
    """
    if isinstance(err, OSError) and err.errno == errno.ENOSPC:
        return no_space(err.filename, command)
    if isinstance(err, OSError) and err.strerror:
        where = err.filename if err.filename is not None else ""
        return f"{where}: {err.strerror.lower()}" if where else err.strerror.lower()
    if isinstance(err, sqlite3.DatabaseError):
        from cct_drake.workflows.batch.store import IN_USE, is_damage, is_locked

        if getattr(err, "sqlite_errorcode", None) == sqlite3.SQLITE_FULL:
            return no_space(None, command)
        if is_damage(err):
            return (f"a result store is damaged ({err}); delete it (with its -wal and -shm "
                    "files) to start over")
        if is_locked(err):
            return f"a result store {IN_USE.format(err)}"
        return f"result store: {err}"
    return str(err)


def reports_bad_input(fn):
    """Turn config and input errors into one line and exit code 2, Ctrl-C into one line and
    exit code 130."""

    @wraps(fn)
    def wrapper(*args, **kwargs):
        from cct_drake.config import ConfigError
        from cct_drake.workflows.batch.run_directory import RunInterrupted, is_interrupt

        try:
            return fn(*args, **kwargs)
        except RunInterrupted as err:
            _fail(str(err), INTERRUPTED_EXIT)
        except (ConfigError, UsageError, ValueError, OSError, sqlite3.DatabaseError) as err:
            _fail(_message(err, fn.__name__))
        except (KeyboardInterrupt, SystemError) as err:
            if not is_interrupt(err):
                raise
            _fail("interrupted", INTERRUPTED_EXIT)

    return wrapper
