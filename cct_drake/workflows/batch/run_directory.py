"""A run's result directory: config copy, run.json, result store, tables, figures.

One ``--out`` directory of ``experiment``, ``compare`` or a case study of ``reproduce`` holds
``config.yaml`` (the resolved config), ``run.json`` (provenance: command, version, seed,
executor, elapsed time), ``store.sqlite`` (every finished task, so that a killed run resumes,
see :mod:`cct_drake.workflows.batch.store`), the calibrations, the tables and the figures.
:class:`RunDirectory` is the one place that writes them; the command line decides what goes
in. A run that fails before its first task was stored leaves nothing behind, so that the next
try does not find a run to resume; one interrupted later says how many tasks it kept
(:class:`RunInterrupted`).
"""

from __future__ import annotations

import json
import os
import platform
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import yaml

import cct_drake
from cct_drake.conformal import save_calibrations
from cct_drake.workflows.batch.store import (
    NotAStore,
    ResultStore,
    StoreBusy,
    StoreDamaged,
    StoreMismatch,
)

STORE_NAME = "store.sqlite"
"""The result store's file name inside a run directory."""

RUN_FILES = ("config.yaml", "run.json", f"{STORE_NAME}*", "results.csv", "summary.csv",
             "summary_draws.csv", "compare.csv", "coverage_check.csv", "figure.png",
             "figure.pdf", "compare.png", "calibration_*.json", "report.md")
"""The files a run (or a reproduction) writes in its directory, as ``fnmatch`` patterns: an
input bearing one of these names inside ``--out`` would be overwritten."""


class RunDirectoryError(ValueError):
    """Bad input about a run directory or a store (one line, naming the option)."""


class RunInterrupted(Exception):
    """Ctrl-C during a run, with what the run kept (one line)."""


def is_interrupt(err: BaseException | None) -> bool:
    """Ctrl-C, also when it surfaced inside compiled code as a SystemError around it."""
    while err is not None:
        if isinstance(err, KeyboardInterrupt):
            return True
        err = err.__cause__ or err.__context__
    return False


def open_store(path: Path, option: str) -> ResultStore:
    """The store at ``path`` given by ``option`` (``--cache``, ``--store``, ``--out``)."""
    try:
        return ResultStore(path)
    except (StoreDamaged, NotAStore, StoreBusy) as err:
        raise RunDirectoryError(f"{option}: {err}") from None


def interrupted(store: ResultStore, how_to_resume: str) -> RunInterrupted:
    """The interruption of a run that kept its finished tasks in ``store``."""
    n = sum(store.counts().values())
    return RunInterrupted(f"interrupted; {n} tasks stored in {store.path}, rerun with "
                          f"{how_to_resume}")


def provenance(config, command: str, started: float, **extra) -> dict:
    """Who made a result and when (``started``: the ``time.time()`` the command began)."""
    return {
        "command": command,
        "cct_drake_version": cct_drake.__version__,
        "python": platform.python_version(),
        "seed": config.seed,
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(started)),
        **extra,
    }


class RunDirectory:
    """The result directory ``path`` of one ``command`` run of ``config``.

    Parameters
    ----------
    path : pathlib.Path
        The directory (``--out``); created when the run starts.
    config : ExperimentConfig
        The resolved config the run is bound to (a resumed run must have the same).
    command : str
        The command that makes the run (``experiment``, ``compare``); resuming with another
        is refused.
    """

    def __init__(self, path: Path, config, command: str):
        self.path, self.config, self.command = Path(path), config, command

    @property
    def store_path(self) -> Path:
        """Where the run's result store lives."""
        return self.path / STORE_NAME

    def _open(self, resume: bool) -> tuple[ResultStore, bool, bool]:
        """The bound store, whether it existed, and whether the run was resumed."""
        path = self.store_path
        existed = path.exists()
        store = open_store(path, "--out")
        try:
            if existed and not resume:
                holder = store.holder()
                if holder is not None:
                    raise StoreBusy(f"{path} is in use by another running process (pid {holder})")
                raise RunDirectoryError(
                    f"--out {self.path} already holds a run ({STORE_NAME}); pass --resume to "
                    "continue it or choose another --out")
            resumed = store.bind_run(self.config, self.command)
        except StoreMismatch as err:
            store.close()
            raise RunDirectoryError(f"--resume: {err}") from None
        except StoreBusy as err:
            store.close()
            raise RunDirectoryError(f"--out {self.path}: {err}") from None
        except BaseException:
            store.close()
            raise
        return store, existed, resumed

    @contextmanager
    def running(self, resume: bool, say: Callable[[str], None] = lambda _: None
                ) -> Iterator[ResultStore]:
        """The run's bound result store, closed afterwards.

        With ``resume``, ``say`` is told how much was finished before. A run that fails (or
        is interrupted) before its first task was stored leaves nothing behind; one
        interrupted later raises :class:`RunInterrupted` saying how many tasks it kept.
        """
        created = not self.path.exists()
        self.path.mkdir(parents=True, exist_ok=True)
        store, existed, resumed = self._open(resume)
        if resume:
            counts = store.counts()
            say(f"resuming {self.path}: {counts.get('calibration', 0)} calibration and "
                f"{counts.get('test', 0) + counts.get('compare', 0)} test problems already "
                "finished" if resumed else f"nothing to resume in {self.path}; starting")
        try:
            yield store
        except BaseException as err:
            if not existed and store.is_empty():
                store.discard()
                if created and not any(self.path.iterdir()):
                    self.path.rmdir()
            elif is_interrupt(err):
                raise interrupted(store, "--resume") from None
            raise
        finally:
            store.close()

    def replayable_config(self) -> dict:
        """The resolved config as ``config.yaml`` records it: a map file named by a path from
        the run directory (a relative path in a config is read from the config's folder, so
        the one the user wrote would not be found from here); the map's identity is its
        bytes and name, so replaying or resuming from this file is the same run."""
        dump = self.config.model_dump(mode="json")
        problems = self.config.problems
        if problems.map is not None:
            dump["problems"]["map"] = os.path.relpath(problems.map_file(), self.path.resolve())
        return dump

    def write_table(self, frame, name: str) -> None:
        """Write ``frame`` as ``name`` (a CSV file name) without its index."""
        frame.to_csv(self.path / name, index=False)

    def write_figure(self, figure, stem: str, formats: tuple[str, ...] = ("png",)) -> None:
        """Write ``figure`` as ``stem.png`` (150 dpi) and any other ``formats``."""
        for fmt in formats:
            kwargs = {"dpi": 150} if fmt == "png" else {}
            figure.savefig(self.path / f"{stem}.{fmt}", **kwargs)

    def write_record(self, calibrations: dict, run: dict) -> None:
        """What a run leaves beside its tables: ``config.yaml``, one
        ``calibration_<label>.json`` per calibration, and ``run.json`` (``run``: its
        provenance, see :func:`provenance`)."""
        (self.path / "config.yaml").write_text(
            yaml.safe_dump(self.replayable_config(), sort_keys=False))
        for label, cal in calibrations.items():
            save_calibrations(self.path / f"calibration_{label}.json", [cal])
        (self.path / "run.json").write_text(json.dumps(run, indent=1))
