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
``seed, system, problems, planner, calibration`` and a closed-loop ``execution``
(:func:`calibration_key`): the same
calibration set is reused by every experiment sharing those sections (a cache), and recomputed
as soon as one of them changes. A *run* (one ``--out`` directory) is bound to the hash of its
whole resolved config and to the command that made it (:meth:`ResultStore.bind_run`);
resuming it with a different config, or with another command, is refused.

A damaged store (an SQLite file that fails its check, zeroed, or empty: a 0-byte file is what
a process killed between creating the file and writing its header leaves, never a store)
raises :class:`StoreDamaged` when opened, with the way to start over. A file that is no
SQLite database at all (a calibration JSON, a YAML config given as ``--cache`` or
``--store`` by mistake) raises :class:`NotAStore`, and is neither changed nor called damaged:
it may be the user's. A store that another connection keeps locked for longer than
:data:`BUSY_TIMEOUT` raises :class:`StoreBusy` (in use: wait), never called damaged; only
SQLite's corrupt and not-a-database errors are damage (:func:`is_damage`). A full disk
while tasks are stored is an ``OSError`` (``ENOSPC``) naming the store: the tasks committed
before are kept, and the run resumes once there is space.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import sqlite3
import time
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

import yaml

import cct_drake
from cct_drake.config import ExperimentConfig

SCHEMA_VERSION = 1
CALIBRATION_SECTIONS = ("seed", "system", "problems", "planner", "calibration", "execution")


class StoreMismatch(ValueError):
    """The store was made for another config (or another schema); one-line message."""


class StoreBusy(ValueError):
    """Another live process holds the run in this store."""


class StoreDamaged(ValueError):
    """The file is a damaged result store; the message says how to start over."""


class NotAStore(ValueError):
    """The file is not an SQLite database: likely the wrong path, never called damaged."""


BUSY_TIMEOUT = 30.0
"""Seconds a store waits for another connection's write lock before it reports being in use."""


def is_damage(err: sqlite3.DatabaseError) -> bool:
    """Whether SQLite's error means the file is damaged (corrupt, or not a database): only then
    is deleting the store the advice; a locked store or a full disk is not damaged."""
    return getattr(err, "sqlite_errorcode", None) in (sqlite3.SQLITE_CORRUPT,
                                                      sqlite3.SQLITE_NOTADB)


def is_locked(err: sqlite3.DatabaseError) -> bool:
    """Whether SQLite's error means another connection holds the database ("database is
    locked"): the store is in use, and waiting for it is the advice."""
    return getattr(err, "sqlite_errorcode", None) in (sqlite3.SQLITE_BUSY, sqlite3.SQLITE_LOCKED)


IN_USE = "is in use by another run ({}): wait for it or give another store"
"""What a locked store says after its path (SQLite's reason in the braces)."""


SQLITE_HEADER = b"SQLite format 3\x00"
"""The first 16 bytes of every SQLite database file."""


def what_it_looks_like(path: Path) -> str | None:
    """What a file that is not an SQLite database seems to be (``"a calibration file"``,
    ``"a YAML config"``, ...), or None when it starts like one (or is empty or zeroed: a
    store damaged before its header was written)."""
    with open(path, "rb") as file:
        head = file.read(len(SQLITE_HEADER))
        if head == SQLITE_HEADER:
            return None
        head += file.read(1 << 20)  # enough to tell a config or a calibration file
    if not head.strip(b"\x00"):
        return None
    if b"\x00" in head:
        return "a binary file that is no SQLite database"
    text = head.decode(errors="replace")
    if text.lstrip().startswith(("{", "[")):  # JSON: a calibration file names its format
        return "a calibration file" if '"cct_drake.calibrations' in text[:4096] else "a JSON file"
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        data = None
    return "a YAML config" if isinstance(data, dict) else "a text file"


@contextmanager
def _space_checked(path: Path):
    """Report SQLite's "database or disk is full" as the ``OSError`` it is (``ENOSPC``,
    naming the store), not as damage: the committed tasks are intact."""
    try:
        yield
    except sqlite3.OperationalError as err:
        if getattr(err, "sqlite_errorcode", None) == sqlite3.SQLITE_FULL or "is full" in str(err):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path)) from None
        raise


