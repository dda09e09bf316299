"""Where independent tasks run: a local process pool, or a Dask cluster.

An :class:`Executor` maps a function over task items and yields each result *as it finishes*,
tagged with the item's position, so the caller can store it at once and put the results back
in order. Tasks only receive picklable values (the config, calibration scores, an index) and
build their own planners and models inside the worker, since Drake programs and compiled
kernels cannot be pickled.

Why Dask for the distributed engine (rather than Ray): it is pure pip (``distributed`` is
plain Python over a handful of small wheels, a few MB in all), it takes the same plain
functions and ``concurrent.futures``-style futures as the local pool, and ``LocalCluster``
starts a real multi-process cluster on the loopback interface inside a test, in seconds. Ray
brings a large binary wheel, its own object store and raylet/GCS daemons, none of which these
short CPU-bound tasks need. Install it with ``pip install 'cct_drake[distributed]'``; start a
cluster with ``dask scheduler`` and ``dask worker tcp://HOST:8786`` on each machine (with
this package installed), then pass ``--executor dask --address tcp://HOST:8786``.
"""

from __future__ import annotations

import abc
import multiprocessing as mp
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from cct_drake.registry import EXECUTORS


def default_workers() -> int:
    """All cores of this machine."""
    return os.cpu_count() or 1


class Executor(abc.ABC):
    """Runs ``fn(item)`` for many items; subclasses choose where."""

    name: str

    @classmethod
    @abc.abstractmethod
    def from_options(cls, workers: int | None, address: str | None) -> Executor:
        """The executor from the command line's ``--workers`` and ``--address``."""

    @abc.abstractmethod
    def map_unordered(self, fn: Callable, items: Sequence) -> Iterator[tuple[int, object]]:
        """Yield ``(position, fn(items[position]))`` for every item, in completion order.

        An exception raised by a task is re-raised here; results already yielded stay valid.
        """

    def close(self) -> None:  # noqa: B027 - most executors hold nothing between calls
        """Release what the executor holds (processes, connections)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _exit_with_parent(parent: int, poll_s: float = 1.0) -> None:
    """Pool initializer: end this worker once its parent is gone.

    A parent killed with SIGKILL cannot stop its pool, and forked workers keep the pool's
    queues open themselves, so without this they would wait for work forever.
    """

    def watch():
        while os.getppid() == parent:
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="exit-with-parent").start()


def _init_worker(parent: int) -> None:
    """Pool initializer: leave Ctrl-C to the parent, and end with it.

    A terminal's Ctrl-C reaches the whole process group; the parent stops the pool and
    reports in one line, so a worker must not die printing its own traceback. SIGTERM gets
    its default back (the parent's command line turns it into an interruption).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _exit_with_parent(parent)


class LocalExecutor(Executor):
    """A pool of ``workers`` forked processes on this machine (in-process when 1).

    Workers are forked, so code compiled in the parent before the call (the RRT kernel) is
    inherited rather than compiled again in every worker. A fresh pool is made per call so it
    inherits whatever the caller compiled just before.
    """

    name = "local"

    def __init__(self, workers: int | None = None):
        self.workers = default_workers() if workers is None else int(workers)
        if self.workers < 1:
            raise ValueError(f"workers must be at least 1, got {workers}")

    @classmethod
    def from_options(cls, workers, address):
        if address is not None:
            raise ValueError("--address is only used with --executor dask")
        return cls(workers)

    def map_unordered(self, fn, items):
        if self.workers == 1 or len(items) <= 1:
            for i, item in enumerate(items):
                yield i, fn(item)
            return
        pool = ProcessPoolExecutor(min(self.workers, len(items)),
                                   mp_context=mp.get_context("fork"),
                                   initializer=_init_worker, initargs=(os.getpid(),))
        try:
            pending = {pool.submit(fn, item): i for i, item in enumerate(items)}
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    yield pending.pop(future), future.result()
        finally:
            # Also reached on an exception or when the caller stops early (kill, Ctrl-C):
            # queued tasks are dropped rather than run for nobody.
            pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor(Executor):
    """Tasks on a Dask cluster, reached at ``address`` or through an existing ``client``.

    Parameters
    ----------
    address : str, optional
        Scheduler address, e.g. ``tcp://127.0.0.1:8786``.
    client : distributed.Client, optional
        An open client (tests pass one of a ``LocalCluster``); it is not closed here.
    """

    name = "dask"

    def __init__(self, address: str | None = None, client=None):
        if (address is None) == (client is None):
            raise ValueError("the dask executor needs exactly one of --address or a client")
        try:
            from distributed import Client
        except ImportError:
            raise ValueError(
                "--executor dask needs the optional extra: pip install 'cct_drake[distributed]'"
            ) from None
        self._own = client is None
        self.client = Client(address, timeout="10s") if client is None else client

    @classmethod
    def from_options(cls, workers, address):
        if address is None:
            raise ValueError("--executor dask needs --address tcp://HOST:PORT")
        return cls(address)

    def map_unordered(self, fn, items):
        from distributed import as_completed

        # pure=False: equal arguments are still separate tasks (each must run and be stored).
        futures = self.client.map(fn, list(items), pure=False)
        position = {f.key: i for i, f in enumerate(futures)}
        try:
            for future, result in as_completed(futures, with_results=True):
                yield position[future.key], result
        finally:
            self.client.cancel(futures)

    def close(self) -> None:
        if self._own:
            self.client.close()


def make_executor(name: str = "local", workers: int | None = None,
                  address: str | None = None) -> Executor:
    """The executor named on the command line (``--executor``, ``--workers``, ``--address``),
    looked up in :data:`cct_drake.registry.EXECUTORS`."""
    if name not in EXECUTORS:
        raise ValueError(f"--executor must be one of {EXECUTORS.names()}, got {name!r}")
    return EXECUTORS.get(name).from_options(workers, address)


EXECUTORS.register(LocalExecutor)
EXECUTORS.register(DaskExecutor)
