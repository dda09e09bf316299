"""Progress of a batch of tasks: a tqdm bar on a terminal, periodic log lines elsewhere.

A bar redrawn in place is unreadable in a log file or a CI transcript, so when the stream is
not a terminal the progress is written as plain lines (``done/total``, rate, ETA), one every
``interval`` seconds and one at the end.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from typing import TextIO

from tqdm.auto import tqdm


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):  # no estimate yet
        return "?"
    seconds = round(seconds)
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


class Progress:
    """Counts finished tasks and shows rate and ETA.

    Parameters
    ----------
    total : int
        Number of tasks of the batch, including those already finished.
    desc : str
        Label of the batch (``"calibration"``, ``"test problems"``).
    enabled : bool
        Show anything at all.
    initial : int
        Tasks already finished before this run (read back from a result store); they count
        toward ``done`` but not toward the rate.
    stream : file, optional
        Where to write (default: ``sys.stderr``).
    interval : float
        Seconds between log lines when ``stream`` is not a terminal.
    clock : callable
        Monotonic time in seconds (replaceable in tests).
    """

    def __init__(
        self, total: int, desc: str = "tasks", enabled: bool = True, initial: int = 0,
        stream: TextIO | None = None, interval: float = 10.0,
        clock: Callable[[], float] = time.monotonic,
    ):
        self.total, self.desc, self.done = total, desc, initial
        self._initial, self._interval, self._clock = initial, interval, clock
        self._stream = stream or sys.stderr
        self._start = self._last = clock()
        self._bar = None
        self._enabled = enabled
        if enabled and _isatty(self._stream):
            self._bar = tqdm(total=total, initial=initial, desc=desc, file=self._stream,
                             leave=False, dynamic_ncols=True)

    def rate(self) -> float:
        """Tasks per second finished by this run."""
        elapsed = self._clock() - self._start
        return (self.done - self._initial) / elapsed if elapsed > 0 else math.nan

    def line(self) -> str:
        """The plain progress line: ``desc: done/total (pct), rate, elapsed, ETA``."""
        rate = self.rate()
        left = self.total - self.done
        eta = left / rate if rate > 0 else math.nan if left else 0.0
        pct = 100.0 * self.done / self.total if self.total else 100.0
        return (f"{self.desc}: {self.done}/{self.total} ({pct:.0f}%), {rate:.3g} tasks/s, "
                f"elapsed {_duration(self._clock() - self._start)}, ETA {_duration(eta)}")

    def update(self, n: int = 1) -> None:
        self.done += n
        if self._bar is not None:
            self._bar.update(n)
        elif self._enabled and self._clock() - self._last >= self._interval:
            self._last = self._clock()
            self._write()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        elif self._enabled and self.total > self._initial:
            self._write()

    def _write(self) -> None:
        print(self.line(), file=self._stream, flush=True)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _isatty(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):  # closed or file-like without isatty
        return False