def config_hash(config: ExperimentConfig, sections: tuple[str, ...] | None = None) -> str:
    """SHA-256 of the resolved config (or of ``sections`` of it), the nominal model's identity
    and the package version.

    The version is part of the hash because results of the same config may change when the
    code does; the nominal model's identity (for a learned model, the hash of its
    checkpoint's bytes) because the config names a checkpoint by its path only, and a
    retrained checkpoint at the same path must not resume an old run; likewise a map file's
    hash (:func:`~cct_drake.workflows.build.problems_identity`).
    """
    from cct_drake.workflows.build import nominal_model, problems_identity

    data = {**config.model_dump(mode="json"), "problems": problems_identity(config.problems)}
    if sections is not None:
        data = {k: data[k] for k in sections if k in data}  # an omitted default is absent
    text = json.dumps({"config": data, "nominal_model": nominal_model(config.system).identity(),
                       "version": cct_drake.__version__}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def calibration_key(config: ExperimentConfig) -> str:
    """Hash of the sections a calibration set depends on."""
    return config_hash(config, CALIBRATION_SECTIONS)


def calibration_task_key(config: ExperimentConfig, **parts) -> str:
    """Hash of :func:`calibration_key` and the JSON-ready ``parts`` a batch of calibration
    tasks also depends on (radii, scores, rounds): the key of their record in the store."""
    text = json.dumps({"base": calibration_key(config), **parts}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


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
        with (_space_checked(self.store.path),
              self.store._conn):  # one transaction: committed on exit, rolled back on error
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
        self._lock = None
        existed = self.path.exists()
        if existed and not self.path.is_file():
            raise NotAStore(f"{self.path} is not a file, so it cannot be a result store")
        if existed and self.path.stat().st_size == 0:
            self._damaged("the file is empty")
        looks_like = what_it_looks_like(self.path) if existed else None
        if looks_like is not None:
            raise NotAStore(f"{self.path} is not a result store (it looks like {looks_like}): "
                            "is this the right path?")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._conn = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT)
        try:
            with _space_checked(self.path):
                self._open(existed)
        except sqlite3.DatabaseError as err:
            self._conn.close()
            if is_locked(err):
                raise StoreBusy(f"{self.path} {IN_USE.format(err)}") from None
            if is_damage(err):
                self._damaged(str(err))
            raise
        except (StoreMismatch, NotAStore, StoreDamaged, OSError):
            self._conn.close()
            raise

    def _damaged(self, reason: str):
        raise StoreDamaged(
            f"{self.path} is damaged ({reason}); delete it (with its -wal and -shm files) to "
            "start over"
        )

    def _open(self, existed: bool) -> None:
        """Check an existing file, then create the tables of a new one."""
        if existed:
            (verdict,) = self._conn.execute("PRAGMA quick_check").fetchone()
            if verdict != "ok":
                self._damaged(verdict)
            tables = {name for (name,) in self._conn.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table'")}
            if tables and not {"meta", "tasks"} <= tables:
                raise NotAStore(f"{self.path} is not a result store (it looks like another "
                                "program's SQLite database): is this the right path?")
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

    def bind_run(self, config: ExperimentConfig, command: str | None = None) -> bool:
        """Tie this store to ``config`` (and ``command``, e.g. ``experiment``) and hold it;
        ``True`` if it was tied already (a resume).

        Two commands write different tables into one directory, so a run of one is never
        resumed by the other. Stores made before the command was recorded accept any.

        The run stays held by this process until :meth:`close` (or the process's death, even
        by kill -9: the lock is the kernel's ``flock`` on ``<path>.lock``), so two processes
        cannot run the same tasks into one store.

        Raises
        ------
        StoreMismatch
            When the store holds a run of a different config or command.
        StoreBusy
            When another live process holds the run.
        """
        self._hold()
        digest = config_hash(config)
        with _space_checked(self.path), self._conn:
            bound = self._meta("run_config_hash")
            if bound is None:
                self._conn.execute("INSERT INTO meta VALUES ('run_config_hash', ?)", (digest,))
                self._conn.execute(
                    "INSERT INTO meta VALUES ('run_config', ?)",
                    (json.dumps(config.model_dump(mode="json"), sort_keys=True),),
                )
                if command is not None:
                    self._conn.execute("INSERT INTO meta VALUES ('run_command', ?)", (command,))
                return False
        made_by = self._meta("run_command")
        if command is not None and made_by is not None and made_by != command:
            raise StoreMismatch(
                f"{self.path} holds a run of '{made_by}', not of '{command}': "
                f"resume it with '{made_by}' or use a new --out"
            )
        if bound != digest:
            raise StoreMismatch(f"{self.path} holds a run of another config: "
                                f"{self._config_difference(config, bound, digest)}; resume "
                                "with the original config and checkpoint, or use a new --out")
        return True

    def _config_difference(self, config: ExperimentConfig, bound: str, digest: str) -> str:
        """The first key where ``config`` differs from the stored run's, as calibration
        mismatches name a field; for the same config, what else entered the hash."""
        from cct_drake.conformal.identity import identity_mismatch

        stored = self._meta("run_config")
        now = config.model_dump(mode="json")
        found = None if stored is None else identity_mismatch(
            json.loads(stored), now, both_ways=True, recorded_as="in the stored run",
            expected_as="now")
        return found or (f"the same keys, but another nominal model checkpoint or package "
                         f"version (hash {bound[:12]}, now {digest[:12]})")

    def phase(self, phase: str, key: str, encode: Callable = lambda r: r,
              decode: Callable = lambda d: d) -> Phase:
        """The record of ``phase`` tasks under ``key`` (a config hash)."""
        return Phase(self, phase, key, encode, decode)

    def counts(self) -> dict[str, int]:
        """Finished tasks per phase (all keys)."""
        return dict(self._conn.execute("SELECT phase, COUNT(*) FROM tasks GROUP BY phase"))

    def _hold(self) -> None:
        """Take the run's lock and write this process's id into the lock file."""
        if self._lock is not None:
            return
        fd, holder = self._try_lock()
        if fd is None:
            raise StoreBusy(f"{self.path} is in use by another running process (pid {holder})")
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        self._lock = fd

    def holder(self) -> str | None:
        """The process id of another live process holding the run, or ``None``."""
        if self._lock is not None:
            return None
        fd, holder = self._try_lock()
        if fd is not None:
            os.close(fd)
        return holder

    def _try_lock(self) -> tuple[int | None, str | None]:
        """``(locked file descriptor, None)``, or ``(None, holder's pid)`` when it is held."""
        fd = os.open(self._lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 32).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            return None, holder
        return fd, None

    @property
    def _lock_path(self) -> str:
        return f"{self.path}.lock"

    def is_empty(self) -> bool:
        """Whether no task has been stored (in any phase)."""
        return not self.counts()

    def discard(self) -> None:
        """Close the store and delete its files: for a run that failed before its first task,
        so that it does not block the next try."""
        self.close()
        for suffix in ("", "-wal", "-shm", ".lock"):
            Path(f"{self.path}{suffix}").unlink(missing_ok=True)

    def close(self) -> None:
        self._conn.close()
        if self._lock is not None:
            os.close(self._lock)  # releases the flock
            self._lock = None

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
