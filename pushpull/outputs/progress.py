"""A one-line progress display for long commands: done of total, rate, time left.

It draws on a terminal only (stderr by default) and stays silent when the stream is not a
terminal (a pipe, a file, CI logs) or when asked to be quiet. It waits `delay` seconds before
drawing anything, so commands that finish quickly print nothing extra.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

DELAY = 0.5  # seconds of work before the display first appears
INTERVAL = 0.1  # seconds between redraws


def format_seconds(s: float) -> str:
    """'42s', '3m05s' or '1h02m'."""
    s = max(0, round(s))
    if s < 60:
        return f"{s}s"
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s // 3600}h{s % 3600 // 60:02d}m"


class Progress:
    """Progress of `total` units of work: call `update(n)` as work is done, `close()` at the end.

    `enabled` defaults to: the stream is a terminal and `quiet` is false. `detail` is shown after
    the counts (for example '8 trials'). Use it as a context manager to close it on any exit.
    """

    def __init__(
        self,
        total: int,
        label: str = "",
        unit: str = "steps",
        detail: str = "",
        stream: TextIO | None = None,
        quiet: bool = False,
        enabled: bool | None = None,
        delay: float | None = None,
        interval: float | None = None,
        clock=time.monotonic,
    ):
        self.total = max(int(total), 0)
        self.label = label
        self.unit = unit
        self.detail = detail
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty()) and not quiet
        self.enabled = enabled
        self.done = 0
        self.delay = DELAY if delay is None else delay
        self.interval = INTERVAL if interval is None else interval
        self._clock = clock
        self._start = clock()
        self._last = -float("inf")
        self._width = 0

    def eta(self) -> float | None:
        """Seconds left at the rate so far, or None before there is a rate to go by."""
        elapsed = self._clock() - self._start
        if self.done <= 0 or elapsed <= 0:
            return None
        return max(self.total - self.done, 0) * elapsed / self.done

    def line(self) -> str:
        """The text of the display as it stands."""
        total = max(self.total, 1)
        frac = min(self.done / total, 1.0)
        bar = "#" * round(20 * frac)
        parts = [self.label] if self.label else []
        parts.append(f"[{bar:<20}] {self.done}/{self.total} {self.unit}")
        if self.detail:
            parts.append(self.detail)
        parts.append(f"{100 * frac:3.0f}%")
        eta = self.eta()
        elapsed = self._clock() - self._start
        parts.append(f"{format_seconds(elapsed)} elapsed")
        if eta is not None and self.done < self.total:
            parts.append(f"{format_seconds(eta)} left")
        return "  ".join(parts)

    def update(self, n: int = 1) -> None:
        """Count `n` more units done; redraw when enough time has passed."""
        self.done += n
        if not self.enabled:
            return
        now = self._clock()
        if now - self._start < self.delay or now - self._last < self.interval:
            return
        self._last = now
        self._draw()

    def _draw(self) -> None:
        text = self.line()
        pad = max(self._width - len(text), 0)
        self._width = len(text)
        self.stream.write("\r" + text + " " * pad)
        self.stream.flush()

    def close(self) -> None:
        """Clear the line (if anything was drawn), leaving the terminal as it was."""
        if self.enabled and self._width:
            self.stream.write("\r" + " " * self._width + "\r")
            self.stream.flush()
            self._width = 0
        self.enabled = False

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["Progress", "format_seconds"]
