"""Running a batch of independent tasks: executor, progress, and a record of finished ones.

Results come back in the order of ``items`` whatever the executor, the number of workers or
the order in which tasks finish, so a batch's output depends only on its inputs (each task
draws its randomness from :func:`~cct_drake.workflows.batch.seeds.task_rng`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Protocol

from cct_drake.workflows.batch.executors import Executor, LocalExecutor, default_workers
from cct_drake.workflows.batch.progress import Progress

__all__ = ["TaskRecord", "default_workers", "run_tasks"]


class TaskRecord(Protocol):
    """Where a batch keeps its finished tasks (see
    :class:`~cct_drake.workflows.batch.store.Phase`)."""

    def done(self) -> dict:
        """``{item: result}`` of the tasks finished earlier."""

    def put(self, item, result) -> None:
        """Record one finished task durably."""


def run_tasks(
    fn: Callable, items: Iterable, workers: int | None = None, desc: str = "tasks",
    progress: bool = True, *, executor: Executor | None = None,
    record: TaskRecord | None = None,
) -> list:
    """``[fn(item) for item in items]`` on ``executor``, in order.

    Parameters
    ----------
    fn : callable
        A picklable function of one item.
    items : iterable
        Task items (hashable: they key the ``record``).
    workers : int, optional
        Processes of the default local executor (default: all cores); ignored when
        ``executor`` is given.
    desc, progress
        Label of the progress display, and whether to show it.
    executor : Executor, optional
        Where to run (default: :class:`LocalExecutor` with ``workers``).
    record : TaskRecord, optional
        Finished tasks found there are not run again; every task finished now is put there
        as soon as it finishes, before the next one is awaited.
    """
    items = list(items)
    done = dict(record.done()) if record is not None else {}
    unknown = set(done) - set(items)
    if unknown:
        raise ValueError(f"{desc}: the record holds tasks {sorted(unknown)[:5]} not in this batch")
    todo = [item for item in items if item not in done]
    executor = executor or LocalExecutor(workers)
    with Progress(len(items), desc, enabled=progress, initial=len(done)) as bar:
        for position, result in executor.map_unordered(fn, todo):
            item = todo[position]
            if record is not None:
                record.put(item, result)
            done[item] = result
            bar.update()
    return [done[item] for item in items]
