"""Running independent tasks on a local process pool, with a progress bar."""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor

from tqdm.auto import tqdm


def default_workers() -> int:
    """All cores of this machine."""
    return os.cpu_count() or 1


def run_tasks(
    fn: Callable, items: Iterable, workers: int | None = None, desc: str = "tasks",
    progress: bool = True,
) -> list:
    """``[fn(item) for item in items]``, spread over ``workers`` processes, in order.

    Workers are forked, so code compiled in the parent before the call (the RRT kernel) is
    inherited rather than compiled again in every worker.
    """
    items = list(items)
    workers = default_workers() if workers is None else workers
    bar = tqdm(total=len(items), desc=desc, disable=not progress, leave=False)
    try:
        if workers <= 1 or len(items) <= 1:
            out = []
            for item in items:
                out.append(fn(item))
                bar.update()
            return out
        context = mp.get_context("fork")
        chunk = max(1, len(items) // (8 * workers))
        with ProcessPoolExecutor(workers, mp_context=context) as pool:
            out = []
            for result in pool.map(fn, items, chunksize=chunk):
                out.append(result)
                bar.update()
            return out
    finally:
        bar.close()
