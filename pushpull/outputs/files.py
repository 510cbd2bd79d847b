"""Writing users' files: whole or not at all, never over a file the user did not ask to replace."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from pushpull.errors import Problem, SpecError

if TYPE_CHECKING:  # the commands that only check their outputs need neither
    pass


def format_from_suffix(path: str | Path, formats, what: str) -> str:
    """The format named by `path`'s suffix; a SpecError naming `formats` when it is not one."""
    fmt = Path(path).suffix.lower().lstrip(".")
    if fmt not in formats or Path(path).is_dir():
        known = ", ".join(f".{f}" for f in formats)
        if Path(path).is_dir():
            why = "is a folder"
        elif not fmt:
            why = "has no suffix to say the format"
        else:
            why = f"cannot write {what} as '.{fmt}'"
        message = f"{why}; name a file ending in {known}"
        raise SpecError([Problem(str(path), 0, 0, message)])
    return fmt


def write_atomic(path: Path, data: bytes) -> None:
    """Write a file so that it is either absent, or complete: never half written.

    A failure to write (a full disk, no permission) is a SpecError naming the file, its size,
    and that the file was left as it was.
    """
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as exc:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise SpecError(
            [
                Problem(
                    str(path),
                    0,
                    0,
                    f"cannot write the file ({len(data):,} bytes): {exc.strerror or exc}; it is "
                    "left as it was",
                )
            ]
        ) from None
    except BaseException:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise


def check_new_files(paths: list[str | Path], force: bool, flag: str) -> None:
    """Refuse, before any work, to replace files that exist unless `force`: nothing is
    replaced silently. `flag` names the option that gave the paths, for the message."""
    found = [Path(p) for p in paths if os.path.lexists(p) and not Path(p).is_dir()]
    if found and not force:
        raise SpecError(
            [
                Problem(
                    str(p),
                    0,
                    0,
                    f"exists; give another {flag}, or add --force to replace it",
                )
                for p in found
            ]
        )


__all__ = ["check_new_files", "format_from_suffix", "write_atomic"]
