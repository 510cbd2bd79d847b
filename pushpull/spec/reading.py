"""Opening users' files: regular files only, of bounded size, with errors that never quote them.

Every file the product reads on a user's behalf (missions, assemblages, scenarios, experiments,
styles, traces, results folders) comes through `read_bytes` or `read_text`. A FIFO, a device,
a socket or a looping symbolic link is refused before it is read, so that nothing hangs or
reads without end; a file over its kind's size limit is refused before it fills memory.
"""

from __future__ import annotations

import errno
import json
import os
import stat
from pathlib import Path
from typing import Any

from pushpull.errors import Problem, SpecError

#: The largest YAML document read (missions, assemblages, scenarios, experiments, styles).
DOCUMENT_LIMIT = 4 * 2**20
#: The largest data file read whole (a run's trace.csv, an experiment's trials.csv).
DATA_LIMIT = 2 * 2**30


def display_path(path: str | Path) -> str:
    """How messages name a file: relative to the working directory when it lies below it."""
    p = Path(path)
    if p.is_absolute():
        try:
            return str(p.relative_to(Path.cwd()))
        except (ValueError, OSError):
            return str(p)
    return str(p)


def resolved(path: str | Path) -> Path:
    """`path` made absolute with its links followed, or as far as they go: a link that loops
    stays as it is (reading it then says so) instead of raising."""
    try:
        return Path(path).resolve()
    except (RuntimeError, OSError):  # a symlink loop (RuntimeError before Python 3.13)
        return Path(os.path.abspath(path))


def size_text(n: float) -> str:
    """A byte count for people: 512 bytes, 3.2 MB, 1.5 GB."""
    if n < 1000:
        return f"{int(n)} bytes"
    for unit in ("kB", "MB", "GB", "TB"):
        n /= 1000
        if n < 1000 or unit == "TB":
            return f"{n:.1f} {unit}"
    raise AssertionError


def _kind(mode: int) -> str | None:
    """What a file that is not a regular file is, in words; None for a regular file."""
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a named pipe (FIFO)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def article(noun: str) -> str:
    """'a mission file', 'an experiment file'."""
    return f"{'an' if noun[:1] in 'aeiou' else 'a'} {noun}"


def _refuse(name: str, message: str) -> SpecError:
    return SpecError([Problem(name, 0, 0, message)])


def _open_error(name: str, exc: OSError) -> SpecError:
    if exc.errno == errno.ENOENT:
        return _refuse(name, "no such file")
    if exc.errno == errno.ELOOP:
        return _refuse(name, "a symbolic link that loops (or a chain of too many links)")
    if exc.errno == errno.ENXIO:
        return _refuse(name, "a socket or device, not a regular file")
    if exc.errno == errno.ENAMETOOLONG:
        return _refuse(name, "the file name is too long")
    return _refuse(name, f"cannot read the file: {exc.strerror or exc}")


def check_regular(path: str | Path, what: str = "file") -> os.stat_result:
    """The file's status if `path` is a regular file (links followed); else a SpecError."""
    name = display_path(path)
    try:
        st = os.stat(path)
    except (OSError, ValueError) as exc:
        if isinstance(exc, UnicodeEncodeError):  # a lone surrogate, not from the file system
            raise _refuse(name, "the file name is not text the system can hold") from None
        if isinstance(exc, ValueError):  # an embedded NUL in the name
            raise _refuse(name, "the file name holds a NUL byte") from None
        raise _open_error(name, exc) from None
    kind = _kind(st.st_mode)
    if kind is not None:
        raise _refuse(name, f"is {kind}, not a regular file; give {article(what)}")
    return st


def read_bytes(path: str | Path, limit: int = DOCUMENT_LIMIT, what: str = "file") -> bytes:
    """The bytes of a regular file of at most `limit` bytes; every failure a SpecError.

    The file is opened without blocking and checked again once open, so that a FIFO put in
    its place between the check and the open is refused too rather than waited on.
    """
    name = display_path(path)
    check_regular(path, what)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise _open_error(name, exc) from None
    try:
        st = os.fstat(fd)
        kind = _kind(st.st_mode)
        if kind is not None:
            raise _refuse(name, f"is {kind}, not a regular file; give {article(what)}")
        if st.st_size > limit:
            raise _too_big(name, st.st_size, limit, what)
        chunks = []
        got = 0
        while True:  # files in /proc say they are empty and are not: read to the end
            chunk = os.read(fd, min(1 << 20, limit + 1 - got))
            if not chunk:
                break
            chunks.append(chunk)
            got += len(chunk)
            if got > limit:
                raise _too_big(name, got, limit, what, at_least=True)
        return b"".join(chunks)
    except OSError as exc:
        raise _refuse(name, f"cannot read the file: {exc.strerror or exc}") from None
    finally:
        os.close(fd)


def _too_big(name: str, size: int, limit: int, what: str, at_least: bool = False) -> SpecError:
    more = "more than " if at_least else ""
    return _refuse(
        name, f"the file is {more}{size_text(size)}; {article(what)} is at most {size_text(limit)}"
    )


def read_text(path: str | Path, limit: int = DOCUMENT_LIMIT, what: str = "file") -> str:
    """`read_bytes` decoded as UTF-8 text without NUL bytes; the first bad byte located."""
    name = display_path(path)
    raw = read_bytes(path, limit, what)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = raw[: exc.start]
        line = before.count(b"\n") + 1
        col = exc.start - (before.rfind(b"\n") + 1) + 1
        raise SpecError(
            [
                Problem(
                    name,
                    line,
                    col,
                    f"the file is not UTF-8 text (is it a binary file?); give {article(what)}",
                )
            ]
        ) from None
    if "\x00" in text:
        line = text[: text.index("\x00")].count("\n") + 1
        raise SpecError(
            [
                Problem(
                    name, line, 1, f"the file holds NUL bytes; it is not text; give {article(what)}"
                )
            ]
        )
    return text


def load_json(path: str | Path, limit: int = DOCUMENT_LIMIT, what: str = "JSON file") -> Any:
    """The JSON value of a file read by `read_text`; a located SpecError if it is not JSON.

    Nesting deep enough to exhaust Python's recursion and numbers too long to convert are
    refused like any other malformed JSON.
    """
    name = display_path(path)
    text = read_text(path, limit, what)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise SpecError([Problem(name, exc.lineno, exc.colno, f"not JSON: {exc.msg}")]) from None
    except RecursionError:
        raise SpecError(
            [Problem(name, 1, 1, "not JSON we can read: it nests too deeply")]
        ) from None
    except ValueError:  # an integer of thousands of digits
        raise SpecError(
            [Problem(name, 1, 1, "not JSON we can read: a number is too long")]
        ) from None


__all__ = [
    "DATA_LIMIT",
    "DOCUMENT_LIMIT",
    "article",
    "check_regular",
    "display_path",
    "load_json",
    "read_bytes",
    "read_text",
    "resolved",
    "size_text",
]
