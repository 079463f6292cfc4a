"""Minimal progress reporting to stderr (no dependency): a bar on a terminal, a few lines otherwise.

Throttled: a terminal bar is redrawn at most every ``min_interval`` seconds; without a
terminal a line is written at every 10 % and the last step.  Each update states the
elapsed time and, from the second update on, an estimate of the time left (from the
rate since the first update).
"""
from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """A progress reporter: call it with the number of steps done.

    Parameters
    ----------
    label : str
        What is being done, printed before the count (e.g. ``"sweep"``).
    total : int
        Number of steps (at least 1 is used).
    stream : file-like, optional
        Where to write; default ``sys.stderr``.  A stream whose ``isatty()`` is true gets a
        redrawn bar, any other one a line every 10 %.
    enabled : bool
        False makes every call a no-op (``--json`` output stays clean).
    min_interval : float
        Shortest time (s) between two redraws of a terminal bar.
    """

    def __init__(self, label: str, total: int, stream: TextIO | None = None, enabled: bool = True,
                 min_interval: float = 0.2) -> None:
        self.label, self.total = label, max(int(total), 1)
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.min_interval = min_interval
        self.t0 = time.perf_counter()
        self._last_pct = -1
        self._last_write = -float("inf")
        self._first = None  # (time, done) of the first update: the rate is measured from there, so set-up
        # work before the first step (a batched precomputation) does not distort the estimate
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def __call__(self, done: int, total: int | None = None, note: str = "") -> None:
        """Report that ``done`` steps are finished.

        Parameters
        ----------
        done : int
            Steps finished so far.
        total : int, optional
            A corrected total (default: the one given at construction).
        note : str
            Extra text appended to the line.
        """
        if not self.enabled:
            return
        total = total or self.total
        pct = int(100 * done / total)
        now = time.perf_counter()
        el = now - self.t0
        if self._first is None:
            self._first = (now, done)
        t1, d1 = self._first
        left = f", about {(now - t1) / (done - d1) * (total - done):.0f} s left" if d1 < done < total else ""
        if self.tty:
            if done >= total or now - self._last_write >= self.min_interval:
                bar = "#" * (pct // 4)
                self.stream.write(f"\r{self.label} [{bar:<25}] {done}/{total} {el:5.1f} s{left} {note}")
                if done >= total:
                    self.stream.write("\n")
                self.stream.flush()
                self._last_write = now
        elif pct // 10 != self._last_pct // 10 or done >= total:
            self.stream.write(f"{self.label}: {done}/{total} ({pct} %) {el:.1f} s{left} {note}\n")
            self.stream.flush()
        self._last_pct = pct
