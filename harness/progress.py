"""Progress reports: the one protocol every long job uses.

A progress callback is ``progress(done, total, failed=0)``: ``done`` of
``total`` units (simulation steps, cells, cases, design scans) are finished,
``failed`` of them failed.  :class:`Progress` draws it on stderr.
"""
from __future__ import annotations

import sys
import time
from typing import Callable

#: ``progress(done, total, failed=0)``
ProgressCallback = Callable[..., None]


class Progress:
    """Progress on stderr: a bar with the estimated time left, or plain lines when not on a terminal.

    On a terminal one bar line is redrawn; otherwise (a log file, CI) a plain
    line is written every tenth of the job.
    """

    def __init__(self, label: str, stream=None, tty: bool | None = None):
        self.label, self.t0 = label, time.perf_counter()
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self._tenth = 0

    def __call__(self, done: int, total: int, failed: int = 0) -> None:
        if total <= 0:
            return
        frac = min(done / total, 1.0)
        elapsed = time.perf_counter() - self.t0
        eta = elapsed * (1 - frac) / frac if frac > 0 else float("nan")
        text = f"{done}/{total}" + (f", {failed} failed" if failed else "") + f", {eta:5.0f} s left"
        if self.tty:
            bar = "#" * int(30 * frac)
            self.stream.write(f"\r{self.label} [{bar:30s}] {text}")
            if done >= total:
                self.stream.write("\n")
        else:
            tenth = int(10 * frac)
            if tenth == self._tenth and done < total:
                return
            self._tenth = tenth
            self.stream.write(f"{self.label}: {text}\n")
        self.stream.flush()
