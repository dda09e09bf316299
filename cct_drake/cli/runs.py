"""How the batch commands (``calibrate``, ``experiment``, ``reproduce``, ``compare``) run: the
executor their options name, the result stores they open, and the record they leave.

:func:`batch_options` declares, once, the options every batch command takes the same way and
at the same place (``--workers``, ``--quiet``, ``--executor``, ``--address`` and, where a run
resumes, ``--resume``), and hands them to the command as one :class:`BatchRun`, which it passes
to its steps instead of five values.
"""

from __future__ import annotations

import inspect
from contextlib import contextmanager
from dataclasses import dataclass
from functools import wraps
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from cct_drake.cli.errors import UsageError
from cct_drake.cli.options import AddressOpt, ExecutorOpt, QuietOpt, ResumeOpt, WorkersOpt

if TYPE_CHECKING:  # the commands import the workflows on use: --help stays fast without them
    from cct_drake.workflows.batch.run_directory import RunDirectory


@dataclass(frozen=True)
class BatchRun:
    """The options that say how a batch command runs its tasks.

    Attributes
    ----------
    workers : int or None
        ``--workers``: processes of the local pool (None: all cores).
    quiet : bool
        ``--quiet``: no progress bars.
    executor : str
        ``--executor``: ``local`` (a process pool) or ``dask``.
    address : str or None
        ``--address``: the Dask scheduler's.
    resume : bool
        ``--resume``: continue the run stored in the result directory.
    """

    workers: int | None
    quiet: bool
    executor: str
    address: str | None
    resume: bool = False

    @property
    def progress(self) -> bool:
        """Whether progress bars are shown."""
        return not self.quiet

    def executor_pool(self):
        """The executor of ``--executor`` (a context manager); a bad name or an unreachable
        ``--address`` is a usage error."""
        from cct_drake.workflows.batch.executors import make_executor

        try:
            return make_executor(self.executor, self.workers, self.address)
        except ValueError as err:
            raise UsageError(str(err)) from None
        except OSError as err:  # no scheduler at --address
            raise UsageError(f"--address {self.address}: cannot connect ({err})") from None

    @contextmanager
    def running_in(self, run_dir: RunDirectory):
        """The executor and the bound result store of a run in ``run_dir``, closed afterwards.

        The executor comes first: a bad ``--executor``/``--address`` must not leave a bound
        store behind.
        """
        with (self.executor_pool() as ex,
              run_dir.running(self.resume, say=lambda line: typer.echo(line, err=True)) as store):
            yield ex, store

    def write_record(self, run_dir: RunDirectory, calibrations: dict, started: float,
                     elapsed: float) -> None:
        """What a batch command leaves in its run directory beside its tables: config.yaml,
        the calibrations and run.json."""
        from cct_drake.workflows.batch.executors import default_workers
        from cct_drake.workflows.batch.run_directory import provenance

        workers = (self.workers or default_workers()) if self.executor == "local" else None
        run = provenance(run_dir.config, run_dir.command, started, executor=self.executor,
                         address=self.address, workers=workers, resumed=self.resume,
                         elapsed_s=round(elapsed, 2))
        run_dir.write_record(calibrations, run)


BATCH_OPTIONS = {"workers": (WorkersOpt, None), "quiet": (QuietOpt, False),
                 "executor": (ExecutorOpt, "local"), "address": (AddressOpt, None),
                 "resume": (ResumeOpt, False)}
"""The batch options, each parameter's name, its option and its default, in --help's order."""


def batch_options(*, resume: bool = True):
    """Decorate a command that takes ``run: BatchRun``: its ``--help`` and its command line get
    the batch options (:data:`BATCH_OPTIONS`; ``--resume`` only with ``resume``) after its
    first two parameters, and it receives their values as ``run``."""
    names = [name for name in BATCH_OPTIONS if resume or name != "resume"]
    added = [inspect.Parameter(name, inspect.Parameter.POSITIONAL_OR_KEYWORD,
                               annotation=BATCH_OPTIONS[name][0], default=BATCH_OPTIONS[name][1])
             for name in names]

    def decorate(command):
        own = [param for name, param in inspect.signature(command, eval_str=True)
               .parameters.items() if name != "run"]

        @wraps(command)
        def with_run(*args, **kwargs):
            run = BatchRun(**{name: kwargs.pop(name) for name in names})
            return command(*args, run=run, **kwargs)

        shown = [*own[:2], *added, *own[2:]]
        with_run.__signature__ = inspect.Signature(shown)
        with_run.__annotations__ = {param.name: param.annotation for param in shown}
        return with_run

    return decorate


@contextmanager
def store_at(path: Path | None, option: str):
    """The result store at ``path``, given by ``option`` (``--cache``, ``--store``), closed
    afterwards; None when there is no path."""
    from cct_drake.workflows.batch.run_directory import open_store

    if path is None:
        yield None
        return
    store = open_store(path, option)
    try:
        yield store
    finally:
        store.close()


def warn_unplanned(calibrations: dict) -> None:
    """Say on stderr which calibrations had more than 5 % of problems without a plan."""
    from cct_drake.conformal import unplanned_warning

    for label, cal in calibrations.items():
        warning = unplanned_warning(cal)
        if warning:
            typer.echo(f"calibration {label}: {warning}", err=True)
