"""A durable record of finished tasks, so a killed run can be resumed without loss.

Why SQLite (the standard library's ``sqlite3``) in WAL mode, one transaction per task:

- *Survives kill -9.* A task's result is committed in its own transaction as soon as it
  arrives; a commit is atomic, so after the process dies at any instant the file holds every
  task committed before, and none half-written. WAL mode with ``synchronous=FULL`` makes
  each commit durable (fsynced) before the next task is awaited.
- *No server.* The store is one file beside the results (``store.sqlite``); nothing to start
  or keep alive, nothing to install.
- *Atomic and keyed.* Tasks are keyed by ``(phase, key, index)`` with a primary key, so a
  resumed run reads exactly the finished tasks back and runs only the missing ones: none lost,
  none duplicated.

Keys are hashes of the config sections a phase depends on (:func:`config_hash`), so a result
is never read back for a config it was not computed from. Calibration tasks depend on
``seed, system, problems, planner, calibration`` (:func:`calibration_key`): the same
calibration set is reused by every experiment sharing those sections (a cache), and recomputed
as soon as one of them changes. A *run* (one ``--out`` directory) is bound to the hash of its
whole resolved config (:meth:`ResultStore.bind_run`); resuming it with a different config is
refused.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import sqlite3
import time
from collections.abc import Callable
from pathlib import Path

import cct_drake
from cct_drake.config import ExperimentConfig

SCHEMA_VERSION = 1
CALIBRATION_SECTIONS = ("seed", "system", "problems", "planner", "calibration")


class StoreMismatch(ValueError):
    """The store was made for another config (or another schema); one-line message."""


class StoreBusy(ValueError):
    """Another live process holds the run in this store."""


def config_hash(config: ExperimentConfig, sections: tuple[str, ...] | None = None) -> str:
    """SHA-256 of the resolved config (or of ``sections`` of it), the nominal model's identity
    and the package version.

    The version is part of the hash because results of the same config may change when the
    code does; the nominal model's identity (for a learned model, the hash of its
    checkpoint's bytes) because the config names a checkpoint by its path only, and a
    retrained checkpoint at the same path must not resume an old run.
    """
    from cct_drake.workflows.build import nominal_model

    data = config.model_dump(mode="json")
    if sections is not None:
        data = {k: data[k] for k in sections}
    text = json.dumps({"config": data, "nominal_model": nominal_model(config.system).identity(),
                       "version": cct_drake.__version__}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def calibration_key(config: ExperimentConfig) -> str:
    """Hash of the sections a calibration set depends on."""
    return config_hash(config, CALIBRATION_SECTIONS)


class Phase:
    """The finished tasks of one phase of one config: a :class:`~pool.TaskRecord`.

    ``encode`` turns a task's result into JSON-ready data and ``decode`` back; Python's JSON
    writes floats with ``repr``, so numbers read back are bit-identical.
    """

    def __init__(self, store: ResultStore, phase: str, key: str,
                 encode: Callable = lambda r: r, decode: Callable = lambda d: d):
        self.store, self.phase, self.key = store, phase, key
        self._encode, self._decode = encode, decode

    def done(self) -> dict:
        rows = self.store._conn.execute(
            "SELECT idx, payload FROM tasks WHERE phase = ? AND key = ? ORDER BY idx",
            (self.phase, self.key),
        )
        return {idx: self._decode(json.loads(payload)) for idx, payload in rows}

    def put(self, item: int, result) -> None:
        payload = json.dumps(self._encode(result), allow_nan=True)
        with self.store._conn:  # one transaction: committed on exit, rolled back on error
            self.store._conn.execute(
                "INSERT INTO tasks (phase, key, idx, payload, finished) VALUES (?, ?, ?, ?, ?)",
                (self.phase, self.key, int(item), payload, time.time()),
            )

    def __len__(self) -> int:
        (n,) = self.store._conn.execute(
            "SELECT COUNT(*) FROM tasks WHERE phase = ? AND key = ?", (self.phase, self.key)
        ).fetchone()
        return n


class ResultStore:
    """One SQLite file of finished tasks (see the module docstring).

    Parameters
    ----------
    path : path-like
        The database file; created (with its folder) if missing.
    """

    def __init__(self, path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._lock = None
        self._conn = sqlite3.connect(self.path, timeout=30.0)
        self._conn.execute("PRAGMA journal_mode=WAL")
        self._conn.execute("PRAGMA synchronous=FULL")
        with self._conn:
            self._conn.execute(
                "CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL)"
            )
            self._conn.execute(
                "CREATE TABLE IF NOT EXISTS tasks (phase TEXT NOT NULL, key TEXT NOT NULL, "
                "idx INTEGER NOT NULL, payload TEXT NOT NULL, finished REAL NOT NULL, "
                "PRIMARY KEY (phase, key, idx))"
            )
            self._conn.execute(
                "INSERT OR IGNORE INTO meta VALUES ('schema', ?)", (str(SCHEMA_VERSION),)
            )
        schema = self._meta("schema")
        if schema != str(SCHEMA_VERSION):
            raise StoreMismatch(
                f"{self.path}: store schema {schema} is not the supported {SCHEMA_VERSION}"
            )

    def _meta(self, name: str) -> str | None:
        row = self._conn.execute("SELECT value FROM meta WHERE name = ?", (name,)).fetchone()
        return None if row is None else row[0]

    def bind_run(self, config: ExperimentConfig) -> bool:
        """Tie this store to ``config`` and hold it; ``True`` if it was tied already (a resume).

        The run stays held by this process until :meth:`close` (or the process's death, even
        by kill -9: the lock is the kernel's ``flock`` on ``<path>.lock``), so two processes
        cannot run the same tasks into one store.

        Raises
        ------
        StoreMismatch
            When the store holds a run of a different config.
        StoreBusy
            When another live process holds the run.
        """
        self._hold()
        digest = config_hash(config)
        with self._conn:
            bound = self._meta("run_config_hash")
            if bound is None:
                self._conn.execute("INSERT INTO meta VALUES ('run_config_hash', ?)", (digest,))
                self._conn.execute(
                    "INSERT INTO meta VALUES ('run_config', ?)",
                    (json.dumps(config.model_dump(mode="json"), sort_keys=True),),
                )
                return False
        if bound != digest:
            raise StoreMismatch(
                f"{self.path} holds a run of another config or nominal model (hash "
                f"{bound[:12]}, this one {digest[:12]}): resume with the original config and "
                "checkpoint, or use a new --out"
            )
        return True

    def phase(self, phase: str, key: str, encode: Callable = lambda r: r,
              decode: Callable = lambda d: d) -> Phase:
        """The record of ``phase`` tasks under ``key`` (a config hash)."""
        return Phase(self, phase, key, encode, decode)

    def counts(self) -> dict[str, int]:
        """Finished tasks per phase (all keys)."""
        return dict(self._conn.execute("SELECT phase, COUNT(*) FROM tasks GROUP BY phase"))

    def _hold(self) -> None:
        if self._lock is not None:
            return
        fd = os.open(f"{self.path}.lock", os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise StoreBusy(f"{self.path} is in use by another running process") from None
        self._lock = fd

    def close(self) -> None:
        self._conn.close()
        if self._lock is not None:
            os.close(self._lock)  # releases the flock
            self._lock = None

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
