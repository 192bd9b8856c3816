"""Progress reports: the one protocol every long job uses.

A progress callback is ``progress(done, total, failed=0)``: ``done`` of
``total`` units (simulation steps, cells, cases, design scans) are finished,
``failed`` of them failed.  :class:`Progress` draws it on stderr.
:func:`design_notice` is the line before a gain design (installed by the
command line as :data:`harness.servo.drives.design_hook`); :func:`end_line`
ends a bar cut short (Ctrl-C) so that the next message starts its own line.
"""
from __future__ import annotations

import sys
import time
from typing import Callable

#: ``progress(done, total, failed=0)``
ProgressCallback = Callable[..., None]

#: Streams whose last write was a bar without its newline (see :func:`end_line`).
_OPEN_LINES: set = set()


def end_line(stream=None) -> None:
    """End a bar line left open on ``stream`` (default stderr), so the next message starts a line of its own."""
    stream = stream or sys.stderr
    if id(stream) in _OPEN_LINES:
        _OPEN_LINES.discard(id(stream))
        stream.write("\n")
        stream.flush()


def design_notice(drive: str, loop: str, controller: str, stream=None) -> None:
    """One line on stderr before a gain design that is neither cached nor handed in (seconds for a cascade)."""
    stream = stream or sys.stderr
    end_line(stream)
    stream.write(f"designing gains for {drive}/{loop} ({controller}, python-control: a few seconds) ...\n")
    stream.flush()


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
            _OPEN_LINES.add(id(self.stream))
            if done >= total:
                end_line(self.stream)
        else:
            tenth = int(10 * frac)
            if tenth == self._tenth and done < total:
                return
            self._tenth = tenth
            self.stream.write(f"{self.label}: {text}\n")
        self.stream.flush()
