"""The command's standard output and error as a terminal may safely show them.

Whatever a command prints (names from users' files, messages quoting them, a plugin's own
prints) passes through `escaping.terminal_text`: control characters (escape sequences that
clear the screen or set a window's title), bidirectional controls and invisible characters are
shown as `repr` shows them. JSON output is ASCII already and passes unchanged.
"""

from __future__ import annotations

import contextlib
import io
import sys
from collections.abc import Iterator
from typing import Any, TextIO

from pushpull.escaping import terminal_text


class SafeStream(io.TextIOBase):
    """A text stream writing to `stream` through `terminal_text`."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream

    def write(self, s: str) -> int:
        self.stream.write(terminal_text(s))
        return len(s)

    def flush(self) -> None:
        self.stream.flush()

    def isatty(self) -> bool:
        return self.stream.isatty()

    def fileno(self) -> int:
        return self.stream.fileno()

    def __getattr__(self, name: str) -> Any:  # encoding, buffer, ... of the stream itself
        return getattr(self.stream, name)


@contextlib.contextmanager
def safe_streams() -> Iterator[None]:
    """sys.stdout and sys.stderr through `SafeStream` for the duration."""
    out, err = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = SafeStream(out), SafeStream(err)  # type: ignore[assignment]
    try:
        yield
    finally:
        sys.stdout, sys.stderr = out, err
